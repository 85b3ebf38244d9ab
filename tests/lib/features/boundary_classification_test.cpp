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

namespace {

// The exact projection a constraint makes onto the unit cube's features (the truth the release
// rule's own projector is checked against): corner = the corner, curve = clamp onto the cube edge
// it runs along, patch = clamp onto the face plane of its region.
struct CubeProjection {
  const isotet::FeatureCurves& features;
  const BoundaryClassification& classes;
  std::map<int, int> face_of_patch;  // input patch -> cube face (0..5)
  Vector3d operator()(int v, const Vector3d& p) const {
    const int owner = classes.owner[std::size_t(v)];
    if (classes.kind[std::size_t(v)] == BoundaryClassification::Corner) return features.corners[std::size_t(owner)];
    Vector3d q = p.cwiseMax(Vector3d::Zero()).cwiseMin(Vector3d::Ones());
    if (classes.kind[std::size_t(v)] == BoundaryClassification::Curve) {
      const auto& c = features.curves[std::size_t(owner)];
      const Vector3d a = c.points.front(), b = c.points.back();
      for (int k = 0; k < 3; ++k)
        if (a[k] == b[k]) q[k] = a[k];  // the two fixed coordinates of the edge
      return q;
    }
    const int face = face_of_patch.at(classes.region_patch[std::size_t(owner)]);
    q[face / 2] = face % 2;
    return q;
  }
};

double smallest_angle(const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const Vector3d p[3] = {a, b, c};
  double smallest = 180;
  for (int k = 0; k < 3; ++k) {
    const Vector3d u = p[(k + 1) % 3] - p[k], w = p[(k + 2) % 3] - p[k];
    if (u.norm() == 0 || w.norm() == 0) return 0;
    smallest = std::min(smallest, std::acos(std::clamp(u.dot(w) / (u.norm() * w.norm()), -1.0, 1.0)) * 180 / M_PI);
  }
  return smallest;
}

}  // namespace

TEST_CASE("release_flattening_constraints: a vertex pushed across a cube edge is released, nothing else") {
  const int n = 4;
  const isotet::TriMesh surface = unit_cube_surface();
  const isotet::FeatureCurves f = isotet::feature_curves_of_surface(surface);
  std::map<int, int> face_of_patch;
  for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
    const auto& tri = surface.triangles[t];
    face_of_patch[f.triangle_patch[t]] =
        face_of((surface.vertices[tri[0]] + surface.vertices[tri[1]] + surface.vertices[tri[2]]) / 3.0);
  }
  const isotet::PatchProjector projector(surface, f.triangle_patch);
  auto check = [&](const isotet::TetMesh& mesh, std::size_t expected_released, int expected_vertex) {
    const BoundaryClassification c = isotet::classify_boundary(mesh, f, &surface);
    const CubeProjection truth{f, c, face_of_patch};
    std::vector<signed char> constrained(mesh.vertices.size(), 0);
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) constrained[v] = c.kind[v] != BoundaryClassification::Interior;
    const std::vector<signed char> before = constrained;
    // The rule's projector: the library's own (patch triangles, polylines); the truth: the cube's planes.
    const isotet::FeatureRelease r = isotet::release_flattening_constraints(
        mesh, c,
        [&](int v, const Vector3d& p) -> Vector3d {
          switch (c.kind[std::size_t(v)]) {
            case BoundaryClassification::Corner: return f.corners[std::size_t(c.owner[std::size_t(v)])];
            case BoundaryClassification::Curve: {
              const auto& curve = f.curves[std::size_t(c.owner[std::size_t(v)])];
              return isotet::closest_point_on_polyline(p, curve.points, curve.closed);
            }
            default: return projector.closest(p, c.region_patch[std::size_t(c.owner[std::size_t(v)])]);
          }
        },
        10.0, constrained);
    CHECK(r.released_vertices == expected_released);
    std::size_t changed = 0;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) changed += constrained[v] != before[v];
    CHECK(changed == expected_released);
    if (expected_vertex >= 0) CHECK(constrained[std::size_t(expected_vertex)] == 0);
    // Brute force over every boundary face, with the exact cube projection: none that keeps a
    // constrained vertex is made flatter than 10 degrees, and flatter than it is, by its constraints.
    for (const auto& face : isotet::boundary_faces(mesh)) {
      Vector3d q[3], x[3];
      bool any = false;
      for (int k = 0; k < 3; ++k) {
        const int v = face[std::size_t(k)];
        any |= constrained[std::size_t(v)] != 0;
        x[k] = mesh.vertices[std::size_t(v)];
        q[k] = constrained[std::size_t(v)] ? truth(v, x[k]) : x[k];
      }
      const double projected = smallest_angle(q[0], q[1], q[2]);
      if (any) CHECK((projected >= 10.0 || projected >= smallest_angle(x[0], x[1], x[2]) - 1e-9));
    }
  };
  SUBCASE("the structured cube carries its features: nothing is released") {
    check(cube_tets(n), 0, -1);
  }
  SUBCASE("a face vertex next to the edge y = z = 0, moved past it, would land on the edge") {
    isotet::TetMesh mesh = cube_tets(n);
    const int i = 2, j = 0, k = 1;  // (0.5, 0, 0.25): on the face y = 0, one edge above the x-axis edge
    const int v = i + (n + 1) * (j + (n + 1) * k);
    REQUIRE(mesh.vertices[std::size_t(v)] == Vector3d(0.5, 0, 0.25));
    // Below z = 0 and in front of y = 0: its face's closest point is on the cube edge, between
    // (0.25, 0, 0) and (0.75, 0, 0), so its triangles with that edge's chain vertices collapse.
    mesh.vertices[std::size_t(v)] = Vector3d(0.5, -0.05, -0.02);
    check(mesh, 1, v);
  }
}

TEST_CASE("release_flattening_constraints: patch vertices go first, corners last, and bad arguments throw") {
  // One tet, its faces all on the boundary; vertex 3 (a patch vertex) is projected between
  // corners 0 and 1, onto the segment joining them: the face 0-1-3 collapses, the patch vertex goes.
  isotet::TetMesh mesh;
  mesh.vertices = {Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(0, 1, 0), Vector3d(0, 0, 1)};
  mesh.tets = {{0, 1, 2, 3}};
  BoundaryClassification c;
  c.kind = {BoundaryClassification::Corner, BoundaryClassification::Corner, BoundaryClassification::Curve,
            BoundaryClassification::Patch};
  c.owner = {0, 1, 0, 0};
  auto onto_x_axis = [&](int v, const Vector3d& p) -> Vector3d { return v == 3 ? Vector3d(0.5, 0, 0) : p; };
  std::vector<signed char> constrained(4, 1);
  const isotet::FeatureRelease r = isotet::release_flattening_constraints(mesh, c, onto_x_axis, 10.0, constrained);
  CHECK(r.flat_faces == 1);  // 0-1-3, three points on a line (0-2-3 and 1-2-3 keep 26.6 and 18.4 degrees)
  CHECK(r.released_vertices == 1);
  CHECK(constrained == std::vector<signed char>{1, 1, 1, 0});
  // Corners alone on a flattened face are released at last: the one whose release opens it (corner
  // 1, projected onto corner 0; releasing corner 0 would leave the two points merged).
  std::vector<signed char> corners_only{1, 1, 0, 0};
  auto collapse = [&](int v, const Vector3d& p) -> Vector3d { return v == 1 ? Vector3d(0, 0, 0) : p; };
  const isotet::FeatureRelease r2 = isotet::release_flattening_constraints(mesh, c, collapse, 10.0, corners_only);
  CHECK(r2.flat_faces == 2);  // 0-1-2 and 0-1-3
  CHECK(r2.released_vertices == 1);
  CHECK(corners_only == std::vector<signed char>{1, 0, 0, 0});
  std::vector<signed char> short_flags(3, 1);
  CHECK_THROWS_AS(isotet::release_flattening_constraints(mesh, c, onto_x_axis, 10.0, short_flags), isotet::InputError);
  CHECK_THROWS_AS(isotet::release_flattening_constraints(mesh, c, onto_x_axis, 0.0, constrained), isotet::InputError);
  CHECK_THROWS_AS(isotet::release_flattening_constraints(mesh, c, onto_x_axis, 60.0, constrained), isotet::InputError);
}

TEST_CASE("classify_boundary: a curve the boundary cannot carry is skipped, the others are kept") {
  // An extra curve across the cube edge y = z = 0, from (0.5, 0, 0.3) on the face y = 0 to
  // (0.5, 0.3, 0) on the face z = 0: its stops, (0.5, 0, 0.25) and (0.5, 0.25, 0) (its midpoint is
  // as near to both), are on either side of that edge's chain, which no path of free boundary
  // vertices crosses.
  const int n = 4;
  const isotet::TetMesh mesh = cube_tets(n);
  const isotet::TriMesh surface = unit_cube_surface();
  isotet::FeatureCurves f = isotet::feature_curves_of_surface(surface);
  isotet::FeatureCurve across;
  across.points = {Vector3d(0.5, 0, 0.3), Vector3d(0.5, 0.3, 0)};
  f.curves.push_back(across);
  const BoundaryClassification c = isotet::classify_boundary(mesh, f, &surface);
  CHECK(c.skipped_curves == std::vector<int>{12});
  REQUIRE(c.curve_chains.size() == 13);
  CHECK(c.curve_chains[12].empty());
  int curves = 0;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    curves += c.kind[v] == BoundaryClassification::Curve;
    if (c.kind[v] == BoundaryClassification::Curve) CHECK(c.owner[v] < 12);
  }
  CHECK(curves == 12 * (n - 1));
  CHECK(c.regions == 6);
  for (std::size_t ci = 0; ci < 12; ++ci) CHECK(c.curve_chains[ci].size() == std::size_t(n + 1));
}
