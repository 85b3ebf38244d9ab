// Cubic B-spline implicit surface fitted to a narrow band of a zero-crossing distance map
// (METHOD.md "Binary mask → SDM", step 2; paper §3.2 eq. 5).
//
// I(x, w) = Σⱼ wⱼ β³((x − cⱼ)/K), knots cⱼ on a regular lattice every Kₐ voxels along axis a,
// fitted to band samples xᵢ with targets dᵢ by minimising
//   F(w) = Σᵢ C(Δdᵢ) + α (‖∇I(xᵢ)‖ − 1)²,   Δdᵢ = dᵢ − I(xᵢ),
//   C = (Δd − hᵢ)² if Δd > hᵢ, (Δd + hᵢ)² if Δd < −hᵢ, else 0 (the dead zone, hᵢ = half width),
// distances measured in "voxels" (units of the smallest spacing) so α is resolution-free, plus a
// small least-squares anchor λ Σᵢ Δdᵢ² (λ = 0.02): with the dead zone alone, moving a whole
// surface by up to hᵢ costs nothing (the eikonal term is blind to it), and the solution drifts
// inside that flat valley; the anchor picks the point of the valley nearest the data.
// Optionally a P-spline penalty of order 3 (Eilers & Marx), μ Σ (Δ³ₐ w)² over runs of 4 unknown
// knots along each axis, ∝ the squared third derivatives of I: it leaves quadratics (constant
// curvature) free, so where the data only bound the surface within a voxel (the flat top
// "plateau" of a voxelised sphere's pole) the fit continues the curvature of its flanks.
// Only control points whose support contains a sample are unknowns (sparse). Solver: L-BFGS
// (LBFGS++), first on the least-squares objective Σᵢ Δdᵢ² started from the quasi-interpolant
// wⱼ = Σᵢ β(xᵢ−cⱼ)dᵢ / Σᵢ β(xᵢ−cⱼ), then on F. An evaluation is one OpenMP region: samples of a
// voxel row share that row's coefficient sums (per knot along x, the 4×4 sums over y and z for I,
// ∂I/∂y, ∂I/∂z; the gradient by the transpose), and slabs of 4 knot planes go in two colours so no
// two threads write one knot. Sums run in a fixed order per slab and per block of unknowns: the
// result does not depend on the thread count. Cost per evaluation ≈ 64 flops per sample + 190 per
// knot of each row window (MNI152 1 mm, 527K samples: ~10 ms on 2 cores).
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "lib/core/progress.h"

namespace isotet {

/// A cubic B-spline function on a knot lattice laid over a voxel grid. Positions are
/// "scaled index" coordinates p = (i·sᵢ, j·sⱼ, k·sₖ) (world units, the grid's own axes).
class ImplicitSpline {
 public:
  ImplicitSpline() = default;
  /// Zero spline over a grid of `size` voxels with `spacing`, knots every knot_spacing[a] voxels
  /// along axis a.
  ImplicitSpline(const std::array<int, 3>& size, const Eigen::Vector3d& spacing,
                 const std::array<int, 3>& knot_spacing);

  /// I(p); coefficients beyond the lattice count as 0.
  double value(const Eigen::Vector3d& p) const;
  /// I(p) and ∇I(p) (w.r.t. p, so dimensionless for a distance function).
  double value_and_gradient(const Eigen::Vector3d& p, Eigen::Vector3d& gradient) const;

  const std::array<int, 3>& knot_spacing() const { return knot_spacing_; }
  const std::array<int, 3>& knots() const { return knots_; }
  const Eigen::Vector3d& spacing() const { return spacing_; }
  /// Knot lattice index (a, b, c) -> coefficient index; knot a sits at voxel i = (a − 1)·K₀.
  std::size_t knot_index(int a, int b, int c) const {
    return std::size_t(a) + std::size_t(knots_[0]) * (std::size_t(b) + std::size_t(knots_[1]) * std::size_t(c));
  }
  std::vector<double>& coefficients() { return coefficients_; }
  const std::vector<double>& coefficients() const { return coefficients_; }

 private:
  std::array<int, 3> knot_spacing_{1, 1, 1};
  std::array<int, 3> knots_{0, 0, 0};
  Eigen::Vector3d spacing_ = Eigen::Vector3d::Ones();
  std::vector<double> coefficients_;
};

/// Band samples to fit: voxels of a grid and their targets.
struct ImplicitFitSamples {
  std::array<int, 3> size{0, 0, 0};                   ///< voxels of the grid
  Eigen::Vector3d spacing = Eigen::Vector3d::Ones();  ///< world units per voxel step
  std::vector<std::int32_t> voxel;                    ///< linear voxel index of each sample (distinct)
  std::vector<double> target;                         ///< dᵢ, world units (signed distance estimate)
  std::vector<double> half_width;                     ///< hᵢ ≥ 0, world units (dead zone ±hᵢ)
  /// Voxels (linear indices, need not be samples) where I has a kink, such as a medial surface of
  /// a thin structure: knots whose support holds one are left out of the smoothness penalty.
  std::vector<std::int32_t> kinks;
};

struct ImplicitFitOptions {
  double alpha = 3.0;          ///< weight of the eikonal term α (dimensionless, ≥ 0)
  double anchor = 0.02;        ///< weight λ of a least-squares term λ Σ Δd² added to F (≥ 0; see above)
  double smoothness = 0.0;     ///< weight μ of the third-difference penalty added to F (≥ 0; see above)
  std::array<int, 3> knot_spacing{2, 2, 2};  ///< Kₐ, voxels between knots along axis a (≥ 1)
  int ls_iterations = 60;      ///< L-BFGS iterations of the least-squares start
  int max_iterations = 60;     ///< L-BFGS iterations of the dead-zone objective F
  /// Warm start: coefficients of a previous fit on the same lattice (ImplicitSpline::coefficients()).
  /// When given, the least-squares start is skipped and F is minimised from these.
  const std::vector<double>* start = nullptr;
  ProgressFn progress;         ///< "implicit fit" fraction; null = silent
};

struct ImplicitFit {
  ImplicitSpline spline;
  std::size_t unknowns = 0;       ///< control points solved for
  int ls_iterations = 0;          ///< L-BFGS iterations used (least squares, then F)
  int iterations = 0;
  double ls_objective = 0;        ///< Σ Δd² (voxels²) after the least-squares start
  double objective = 0;           ///< F after the dead-zone fit
  double initial_objective = 0;   ///< F at the least-squares start
  int evaluations = 0;            ///< objective + gradient evaluations in all
};

/// Fits I to the samples as described above. Throws InputError on inconsistent samples or
/// options (no sample, sizes differ, K < 1, α < 0, a non-finite target).
ImplicitFit fit_implicit(const ImplicitFitSamples& samples, const ImplicitFitOptions& options = {});

}  // namespace isotet
