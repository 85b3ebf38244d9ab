// sdm-from-mask: a sub-voxel accurate signed distance map from a binary (or label, or scalar)
// volume (paper §3.2; METHOD.md "Binary mask → SDM"). Steps, each a function with its own tests:
//  1. Select the object (a label, a threshold, or every non-zero voxel; optionally its largest
//     6-connected component); pad with background so an object touching the border is closed there.
//  2. Zero-crossing voxels (a 6-neighbour of the other label) and Φ_zc, the exact anisotropic EDT
//     to them (lib/numerics/edt.h), negative inside.
//  3. Half-voxel shift: first estimate Φ_zc ± h/2 (+ outside), h = maxₐ |nₐ| sₐ the voxel width along
//     the normal n (toward the nearest zero-crossing voxel; on one, the mask gradient). --raw stops here.
//  4. Pass 1: a least-squares cubic B-spline fit I₁ over |Φ| ≤ band (lib/numerics/implicit_fit.h),
//     for its normals only.
//  5. Crossing intervals: a zero-crossing voxel with a crossing edge along axis k has |d| ≤ s_k·|n_k|
//     (flat surface; ≤ s_k always); over its crossing axes d ∈ [0, w] (or [−w, 0]), w = min_k s_k·
//     min(1, |n_k| + 0.1), n from ∇I₁ (0.1: slack for the normal's error and curvature). Voxel x gets
//     the target ±(‖x − z‖ + w_z/2) and the dead zone ±w_z/2, z its nearest zero-crossing voxel: the
//     paper's "EDT error uniform in ±s/2" made per voxel (docs/decisions.md#sdm-mask-two-pass-fit).
//  6. Pass 2: the dead-zone fit I from I₁ (eikonal weight alpha, anchor 0.1, third-difference penalty
//     `smoothness`, off next to medial surfaces): over a voxel-wide free interval (a voxelised
//     sphere's flat pole) it continues the flanks' curvature instead of drifting.
//  7. Closest points y on {I = 0} from the nearest zero-crossing voxel (lib/numerics/closest_point.h)
//     for |Φ| ≤ band + 1 voxel: Φ̃(x) = sign·‖x − y‖ there, the (interval-)shifted Φ_zc elsewhere.
// Sign follows the mask at voxel centres; a band voxel where the fit disagrees with it or the search
// fails keeps the shifted Φ_zc, so structures thinner than the spline can follow (~2 knots) stay.
// Distances in the scaled index frame (i·sᵢ, j·sⱼ, k·sₖ), the world frame for orthonormal directions;
// the output keeps the input grid. Output and errors: at sdm_from_mask. Cost: O(voxels) for the EDT
// and shift, plus the two fits' L-BFGS iterations over the band samples and a search per band voxel.
#pragma once
#include <optional>
#include <string>

#include "lib/numerics/implicit_fit.h"
#include "lib/core/progress.h"
#include "lib/core/volume.h"

namespace isotet {

/// What the fit and closest-point stages did, for benchmarks and diagnosis (optional output).
struct SdmFromMaskDiagnostics {
  ImplicitSpline spline;            ///< the fitted I, in the padded grid's scaled index frame
  std::array<int, 3> pad{0, 0, 0};  ///< padding voxels per axis: input voxel (i,j,k) is padded (i+pad₀, ...)
  /// Per input voxel: 0 = not refined (far field), 1 = fitted distance, 2 = kept the shifted Φ_zc
  /// (closest point not converged or rejected), 3 = left out of the fit as medial, and refined.
  std::vector<std::uint8_t> status;
};

struct SdmFromMaskOptions {
  std::optional<double> label;      ///< object = voxels equal to this value
  std::optional<double> threshold;  ///< object = voxels >= this value (scalar volumes: CT, MRI)
                                    ///< neither set: object = every non-zero voxel
  double alpha = 3.0;               ///< weight of the eikonal term of the fit (dimensionless, ≥ 0)
                                    ///< Why 3: docs/decisions.md#sdm-mask-alpha.
  double smoothness = 0.1;          ///< weight μ of the fit's third-difference (curvature continuity) penalty, ≥ 0
                                    ///< Why 0.1: docs/decisions.md#sdm-mask-smoothness.
  double band = 3.0;                ///< half width of the fitted band, voxels (of the smallest spacing), ≥ 1
                                    ///< Why 3: docs/decisions.md#sdm-mask-band.
  int knot_spacing = 2;             ///< B-spline knot distance, voxels of the smallest spacing (1..4);
                                    ///< along a coarser axis: the nearest whole number of its voxels (≥ 1)
                                    ///< Why 2: docs/decisions.md#sdm-mask-knot-spacing.
  bool raw = false;                 ///< return the shifted Φ_zc alone (steps 1-3), no fit
  /// Keep only the largest 6-connected component of the selection (a CT body without the table,
  /// the arms or stray voxels that the threshold also selects); ties: the first in voxel order.
  bool largest_component = false;
  std::string name = "mask";        ///< name of the data (file name) starting error messages
  ProgressFn progress;              ///< stage progress; null = silent
  LogFn log;                        ///< one line per step with counts and timings; null = silent
  SdmFromMaskDiagnostics* diagnostics = nullptr;  ///< filled when set (not with raw)
};

/// The SDM of the selected object, world units, negative inside, on mask.grid (type Float32).
/// Throws InputError "<name>: ..." for an invalid volume, a 2-D image (an axis of size 1),
/// both label and threshold given, a label absent from the volume, nothing selected, everything
/// selected, or bad options; ResourceError if the work arrays exceed the memory limit.
Sdm sdm_from_mask(const Volume& mask, const SdmFromMaskOptions& options = {});

}  // namespace isotet
