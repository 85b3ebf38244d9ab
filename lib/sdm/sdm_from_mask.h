// sdm-from-mask: a sub-voxel accurate signed distance map from a binary (or label, or scalar)
// volume (paper §3.2; METHOD.md "Binary mask → SDM").
//
// Steps (each a function with its own tests):
//  1. select the object (a label, a threshold, or every non-zero voxel; optionally only its
//     largest 6-connected component); pad the grid with background so an object touching the
//     border is closed there;
//  2. zero-crossing voxels (a 6-neighbour of the other label) and Φ_zc, the exact anisotropic
//     EDT to them (lib/numerics/edt.h), negative inside;
//  3. the half-voxel shift: the surface lies between the zero-crossing voxels of the two labels,
//     so the first estimate is Φ_zc ± h/2 (+ outside, − inside) with h = maxₐ |nₐ| sₐ the voxel
//     width along the local normal n (n: the direction to the nearest zero-crossing voxel, or on
//     a zero-crossing voxel the mask gradient); this is what --raw returns;
//  4. pass 1: a least-squares cubic B-spline fit I₁ over the band |Φ| ≤ band (lib/numerics/implicit_fit.h),
//     for its normals only;
//  5. crossing intervals: a zero-crossing voxel a with a 6-neighbour of the other label along axis
//     k has the surface on that edge, so |d(a)| ≤ s_k·|n_k| for a locally flat surface (and ≤ s_k
//     always); over its crossing axes, d(a) ∈ [0, w] (or [−w, 0]), w = min_k s_k·min(1, |n_k| + 0.1),
//     n from ∇I₁ (0.1: slack for the normal's error and curvature). Every voxel x then gets the
//     target ±(‖x − z‖ + w_z/2) and the dead zone ±w_z/2, z its nearest zero-crossing voxel. This
//     is the paper's "EDT error uniform in ±s/2" made per voxel: on an anisotropic grid a face
//     seen across the coarse axis is free within a coarse voxel, an oblique one is pinned by its
//     fine crossing edges (a single s, the smallest or the largest spacing, is wrong for one or
//     the other: 0.68 mm max error on the 1×1×2.5 ellipsoid with s = 1 mm);
//  6. pass 2: the dead-zone fit I from I₁ (eikonal weight alpha, anchor 0.1, and a third-difference
//     "curvature continuity" penalty `smoothness`, off next to medial surfaces): where a whole
//     voxel's interval is free (the flat plateau on a voxelised sphere's pole) the fit continues
//     the curvature of the flanks instead of drifting within the plateau;
//  7. closest points y on {I = 0} from the nearest zero-crossing voxel (lib/numerics/closest_point.h) for
//     the voxels with |Φ| ≤ band + 1 voxel (so every voxel within `band` of the true surface is
//     refined); Φ̃(x) = sign·‖x − y‖ there, the (interval-)shifted Φ_zc outside.
// Distances are taken in the grid's scaled index frame (i·sᵢ, j·sⱼ, k·sₖ), which equals the world
// frame for orthonormal direction matrices (NRRD/NIfTI rotations); the output keeps the input
// grid (size, origin, spacing, directions), so it overlays the mask.
//
// Sign: at voxel centres the sign always follows the mask (the mask is the sampled truth at the
// centres). Where the fit disagrees with the mask at a band voxel, or its closest-point search
// does not converge, that voxel keeps the shifted Φ_zc. This is how structures thinner than the
// spline can follow (one-voxel-thin plates and tubes, below ~2 knot spacings) stay in the map:
// they keep their Φ_zc values (−h/2 on the structure) instead of vanishing. Several components
// need nothing special: the EDT and the fit are global, the closest point search is local.
//
// Defaults, measured with bench_sdm_from_mask (errors in the band |Φ_true| ≤ 3 voxels, in voxels
// of the smallest spacing = mm on the 1×1×2.5 mm ellipsoid; mean / max; K = 2, α = 3):
//   shape              Φ_zc          before (one pass, dead zone ±s/2)   now
//   sphere r=12        0.410 / 0.990   0.059 / 0.473                     0.054 / 0.259
//   sphere r=30        0.411 / 0.992   0.061 / 0.515                     0.041 / 0.389
//   torus R=11 r=5     0.425 / 0.977   0.054 / 0.315                     0.053 / 0.224
//   ellipsoid 1×1×2.5  0.613 / 2.278   0.128 / 0.676                     0.076 / 0.343
// The largest errors before were all in the fit (the closest-point stage adds < 0.01 voxel,
// bench --where): on the sphere poles' plateaus (the fit drifted within the one-voxel interval
// the plateau leaves free) and, on the ellipsoid, where the surface faces the coarse axis (the
// ±0.5 mm dead zone forced it into the middle of a 2.5 mm gap). smoothness 0.1 (0.3: maxima
// 0.13 / 0.22 / 0.18 / 0.35 with anchor 0.02, but means up; 3: means 0.10, too stiff); anchor 0.1
// (0.02 gives lower maxima on the spheres, 0.15 / 0.24, but lets a flat axis-aligned face drift
// by up to 0.45 voxel within its free interval: a 6-voxel slab); knot_spacing 2 — 1 follows the
// voxel staircase, 3 rounds off structures thinner than about 3 knots (9 voxels); alpha 3 (1: the
// sphere means 0.065, 0.3: 0.072 in the one-pass fit); band 3 as in the accuracy requirement.
// Structures thinner than 2 knots are thinned by up to ~0.3 voxel (a 6-voxel slab); a one-voxel
// plate keeps ≈ −0.5 on its voxels.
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
  double smoothness = 0.1;          ///< weight μ of the fit's third-difference (curvature continuity) penalty, ≥ 0
  double band = 3.0;                ///< half width of the fitted band, voxels (of the smallest spacing), ≥ 1
  int knot_spacing = 2;             ///< B-spline knot distance, voxels of the smallest spacing (1..4);
                                    ///< along a coarser axis: the nearest whole number of its voxels (≥ 1)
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
