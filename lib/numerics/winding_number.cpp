#include "lib/numerics/winding_number.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "lib/core/huge_pages.h"

namespace isotet {

namespace {
constexpr double kInv4Pi = 0.25 / M_PI;
constexpr int kStackSize = 256;
}  // namespace

double triangle_solid_angle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Eigen::Vector3d& c) {
  const Eigen::Vector3d x = a - p, y = b - p, z = c - p;
  const double lx = x.norm(), ly = y.norm(), lz = z.norm();
  const double numerator = x.dot(y.cross(z));
  const double denominator = lx * ly * lz + x.dot(y) * lz + y.dot(z) * lx + z.dot(x) * ly;
  return 2.0 * std::atan2(numerator, denominator);
}

double winding_number_exact(const TriMesh& mesh, const Eigen::Vector3d& p) {
  double sum = 0;
  for (const auto& f : mesh.triangles)
    sum += triangle_solid_angle(p, mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]);
  return sum * kInv4Pi;
}

FastWindingNumber::FastWindingNumber(const TriangleBvh& bvh, double beta) : bvh_(bvh), beta_(beta) {
  const auto& nodes = bvh.nodes();
  const auto& corners = bvh.corners();
  reserve_huge(moments_, nodes.size());
  moments_.resize(nodes.size());
  // Leaves (the per-triangle work) in parallel, then the inner nodes from their children: children
  // always come after their parent, so a reverse sweep sees children first. Each node's moments
  // depend only on its own triangles or children: the same for any thread count.
  auto compute = [&](int n) {
    const auto& node = nodes[n];
    Moments& m = moments_[n];
    m.normal.setZero();
    m.second.setZero();
    const Eigen::Vector3d box_centre = 0.5 * (node.lo + node.hi);
    if (node.count > 0) {
      double area = 0;
      Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
      for (int i = node.first; i < node.first + node.count; ++i) {
        const Eigen::Vector3d* v = &corners[3 * std::size_t(i)];
        const Eigen::Vector3d area_vector = 0.5 * (v[1] - v[0]).cross(v[2] - v[0]);
        const double a = area_vector.norm();
        area += a;
        weighted += a * (v[0] + v[1] + v[2]) / 3.0;
        m.normal += area_vector;
      }
      m.area = area;
      m.centre = area > 0 ? Eigen::Vector3d(weighted / area) : box_centre;
      for (int i = node.first; i < node.first + node.count; ++i) {
        const Eigen::Vector3d* v = &corners[3 * std::size_t(i)];
        const Eigen::Vector3d area_vector = 0.5 * (v[1] - v[0]).cross(v[2] - v[0]);
        m.second += area_vector * ((v[0] + v[1] + v[2]) / 3.0 - m.centre).transpose();
        for (int k = 0; k < 3; ++k) m.radius = std::max(m.radius, (v[k] - m.centre).norm());
      }
    } else {
      const Moments& l = moments_[node.first];
      const Moments& r = moments_[node.first + 1];
      m.area = l.area + r.area;
      m.centre = m.area > 0 ? Eigen::Vector3d((l.area * l.centre + r.area * r.centre) / m.area) : box_centre;
      m.normal = l.normal + r.normal;
      for (const Moments* c : {&l, &r})
        m.second += c->second + c->normal * (c->centre - m.centre).transpose();
      double radius = 0;
      for (const Moments* c : {&l, &r}) radius = std::max(radius, (c->centre - m.centre).norm() + c->radius);
      double box_radius = 0;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d corner((k & 1) ? node.hi.x() : node.lo.x(), (k & 2) ? node.hi.y() : node.lo.y(),
                                     (k & 4) ? node.hi.z() : node.lo.z());
        box_radius = std::max(box_radius, (corner - m.centre).norm());
      }
      m.radius = std::min(radius, box_radius);
    }
  };
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t n = 0; n < std::ptrdiff_t(nodes.size()); ++n)
    if (nodes[n].count > 0) compute(int(n));
  // Inner nodes level by level from the deepest, each level in parallel (children come after
  // their parent in the node list, so one forward pass gives every node's level).
  const int count = int(nodes.size());
  std::vector<int> level(count, 0);
  int deepest = 0;
  for (int n = 0; n < count; ++n)
    if (nodes[n].count == 0) {
      level[nodes[n].first] = level[nodes[n].first + 1] = level[n] + 1;
      deepest = std::max(deepest, level[n]);
    }
  std::vector<int> start(deepest + 2, 0), by_level;
  for (int n = 0; n < count; ++n)
    if (nodes[n].count == 0) ++start[level[n] + 1];
  for (int l = 0; l <= deepest; ++l) start[l + 1] += start[l];
  by_level.resize(start[deepest + 1]);
  {
    std::vector<int> next(start.begin(), start.end() - 1);
    for (int n = 0; n < count; ++n)
      if (nodes[n].count == 0) by_level[next[level[n]]++] = n;
  }
  for (int l = deepest; l >= 0; --l) {
#pragma omp parallel for schedule(static)
    for (int m = start[l]; m < start[l + 1]; ++m) compute(by_level[m]);
  }
}

double FastWindingNumber::operator()(const Eigen::Vector3d& p) const {
  const auto& nodes = bvh_.nodes();
  if (nodes.empty()) return 0.0;
  const auto& corners = bvh_.corners();
  int stack[kStackSize];
  int top = 0;
  stack[top++] = 0;
  double sum = 0;  // Σ solid angles
  while (top > 0) {
    const int n = stack[--top];
    const Moments& m = moments_[n];
    const Eigen::Vector3d y = m.centre - p;
    const double d2 = y.squaredNorm();
    if (d2 > beta_ * beta_ * m.radius * m.radius) {
      const double d = std::sqrt(d2);
      const double inv3 = 1.0 / (d2 * d), inv5 = inv3 / d2;
      sum += m.normal.dot(y) * inv3 + m.second.trace() * inv3 - 3.0 * y.dot(m.second * y) * inv5;
      continue;
    }
    const auto& node = nodes[n];
    if (node.count > 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const Eigen::Vector3d* v = &corners[3 * std::size_t(i)];
        sum += triangle_solid_angle(p, v[0], v[1], v[2]);
      }
    } else {
      stack[top++] = node.first + 1;
      stack[top++] = node.first;
    }
  }
  return sum * kInv4Pi;
}

}  // namespace isotet
