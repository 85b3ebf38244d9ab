// Boundary classification against a structured tet mesh of the unit cube, whose corners, edges and
// faces are known exactly, and exact projections onto patches and polylines.
#include "lib/features/boundary_classification.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <map>
#include <set>

#include "lib/core/error.h"

using Eigen::Vector3d;
using isotet::BoundaryClassification;

namespace {

isotet::TriMesh unit_cube_surface() {
  isotet::TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back(Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// [0,1]³ in n³ cubes, each split into the 6 Kuhn tets along its main diagonal.
isotet::TetMesh cube_tets(int n) {
  isotet::TetMesh m;
  auto id = [n](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.vertices.push_back(Vector3d(i, j, k) / n);
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& p : perms) {
          int c[3] = {i, j, k};
          std::array<int, 4> t;
          t[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[p[s]];
            t[s + 1] = id(c[0], c[1], c[2]);
          }
          m.tets.push_back(t);
        }
  return m;
}

// Which cube face (0..5: x=0, x=1, y=0, y=1, z=0, z=1) a point strictly inside a face lies on.
int face_of(const Vector3d& p) {
  for (int a = 0; a < 3; ++a) {
    if (p[a] == 0.0) return 2 * a;
    if (p[a] == 1.0) return 2 * a + 1;
  }
  return -1;
}

void check_cube_classification(const isotet::TetMesh& mesh, int n) {
  const isotet::TriMesh surface = unit_cube_surface();
  const isotet::FeatureCurves f = isotet::feature_curves_of_surface(surface);
  const BoundaryClassification c = isotet::classify_boundary(mesh, f, &surface);
  REQUIRE(c.corner_vertex.size() == 8);
  for (std::size_t k = 0; k < 8; ++k) CHECK(mesh.vertices[c.corner_vertex[k]] == f.corners[k]);
  REQUIRE(c.curve_chains.size() == 12);
  for (std::size_t ci = 0; ci < 12; ++ci) {
    const auto& chain = c.curve_chains[ci];
    CHECK(chain.size() == std::size_t(n + 1));
    CHECK(mesh.vertices[chain.front()] == f.curves[ci].points.front());
    CHECK(mesh.vertices[chain.back()] == f.curves[ci].points.back());
    for (int v : chain) {  // on the cube edge: two coordinates at 0 or 1
      const Vector3d& p = mesh.vertices[v];
      int on = 0;
      for (int a = 0; a < 3; ++a) on += p[a] == 0.0 || p[a] == 1.0;
      CHECK(on >= 2);
    }
  }
  int corners = 0, curves = 0, patches = 0;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    corners += c.kind[v] == BoundaryClassification::Corner;
    curves += c.kind[v] == BoundaryClassification::Curve;
    patches += c.kind[v] == BoundaryClassification::Patch;
  }
  CHECK(corners == 8);
  CHECK(curves == 12 * (n - 1));
  CHECK(patches == 6 * (n - 1) * (n - 1));
  CHECK(c.regions == 6);
  // Every patch vertex's region names the input patch of the face it lies on, one face per patch.
  std::map<int, int> patch_of_face;
  for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
    const auto& tri = surface.triangles[t];
    const Vector3d centre = (surface.vertices[tri[0]] + surface.vertices[tri[1]] + surface.vertices[tri[2]]) / 3.0;
    patch_of_face[face_of(centre)] = f.triangle_patch[t];
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (c.kind[v] == BoundaryClassification::Patch) {
      const int face = face_of(mesh.vertices[v]);
      REQUIRE(face >= 0);
      CHECK(c.region_patch[c.owner[v]] == patch_of_face[face]);
    }
  std::set<int> distinct(c.region_patch.begin(), c.region_patch.end());
  CHECK(distinct.size() == 6);
}

}  // namespace

TEST_CASE("classify_boundary: a structured cube mesh has its 8 corners, 12 edge chains and 6 face patches") {
  check_cube_classification(cube_tets(4), 4);
  check_cube_classification(cube_tets(7), 7);
}

TEST_CASE("classify_boundary: face vertices moved within their faces do not change the classification") {
  const int n = 6;
  isotet::TetMesh mesh = cube_tets(n);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.2 / n, 0.2 / n);
  for (auto& p : mesh.vertices) {
    int on = 0;
    for (int a = 0; a < 3; ++a) on += p[a] == 0.0 || p[a] == 1.0;
    if (on != 1) continue;  // only points inside a face, moved in its plane
    for (int a = 0; a < 3; ++a)
      if (p[a] != 0.0 && p[a] != 1.0) p[a] += jitter(rng);
  }
  check_cube_classification(mesh, n);
}

TEST_CASE("classify_boundary: no features: every boundary vertex is on one patch") {
  const isotet::TetMesh mesh = cube_tets(3);
  const BoundaryClassification c = isotet::classify_boundary(mesh, isotet::FeatureCurves{});
  CHECK(c.regions == 1);
  int boundary = 0;
  for (auto k : c.kind) boundary += k == BoundaryClassification::Patch;
  CHECK(boundary == 4 * 4 * 4 - 2 * 2 * 2);
  CHECK(c.region_patch == std::vector<int>{-1});
  isotet::FeatureCurves some;
  some.corners.push_back(Vector3d(0, 0, 0));
  CHECK_THROWS_AS(isotet::classify_boundary(isotet::TetMesh{}, some), isotet::InputError);
}

TEST_CASE("PatchProjector: the closest point on one patch's triangles only") {
  const isotet::TriMesh surface = unit_cube_surface();
  const isotet::FeatureCurves f = isotet::feature_curves_of_surface(surface);
  const isotet::PatchProjector project(surface, f.triangle_patch);
  CHECK(project.patches() == 6);
  const int top = f.triangle_patch[2], left = f.triangle_patch[8];  // quads 1 (z = 1) and 4 (x = 0)
  CHECK(project.closest(Vector3d(0.3, 0.4, 0.9), top).isApprox(Vector3d(0.3, 0.4, 1.0)));
  CHECK(project.closest(Vector3d(0.3, 0.4, 0.9), left).isApprox(Vector3d(0.0, 0.4, 0.9)));
  // Outside the patch's square: its nearest edge point, not another face's point.
  CHECK(project.closest(Vector3d(1.5, 0.5, 0.5), top).isApprox(Vector3d(1.0, 0.5, 1.0)));
  CHECK_THROWS_AS(project.closest(Vector3d(0, 0, 0), 6), isotet::InputError);
}

TEST_CASE("closest_point_on_polyline: open and closed") {
  const std::vector<Vector3d> l{Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(1, 1, 0)};
  CHECK(isotet::closest_point_on_polyline(Vector3d(0.5, -1, 3), l, false).isApprox(Vector3d(0.5, 0, 0)));
  CHECK(isotet::closest_point_on_polyline(Vector3d(2, 0.5, 0), l, false).isApprox(Vector3d(1, 0.5, 0)));
  // Closed: the segment from (1,1,0) back to the origin is nearest to (0.2, 0.6, 0).
  CHECK(isotet::closest_point_on_polyline(Vector3d(0.2, 0.6, 0), l, true).isApprox(Vector3d(0.4, 0.4, 0)));
  CHECK(isotet::closest_point_on_polyline(Vector3d(0.2, 0.6, 0), l, false).isApprox(Vector3d(0.2, 0, 0)));
}
