#include "lib/report/crease_distance.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "lib/core/error.h"
#include "lib/numerics/bvh.h"

namespace isotet {

CreaseDistance crease_distance(const std::vector<std::vector<Eigen::Vector3d>>& polylines, const std::vector<bool>& closed,
                               const std::vector<Eigen::Vector3d>& corners, const TriMesh& boundary,
                               const CreaseDistanceOptions& options) {
  if (!(options.sample_spacing > 0.0) || !std::isfinite(options.sample_spacing))
    throw InputError("crease distance: the sample spacing must be positive");
  if (closed.size() != polylines.size()) throw InputError("crease distance: one closed flag per polyline needed");
  // Samples: every vertex, and ceil(length / spacing) − 1 more evenly inside each segment.
  double count = 0;
  for (std::size_t c = 0; c < polylines.size(); ++c) {
    const auto& line = polylines[c];
    const std::size_t segments = line.size() < 2 ? 0 : line.size() - (closed[c] ? 0 : 1);
    count += double(line.size());
    for (std::size_t s = 0; s < segments; ++s) {
      const double length = (line[(s + 1) % line.size()] - line[s]).norm();
      count += std::max(0.0, std::ceil(length / options.sample_spacing) - 1.0);
    }
  }
  if (count > double(options.max_samples))
    throw InputError("crease distance: " + std::to_string(std::llround(count)) + " samples needed, more than the " +
                     std::to_string(options.max_samples) + " allowed (use a larger sample spacing)");
  std::vector<Eigen::Vector3d> points;
  points.reserve(std::size_t(count));
  for (std::size_t c = 0; c < polylines.size(); ++c) {
    const auto& line = polylines[c];
    const std::size_t segments = line.size() < 2 ? 0 : line.size() - (closed[c] ? 0 : 1);
    if (line.size() == 1) points.push_back(line[0]);
    for (std::size_t s = 0; s < segments; ++s) {
      const Eigen::Vector3d &a = line[s], &b = line[(s + 1) % line.size()];
      const int steps = std::max(1, int(std::ceil((b - a).norm() / options.sample_spacing)));
      for (int k = 0; k < steps; ++k) points.push_back(a + (b - a) * (double(k) / steps));
    }
    if (!closed[c] && line.size() >= 2) points.push_back(line.back());
  }
  CreaseDistance out;
  out.samples = points.size();
  out.corners = corners.size();
  if (points.empty() && corners.empty()) return out;
  if (boundary.triangles.empty()) throw InputError("crease distance: the boundary surface has no triangles");
  const TriangleBvh bvh(boundary);
  auto measure = [&](const std::vector<Eigen::Vector3d>& at, double& mean, double& max) {
    std::vector<double> d(at.size());
#pragma omp parallel for schedule(static)
    for (long i = 0; i < long(at.size()); ++i) d[i] = std::sqrt(bvh.closest(at[i]).squared_distance);
    double sum = 0;  // in order: the same figures for any thread count
    for (double v : d) {
      sum += v;
      max = std::max(max, v);
    }
    mean = at.empty() ? 0.0 : sum / double(at.size());
  };
  measure(points, out.mean, out.max);
  measure(corners, out.corner_mean, out.corner_max);
  return out;
}

}  // namespace isotet
