// Closest points on the zero set {I = 0} of an implicit spline (METHOD.md "Binary mask → SDM",
// step 3; paper §3.2 eq. 6 with the sign of the tangential term corrected, "paper error 2").
//
// Iteration, from a start y₀ (the nearest zero-crossing voxel of x), with the two terms of
//   dy = ∇I(y) I(y) / ‖∇I(y)‖² + β (I₃ − n nᵀ)(y − x),   n = ∇I/‖∇I‖,   y ← y − τ dy
// taken in turn: the normal term (METHOD.md's ∇I·I scaled by 1/‖∇I‖², a Newton step, the same
// for a distance function with ‖∇I‖ = 1) repeated with τ halved until |I| drops, until |I(y)| is
// below the tolerance; then the tangential term, a move in the tangent plane toward the foot of x.
// Taking them in turn instead of summed converges in a few iterations where the summed step
// with a merit line search stalls on curved, anisotropic surfaces.
// At the fixed point I(y) = 0 and y − x ∥ ∇I(y): y is a (local) closest point.
#pragma once
#include <Eigen/Core>

#include "lib/numerics/implicit_fit.h"

namespace isotet {

struct ClosestPointOptions {
  double beta = 0.5;          ///< weight β of the tangential term (0 < β ≤ 1; 1 = full step)
  int max_iterations = 40;    ///< iterations before giving up
  double tolerance = 1e-3;    ///< stop when the tangential offset is below this and |I|/‖∇I‖ below a tenth of it (world units)
};

struct ClosestPoint {
  Eigen::Vector3d y = Eigen::Vector3d::Zero();  ///< point found (scaled index coordinates)
  bool converged = false;     ///< tangential offset and |I(y)|/‖∇I(y)‖ below the tolerance
  int iterations = 0;
};

/// Closest point of x on {I = 0} starting at `start`. Never throws; a flat spline (∇I = 0)
/// or no convergence within max_iterations gives converged = false.
ClosestPoint closest_point_on_zero_set(const ImplicitSpline& spline, const Eigen::Vector3d& x,
                                       const Eigen::Vector3d& start,
                                       const ClosestPointOptions& options = {});

}  // namespace isotet
