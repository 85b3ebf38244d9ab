#include "lib/numerics/closest_point.h"

#include <cmath>

namespace isotet {

ClosestPoint closest_point_on_zero_set(const ImplicitSpline& spline, const Eigen::Vector3d& x,
                                       const Eigen::Vector3d& start, const ClosestPointOptions& options) {
  ClosestPoint r;
  r.y = start;
  Eigen::Vector3d g;
  double I = spline.value_and_gradient(r.y, g);
  for (int it = 0; it < options.max_iterations; ++it) {
    r.iterations = it + 1;
    // Normal part of dy: Newton steps onto {I = 0} (τ halved if |I| does not drop).
    for (int newton = 0; newton < 8; ++newton) {
      const double g2 = g.squaredNorm();
      if (!(g2 > 1e-12)) return r;  // flat: no direction to the surface
      if (std::abs(I) < 0.01 * options.tolerance * std::sqrt(g2)) break;
      const Eigen::Vector3d step = g * (I / g2);
      double tau = 1.0;
      Eigen::Vector3d y_new, g_new;
      double I_new = 0;
      for (int halving = 0; halving < 10; ++halving, tau *= 0.5) {
        y_new = r.y - tau * step;
        I_new = spline.value_and_gradient(y_new, g_new);
        if (std::abs(I_new) < std::abs(I)) break;
      }
      if (!(std::abs(I_new) < std::abs(I))) break;  // at rounding level
      r.y = y_new;
      I = I_new;
      g = g_new;
    }
    const double g2 = g.squaredNorm();
    if (!(g2 > 1e-12)) return r;
    // Tangential part of dy: β (I₃ − nnᵀ)(y − x), toward the foot of x.
    const Eigen::Vector3d n = g / std::sqrt(g2);
    const Eigen::Vector3d off = r.y - x;
    const Eigen::Vector3d tangential = off - n * n.dot(off);
    if (tangential.norm() < options.tolerance && std::abs(I) < options.tolerance * std::sqrt(g2)) {
      r.converged = true;
      return r;
    }
    r.y -= options.beta * tangential;
    I = spline.value_and_gradient(r.y, g);
  }
  return r;
}

}  // namespace isotet
