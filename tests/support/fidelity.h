// Fidelity of a mesh boundary to an analytic surface, measured as METHOD.md "Fidelity" defines it
// and independently of the code under test (no B-spline, no BVH): both ways, sampled.
//  - mesh → surface: every boundary triangle sampled at 9 points (the centroids of its 3×3
//    subdivision), each sample's exact distance |d(x)| to the analytic surface;
//  - surface → mesh: points on the analytic surface, each one's distance to the nearest boundary
//    triangle, by brute force over all of them (Ericson's closest point on a triangle).
#pragma once
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <vector>

#include "lib/core/tet_mesh.h"

namespace isotet::test {

struct SampledDistance {
  double max = 0, mean = 0;
  std::size_t samples = 0;
};

/// The 9 sample points of triangle (a, b, c): centroids of its 3×3 subdivision.
inline std::array<Eigen::Vector3d, 9> nine_samples(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  std::array<Eigen::Vector3d, 9> out;
  int n = 0;
  for (int i = 0; i <= 2; ++i)
    for (int j = 0; i + j <= 2; ++j) {  // upward sub-triangles: corner (i, j, 2 - i - j)
      const double u = (i + 1.0 / 3) / 3, v = (j + 1.0 / 3) / 3;
      out[std::size_t(n++)] = u * a + v * b + (1 - u - v) * c;
    }
  for (int i = 0; i <= 1; ++i)
    for (int j = 0; i + j <= 1; ++j) {  // downward: corner (i, j, 1 - i - j)
      const double u = (i + 2.0 / 3) / 3, v = (j + 2.0 / 3) / 3;
      out[std::size_t(n++)] = u * a + v * b + (1 - u - v) * c;
    }
  return out;
}

/// Mesh → surface: `exact` is the analytic signed distance (its absolute value is the distance).
inline SampledDistance mesh_to_surface(const TetMesh& mesh, const std::function<double(const Eigen::Vector3d&)>& exact) {
  SampledDistance d;
  double sum = 0;
  for (const auto& f : boundary_faces(mesh))
    for (const auto& x : nine_samples(mesh.vertices[std::size_t(f[0])], mesh.vertices[std::size_t(f[1])], mesh.vertices[std::size_t(f[2])])) {
      const double e = std::abs(exact(x));
      d.max = std::max(d.max, e);
      sum += e;
      ++d.samples;
    }
  d.mean = d.samples ? sum / double(d.samples) : 0;
  return d;
}

/// Closest point to p on triangle (a, b, c) (Ericson, Real-Time Collision Detection, 5.1.5).
inline Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                           const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

/// Surface → mesh: distance of each of `points` (on the analytic surface) to the boundary.
inline SampledDistance surface_to_mesh(const TetMesh& mesh, const std::vector<Eigen::Vector3d>& points) {
  const auto faces = boundary_faces(mesh);
  SampledDistance d;
  double sum = 0;
  for (const auto& p : points) {
    double best = INFINITY;
    for (const auto& f : faces)
      best = std::min(best, (p - closest_on_triangle(p, mesh.vertices[std::size_t(f[0])], mesh.vertices[std::size_t(f[1])],
                                                      mesh.vertices[std::size_t(f[2])])).norm());
    d.max = std::max(d.max, best);
    sum += best;
    ++d.samples;
  }
  d.mean = d.samples ? sum / double(d.samples) : 0;
  return d;
}

/// n points spread over the sphere (Fibonacci spiral).
inline std::vector<Eigen::Vector3d> sphere_points(const Eigen::Vector3d& centre, double radius, int n) {
  std::vector<Eigen::Vector3d> out;
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z), t = golden * i;
    out.push_back(centre + radius * Eigen::Vector3d(r * std::cos(t), r * std::sin(t), z));
  }
  return out;
}

/// A u × v grid of points on the torus around `axis_z` (major radius R, minor r) at `centre`.
inline std::vector<Eigen::Vector3d> torus_points(const Eigen::Vector3d& centre, double major, double minor, int nu, int nv) {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * M_PI * (i + 0.5) / nu, v = 2 * M_PI * (j + 0.25) / nv;
      out.push_back(centre + Eigen::Vector3d((major + minor * std::cos(v)) * std::cos(u), (major + minor * std::cos(v)) * std::sin(u),
                                             minor * std::sin(v)));
    }
  return out;
}

}  // namespace isotet::test
