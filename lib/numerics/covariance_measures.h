// Covariance quality measures of a tetrahedron (METHOD.md "Quality measures"), the
// regularisers of compression: r_eig, r_log and r_tr, with analytic vertex gradients.
// Input: a tet's corners as the columns of a 3×4 matrix V (world units). With P = I₄ − ¼·11ᵀ,
// X = V P (corners minus centroid) and Σ = X Xᵀ:
//   r_eig = ¼ tr((N − I)²)          = ¼ (3 + Σλᵢ²/p^{2/3} − 2 Σλᵢ/p^{1/3}),
//   r_log = ¾ tr(log² N)            = ¼ (3 Σ log²λᵢ − (Σ log λᵢ)²),
//   r_tr  = ¾ tr(log²(3Σ / tr Σ)),
// N = Σ / p^{1/3}, p = det Σ = λ₁λ₂λ₃. Each is 0 exactly for a regular tet, ≥ 0, invariant
// under rotation, translation, uniform scale and vertex permutation, and → +∞ as the tet
// flattens. The BCC lattice tet has r_eig = ¼(3 + 9·2^{-4/3} − 10·2^{-2/3}) ≈ 0.0680,
// r_log = ½ ln²2 ≈ 0.2402, r_tr = ¾(2 ln²(6/5) + ln²(3/5)) ≈ 0.2456.
// Inversion: Σ is the same for a tet and its mirror image, so these measures do NOT see
// inversion; a caller that needs a barrier tests the signed volume (oriented_covariance_measure
// does). A flat tet (p = 0, or an eigenvalue that rounds to ≤ 0) gives +∞, gradient untouched.
// Numerics: p = D²/4 with D = det[v1−v0, v2−v0, v3−v0] (Cauchy–Binet on the four 3×3 minors of X,
// each ±D/4), exact up to rounding even for slivers. r_eig and its gradient need traces and D only
// (no eigen-decomposition); the gradient is 2 (∂r/∂Σ) X with the corrected ∂r/∂Σ of METHOD.md
// ("paper error 1": the ⅓ on the Σ⁻¹ term). r_log and r_tr use the closed-form symmetric 3×3
// eigen-solver on Σ scaled to trace 3; their ∂r/∂Σ = R diag(gᵢ) Rᵀ is a spectral function gradient,
// well defined when eigenvalues coincide (gᵢ is then equal on the repeated ones, so any orthonormal
// basis of the eigenspace gives the same matrix).
// Errors: none (+∞ as above); parse_covariance_measure throws InputError. Cost: O(1) per tet, no
// heap allocation.
#pragma once
#include <Eigen/Core>
#include <string>

namespace isotet {

/// The 4 corners of a tet as columns (3×4, world units); also the shape of a gradient.
using TetCorners = Eigen::Matrix<double, 3, 4>;

enum class CovarianceMeasure { Eig, Log, Tr };

/// "eig", "log", "tr".
const char* covariance_measure_name(CovarianceMeasure measure);
/// Inverse of covariance_measure_name; throws InputError listing the accepted names.
CovarianceMeasure parse_covariance_measure(const std::string& name);

/// r_eig; when `gradient` is non-null and the value is finite, writes ∂r/∂V (3×4).
double r_eig(const TetCorners& corners, TetCorners* gradient = nullptr);
/// r_log; gradient as for r_eig.
double r_log(const TetCorners& corners, TetCorners* gradient = nullptr);
/// r_tr (the paper's future-work trace-normalised variant); gradient as for r_eig.
double r_tr(const TetCorners& corners, TetCorners* gradient = nullptr);
/// Dispatch on `measure`.
double covariance_measure(CovarianceMeasure measure, const TetCorners& corners, TetCorners* gradient = nullptr);
/// As covariance_measure, but +∞ (gradient untouched) when the tet is inverted or flat, signed
/// volume det[v1−v0, v2−v0, v3−v0] ≤ 0: the barrier of the compression objective, in one pass.
double oriented_covariance_measure(CovarianceMeasure measure, const TetCorners& corners,
                                   TetCorners* gradient = nullptr);
/// oriented_covariance_measure(Eig, ...) of four tets at once (the same formulas lane by lane, in a
/// form the compiler vectorises: compress's kernel): value[l] = r_eig or +∞; gradient[l] (may be
/// null) written when finite. Equal to the one-tet form up to rounding (the order of a few sums).
void oriented_r_eig_x4(const TetCorners* const corners[4], double value[4], TetCorners* const gradient[4]);

}  // namespace isotet
