#include "lib/candidate/sizing.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace isotet {

double required_spacing(double kappa_max, double thickness_in, double thickness_out, double max_error,
                        double thickness_tets) {
  double h = std::numeric_limits<double>::infinity();
  const double kappa = std::abs(kappa_max);
  if (kappa > 0) h = std::sqrt(8.0 * max_error / kappa);
  h = std::min(h, thickness_in / thickness_tets);
  h = std::min(h, thickness_out / thickness_tets);
  return h;
}

int level_for_spacing(double h0, double h_req, int min_level, int levels) {
  for (int l = std::max(min_level, 0); l < levels; ++l)
    if (std::ldexp(h0, -l) <= h_req) return l;
  return levels;
}

double medial_distance(const std::function<double(const Eigen::Vector3d&)>& phi, const Eigen::Vector3d& p,
                       const Eigen::Vector3d& d, int sign, double step, double t_max) {
  for (double t = step; t <= t_max; t += step)
    if (sign * phi(p + t * d) < t - step) return t - 0.5 * step;
  return t_max;
}

}  // namespace isotet
