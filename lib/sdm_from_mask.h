// sdm-from-mask: a sub-voxel accurate signed distance map from a binary (or label, or scalar)
// volume (paper §3.2; METHOD.md "Binary mask → SDM").
//
// Steps (each a function with its own tests):
//  1. select the object (a label, a threshold, or every non-zero voxel); pad the grid with
//     background so an object touching the border is closed there;
//  2. zero-crossing voxels (a 6-neighbour of the other label) and Φ_zc, the exact anisotropic
//     EDT to them (lib/edt.h), negative inside;
//  3. the half-voxel shift: the surface lies between the zero-crossing voxels of the two labels,
//     so the estimate used is Φ_zc ± h/2 (+ outside, − inside) with h = maxₐ |nₐ| sₐ the voxel
//     width along the local normal n (n: the direction to the nearest zero-crossing voxel, or on
//     a zero-crossing voxel the mask gradient); near a flat surface its error is uniform in ±h/2;
//  4. a cubic B-spline implicit fit I over the band |Φ| ≤ band (lib/implicit_fit.h), dead zone
//     ±s/2 with s the smallest spacing (the paper's s; a wider, direction-dependent ±h/2 lets the
//     surface drift between coarse slices: measured worse on the anisotropic ellipsoid);
//  5. closest points y on {I = 0} from the nearest zero-crossing voxel (lib/closest_point.h) for
//     the voxels with |Φ| ≤ band + 1 voxel (so every voxel within `band` of the true surface is
//     refined); Φ̃(x) = sign·‖x − y‖ there, the shifted Φ_zc outside.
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
// Defaults, measured with bench_sdm_from_mask (errors in the band |Φ| ≤ 3, voxels, mean; sphere
// r=12 / torus R=11 r=5 / ellipsoid 1×1×2.5): knot_spacing 2 — 1 follows the voxel staircase
// (0.16 on the sphere, half the band voxels disagreeing with the mask), 3 is smoother and a little
// better on these smooth shapes (0.048 / 0.056 / 0.119 at α = 1, against 0.065 / 0.060 / 0.134)
// but rounds off structures thinner than about 3 knots (9 voxels); alpha 3 (0.3: 0.072 / 0.071 /
// 0.145; 1: 0.065 / 0.060 / 0.134; 3: 0.059 / 0.054 / 0.128); band 3 as in the accuracy
// requirement. Structures thinner than 2 knots are thinned by up to ~0.3 voxel (a 6-voxel slab);
// a one-voxel plate keeps ≈ −0.5 on its voxels. Largest errors (≈ 0.5 voxel) sit on the flat
// "plateaus" of a voxelised sphere's poles, where the mask says nothing about the bulge above the
// last slice and the fit (dead zone, eikonal) has no curvature prior to extrapolate it.
#pragma once
#include <optional>
#include <string>

#include "lib/implicit_fit.h"
#include "lib/progress.h"
#include "lib/volume.h"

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
