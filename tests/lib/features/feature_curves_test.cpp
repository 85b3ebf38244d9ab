// Feature curves: sharp edges, hole rims and non-manifold edges of surfaces; the rim of an
// object cut by the SDM's box. Truths: the cube's 12 edges and 8 corners, circles of known radius.
#include "lib/features/feature_curves.h"

#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "formats/registry.h"
#include "lib/core/error.h"

using isotet::FeatureCurveOptions;
using isotet::FeatureCurves;
using isotet::TriMesh;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Axis-aligned cube [0,1]³, two outward triangles per face.
TriMesh unit_cube() {
  TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back(Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// A tube of radius r along z, `sides` around, `rings` + 1 rings over [0, length], with or without
// the caps (a fan around a centre vertex at each end).
TriMesh tube(double r, double length, int sides, int rings, bool caps) {
  TriMesh m;
  for (int k = 0; k <= rings; ++k)
    for (int i = 0; i < sides; ++i) {
      const double a = 2 * kPi * i / sides;
      m.vertices.push_back(Vector3d(r * std::cos(a), r * std::sin(a), length * k / rings));
    }
  auto at = [&](int k, int i) { return k * sides + (i % sides); };
  for (int k = 0; k < rings; ++k)
    for (int i = 0; i < sides; ++i) {
      m.triangles.push_back({at(k, i), at(k, i + 1), at(k + 1, i + 1)});
      m.triangles.push_back({at(k, i), at(k + 1, i + 1), at(k + 1, i)});
    }
  if (caps) {
    const int bottom = int(m.vertices.size());
    m.vertices.push_back(Vector3d(0, 0, 0));
    const int top = int(m.vertices.size());
    m.vertices.push_back(Vector3d(0, 0, length));
    for (int i = 0; i < sides; ++i) {
      m.triangles.push_back({bottom, at(0, i + 1), at(0, i)});
      m.triangles.push_back({top, at(rings, i), at(rings, i + 1)});
    }
  }
  return m;
}

// Every curve of `f` is a polyline from one corner to another (or closed): its ends are corners.
void check_ends_are_corners(const FeatureCurves& f) {
  for (const auto& c : f.curves) {
    if (c.closed) continue;
    for (const Vector3d& end : {c.points.front(), c.points.back()}) {
      bool found = false;
      for (const auto& k : f.corners) found |= (k - end).norm() == 0.0;
      CHECK(found);
    }
  }
}

// Sphere SDM |x − c| − r sampled on an n³ grid of spacing 1 at the origin.
isotet::Sdm sphere_sdm(int n, const Vector3d& centre, double r) {
  isotet::Sdm s;
  s.grid.size = {n, n, n};
  s.values.resize(s.grid.sample_count());
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) s.at(i, j, k) = (Vector3d(i, j, k) - centre).norm() - r;
  return s;
}

}  // namespace

TEST_CASE("feature_curves_of_surface: a cube has 12 straight curves between 8 corners, 6 patches") {
  const FeatureCurves f = isotet::feature_curves_of_surface(unit_cube());
  CHECK(f.curves.size() == 12);
  CHECK(f.corners.size() == 8);
  CHECK(f.sharp_edges == 12);
  CHECK(f.hole_edges == 0);
  CHECK(f.patch_count == 6);
  for (const auto& c : f.curves) {
    CHECK_FALSE(c.closed);
    REQUIRE(c.points.size() == 2);
    CHECK((c.points[1] - c.points[0]).norm() == doctest::Approx(1.0));  // a cube edge, not a face diagonal
  }
  for (const auto& k : f.corners)  // the corners are the cube's vertices
    CHECK(((k.array() == 0.0) || (k.array() == 1.0)).all());
  check_ends_are_corners(f);
  // Each face's two triangles form one patch, different faces different patches.
  for (int face = 0; face < 6; ++face) CHECK(f.triangle_patch[2 * face] == f.triangle_patch[2 * face + 1]);
  CHECK(f.triangle_patch[0] != f.triangle_patch[2]);
}

TEST_CASE("feature_curves_of_surface: the feature angle decides (cube edges are 90 degrees)") {
  FeatureCurveOptions o;
  o.feature_angle = 89.0;
  CHECK(isotet::feature_curves_of_surface(unit_cube(), o).curves.size() == 12);
  o.feature_angle = 91.0;
  const FeatureCurves f = isotet::feature_curves_of_surface(unit_cube(), o);
  CHECK(f.empty());
  CHECK(f.patch_count == 1);
  for (double bad : {0.0, 180.0, -5.0, 200.0, double(NAN)}) {
    o.feature_angle = bad;
    CHECK_THROWS_AS(isotet::feature_curves_of_surface(unit_cube(), o), isotet::InputError);
  }
}

TEST_CASE("feature_curves_of_surface: split vertices are welded, inconsistent orientation is tolerated") {
  TriMesh split = unit_cube();
  TriMesh soup;  // every triangle with its own three vertices, one triangle flipped
  for (std::size_t t = 0; t < split.triangles.size(); ++t) {
    auto tri = split.triangles[t];
    if (t == 3) std::swap(tri[1], tri[2]);
    const int base = int(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(split.vertices[tri[k]]);
    soup.triangles.push_back({base, base + 1, base + 2});
  }
  const FeatureCurves f = isotet::feature_curves_of_surface(soup);
  CHECK(f.curves.size() == 12);
  CHECK(f.corners.size() == 8);
  CHECK(f.welded_vertices.size() == 8);
}

TEST_CASE("feature_curves_of_surface: a capped cylinder has two closed circles and no corner") {
  const double r = 2.0, length = 3.0;
  const FeatureCurves f = isotet::feature_curves_of_surface(tube(r, length, 32, 4, true));
  CHECK(f.corners.empty());
  REQUIRE(f.curves.size() == 2);
  CHECK(f.patch_count == 3);
  for (const auto& c : f.curves) {
    CHECK(c.closed);
    CHECK(c.points.size() == 32);
    for (const auto& p : c.points) {
      CHECK(std::hypot(p.x(), p.y()) == doctest::Approx(r));
      CHECK((p.z() == 0.0 || p.z() == length));
    }
  }
  CHECK(f.curves[0].points[0].z() != f.curves[1].points[0].z());
}

TEST_CASE("feature_curves_of_surface: an open tube gives the rims of its two holes") {
  const FeatureCurves f = isotet::feature_curves_of_surface(tube(1.0, 2.0, 24, 3, false));
  CHECK(f.hole_edges == 48);
  CHECK(f.sharp_edges == 0);
  CHECK(f.corners.empty());
  REQUIRE(f.curves.size() == 2);
  for (const auto& c : f.curves) CHECK((c.closed && c.points.size() == 24));
}

TEST_CASE("feature_curves_of_surface: a polyline turning sharper than the corner angle gets a corner") {
  // An open square sheet (two triangles): its rim turns 90 degrees at each of its 4 vertices.
  TriMesh sheet;
  sheet.vertices = {Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(1, 1, 0), Vector3d(0, 1, 0)};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  FeatureCurves f = isotet::feature_curves_of_surface(sheet);
  CHECK(f.hole_edges == 4);
  CHECK(f.corners.size() == 4);
  CHECK(f.curves.size() == 4);
  check_ends_are_corners(f);
  FeatureCurveOptions o;
  o.corner_angle = 95.0;  // the 90 degree turns are allowed: one closed loop
  f = isotet::feature_curves_of_surface(sheet, o);
  CHECK(f.corners.empty());
  REQUIRE(f.curves.size() == 1);
  CHECK(f.curves[0].closed);
  CHECK(f.curves[0].points.size() == 4);
}

TEST_CASE("feature_curves_of_surface: a non-manifold edge (three sheets on one edge) ends curves at corners") {
  TriMesh fin;
  fin.vertices = {Vector3d(0, 0, 0), Vector3d(0, 0, 1), Vector3d(1, 0, 0.5), Vector3d(-1, 0.2, 0.5), Vector3d(0, 1, 0.5)};
  fin.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  const FeatureCurves f = isotet::feature_curves_of_surface(fin);
  CHECK(f.nonmanifold_edges == 1);
  CHECK(f.hole_edges == 6);
  CHECK(f.corners.size() == 5);  // the edge's two ends (degree 4) and the sheets' apexes (rims turn ~127 degrees)
  CHECK(f.curves.size() == 7);   // the shared edge and the six rim edges
  check_ends_are_corners(f);
  CHECK(f.patch_count == 3);
  FeatureCurveOptions o;
  o.corner_angle = 170.0;
  const FeatureCurves g = isotet::feature_curves_of_surface(fin, o);
  CHECK(g.corners.size() == 2);  // the non-manifold edge's ends stay corners whatever the angle
  CHECK(g.curves.size() == 4);   // the shared edge, and each sheet's two-edge rim from end to end
  check_ends_are_corners(g);
}

TEST_CASE("feature_curves_of_surface: degenerate and empty inputs") {
  TriMesh flat = unit_cube();
  flat.vertices.push_back(Vector3d(5, 5, 5));
  flat.vertices.push_back(Vector3d(6, 6, 6));
  flat.vertices.push_back(Vector3d(7, 7, 7));
  flat.triangles.push_back({8, 9, 10});  // zero area: ignored, not a sheet with a rim
  const FeatureCurves f = isotet::feature_curves_of_surface(flat);
  CHECK(f.curves.size() == 12);
  CHECK(f.triangle_patch.back() == -1);
  TriMesh bad = unit_cube();
  bad.vertices[0].x() = NAN;
  CHECK_THROWS_AS(isotet::feature_curves_of_surface(bad), isotet::Error);
}

TEST_CASE("feature_curves_of_surface: the bundled cube and cylinder (samples/sharp)") {
  const TriMesh cube = isotet::formats::read_surface(std::string(ISOTET_SAMPLES_DIR) + "/sharp/cube.obj");
  FeatureCurves f = isotet::feature_curves_of_surface(cube);
  CHECK(f.curves.size() == 12);
  CHECK(f.corners.size() == 8);
  const TriMesh cyl = isotet::formats::read_surface(std::string(ISOTET_SAMPLES_DIR) + "/sharp/cylinder.obj");
  f = isotet::feature_curves_of_surface(cyl);
  CHECK(f.corners.empty());
  REQUIRE(f.curves.size() == 2);
  CHECK(f.curves[0].closed);
  CHECK(f.curves[1].closed);
  CHECK(f.hole_edges == 0);
}

TEST_CASE("feature_curves_of_sdm: a sphere cut by one box face gives one closed rim of radius sqrt(r^2 - d^2)") {
  const int n = 40;
  const double r = 12.0, d = 5.0;  // centre 5 samples inside the face i = 0
  const isotet::Sdm s = sphere_sdm(n, Vector3d(d, 19.3, 20.1), r);
  const FeatureCurves f = isotet::feature_curves_of_sdm(s);
  CHECK(f.corners.empty());
  REQUIRE(f.curves.size() == 1);
  const auto& c = f.curves[0];
  CHECK(c.closed);
  const double rim = std::sqrt(r * r - d * d);
  CHECK(c.points.size() > 40);
  double worst = 0;
  for (const auto& p : c.points) {
    CHECK(p.x() == 0.0);
    worst = std::max(worst, std::abs(std::hypot(p.y() - 19.3, p.z() - 20.1) - rim));
  }
  CHECK(worst < 0.05);  // linear interpolation of |x| - r between samples: O(h²/r)
  // Inside everywhere but through no face: nothing; outside everywhere: nothing.
  CHECK(isotet::feature_curves_of_sdm(sphere_sdm(20, Vector3d(10, 10, 10), 5)).empty());
}

TEST_CASE("feature_curves_of_sdm: a sphere around a box corner gives 3 rim arcs, 3 box-edge creases, 4 corners") {
  const double r = 9.0;
  const isotet::Sdm s = sphere_sdm(20, Vector3d(0, 0, 0), r);
  const FeatureCurves f = isotet::feature_curves_of_sdm(s);
  CHECK(f.corners.size() == 4);  // the box corner and the rim's three crossings of the box edges
  CHECK(f.curves.size() == 6);
  check_ends_are_corners(f);
  int arcs = 0, edges = 0;
  for (const auto& c : f.curves) {
    CHECK_FALSE(c.closed);
    bool on_sphere = true;
    for (const auto& p : c.points) on_sphere &= std::abs(p.norm() - r) < 0.05;
    const bool on_axis = (c.points.front() - c.points.back()).norm() == doctest::Approx(r).epsilon(1e-9);
    arcs += on_sphere && !on_axis;
    edges += on_axis;
  }
  CHECK(arcs == 3);
  CHECK(edges == 3);
  bool origin = false;
  for (const auto& k : f.corners) origin |= k.isZero();
  CHECK(origin);
}

TEST_CASE("feature_curves_of_sdm: world placement follows the grid (spacing, origin)") {
  isotet::Sdm s = sphere_sdm(30, Vector3d(3, 15, 15), 10.0);
  s.grid.spacing = Vector3d(0.5, 0.5, 0.5);
  s.grid.origin = Vector3d(100, 0, 0);
  for (double& v : s.values) v *= 0.5;  // world distances
  const FeatureCurves f = isotet::feature_curves_of_sdm(s);
  REQUIRE(f.curves.size() == 1);
  for (const auto& p : f.curves[0].points) {
    CHECK(p.x() == 100.0);
    CHECK(std::hypot(p.y() - 7.5, p.z() - 7.5) == doctest::Approx(std::sqrt(100.0 - 9.0) * 0.5).epsilon(0.01));
  }
}
