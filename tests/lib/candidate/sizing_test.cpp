#include "lib/candidate/sizing.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "lib/candidate/candidate_bcc.h"
#include "lib/core/error.h"
#include "lib/numerics/bspline.h"
#include "tests/support/compress_test_meshes.h"

using Eigen::Vector3d;

namespace {

isotet::Grid cube_grid(double half, double voxel) {
  isotet::Grid g;
  const int n = int(std::lround(2 * half / voxel)) + 1;
  g.size = {n, n, n};
  g.origin = Vector3d::Constant(-half);
  g.spacing = Vector3d::Constant(voxel);
  return g;
}

// Levels of the candidate's tets that touch its boundary, within `near` of the given point set's
// filter (a predicate on the tet centroid), counted per level.
template <typename Filter>
std::map<int, int> boundary_levels(const isotet::TetMesh& m, const Filter& where) {
  const auto faces = isotet::boundary_faces(m);
  const auto bv = isotet::boundary_vertices(faces);
  const std::set<int> on(bv.begin(), bv.end());
  const auto& level = m.find_cell_field("level")->values;
  std::map<int, int> out;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    Vector3d c = Vector3d::Zero();
    bool touches = false;
    for (int v : m.tets[t]) {
      c += m.vertices[v] / 4;
      touches |= on.count(v) > 0;
    }
    if (touches && where(c)) ++out[int(level[t])];
  }
  return out;
}

}  // namespace

TEST_CASE("sizing: the required spacing is min(sqrt(8E/kappa), T_in/k, T_out/k), the level the coarsest within it") {
  CHECK(isotet::required_spacing(2.0, INFINITY, INFINITY, 0.01) == doctest::Approx(0.2));  // 2·0.2²/8 = 0.01
  CHECK(isotet::required_spacing(-2.0, INFINITY, INFINITY, 0.01) == doctest::Approx(0.2));  // |κ|
  CHECK(isotet::required_spacing(2.0, 0.3, INFINITY, 0.01) == doctest::Approx(0.15));       // T/k, k = 2
  CHECK(isotet::required_spacing(0.0, 0.9, 0.6, 0.01, 3.0) == doctest::Approx(0.2));        // the gap, k = 3
  CHECK(std::isinf(isotet::required_spacing(0.0, INFINITY, INFINITY, 0.01)));
  // h0 = 1: levels 1, 0.5, 0.25, 0.125.
  CHECK(isotet::level_for_spacing(1.0, 0.3, 0, 3) == 2);
  CHECK(isotet::level_for_spacing(1.0, 0.25, 0, 3) == 2);  // h_l ≤ h_req, equality included
  CHECK(isotet::level_for_spacing(1.0, 5.0, 0, 3) == 0);
  CHECK(isotet::level_for_spacing(1.0, 5.0, 1, 3) == 1);   // never coarser than min_level
  CHECK(isotet::level_for_spacing(1.0, 0.01, 0, 3) == 3);  // capped at levels
  CHECK(isotet::level_for_spacing(1.0, INFINITY, 0, 3) == 0);
}

TEST_CASE("sizing: the medial distance of a slab is half its thickness, of a ball its radius") {
  const double T = 0.6, step = 0.01;
  auto slab = [&](const Vector3d& x) { return std::abs(x.z()) - T / 2; };
  const double in = isotet::medial_distance(slab, Vector3d(0, 0, T / 2), Vector3d(0, 0, -1), -1, step, 5.0);
  CHECK(std::abs(in - T / 2) <= step);
  // Outside an open half-space nothing stops the march: t_max.
  CHECK(isotet::medial_distance(slab, Vector3d(0, 0, T / 2), Vector3d(0, 0, 1), +1, step, 2.0) == doctest::Approx(2.0).epsilon(0.01));
  // A gap of width G between two slabs: the outward medial distance is G/2.
  const double G = 0.2;
  auto two = [&](const Vector3d& x) { return G / 2 - std::abs(x.z()); };  // inside for |z| > G/2
  CHECK(std::abs(isotet::medial_distance(two, Vector3d(0, 0, G / 2), Vector3d(0, 0, -1), +1, step, 5.0) - G / 2) <= step);
  auto ball = [](const Vector3d& x) { return x.norm() - 0.7; };
  CHECK(std::abs(isotet::medial_distance(ball, Vector3d(0.7, 0, 0), Vector3d(-1, 0, 0), -1, step, 5.0) - 0.7) <= step);
}

TEST_CASE("sizing: on a sphere the boundary layer's level follows 1/kappa (sagitta kappa h^2/8 <= E)") {
  // h0 = 0.8 with 3 levels: 0.8, 0.4, 0.2, 0.1. E = 0.0098: radius 1 needs h ≤ sqrt(8 E) = 0.28 →
  // level 2; radius 1/4 needs h ≤ 0.14 → level 3. Thickness 2R / 2 does not bind (≥ 0.25).
  for (const auto& sphere : {std::pair{1.0, 2}, std::pair{0.25, 3}}) {
    const double radius = sphere.first;  // not a structured binding: CAPTURE's lambda takes it (clang 14)
    const int expected = sphere.second;
    CAPTURE(radius);
    const isotet::Sdm sdm =
        isotet::test::sampled_sdm(cube_grid(radius + 0.6, radius / 24), [r = radius](const Vector3d& x) { return x.norm() - r; });
    isotet::CandidateBccOptions o;
    o.spacing = 0.8;
    o.levels = 3;
    o.max_error = 0.0098;
    o.refine_outside_interior = false;
    const isotet::CandidateBccResult c = isotet::candidate_bcc(sdm, o);
    CHECK(isotet::level_for_spacing(0.8, std::sqrt(8 * o.max_error * radius), 0, 3) == expected);
    const auto levels = boundary_levels(c.mesh, [](const Vector3d&) { return true; });
    REQUIRE(!levels.empty());
    CHECK(levels.begin()->first == expected);   // no boundary tet coarser than the bound asks
    CHECK(levels.rbegin()->first == expected);  // and none finer: no level change on the boundary
  }
}

TEST_CASE("sizing: a thin slab gets k tets across, a thick one is coarser") {
  // A flat slab |z| ≤ T/2 (bounded in x, y by a box, whose edges are refined by their curvature):
  // κ = 0 in the middle, so h ≤ T/k alone sets the level there; k = 2.
  for (const auto& slab : {std::pair{0.3, 3}, std::pair{1.2, 1}}) {
    const double T = slab.first;
    const int expected = slab.second;
    CAPTURE(T);
    auto box = [t = T](const Vector3d& x) {
      const Vector3d q = x.cwiseAbs() - Vector3d(1.2, 1.2, t / 2);
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    };
    const isotet::Sdm sdm = isotet::test::sampled_sdm(cube_grid(1.8, 0.025), box);
    isotet::CandidateBccOptions o;
    o.spacing = 0.8;  // levels 0.8, 0.4, 0.2, 0.1: T = 0.3 → 0.15 → level 3; T = 1.2 → 0.6 → level 1
    o.levels = 3;
    o.max_error = 1.0;  // the sagitta does not bind on the flat part
    o.refine_outside_interior = false;
    const isotet::CandidateBccResult c = isotet::candidate_bcc(sdm, o);
    CHECK(isotet::level_for_spacing(0.8, T / 2, 0, 3) == expected);
    const auto levels = boundary_levels(c.mesh, [](const Vector3d& x) { return std::abs(x.x()) < 0.4 && std::abs(x.y()) < 0.4; });
    REQUIRE(!levels.empty());
    CHECK(levels.begin()->first == expected);
    CHECK(levels.rbegin()->first == expected);
    // k tets across: the finest edge there is at most T / k.
    CHECK(std::ldexp(0.8, -expected) <= T / 2 + 1e-12);
  }
}

TEST_CASE("sizing: a saddle is refined like a sphere of the same |kappa|") {
  // z = c (x² − y²): principal curvatures ±2c at the origin. Its SDM near the origin to first
  // order: (z − c(x² − y²)) / |∇|. A sphere of radius 1/(2c) has κ = 2c.
  const double c = 0.5;
  auto saddle = [c](const Vector3d& x) {
    const double g = std::sqrt(1 + 4 * c * c * (x.x() * x.x() + x.y() * x.y()));
    return (x.z() - c * (x.x() * x.x() - x.y() * x.y())) / g;
  };
  auto sphere = [c](const Vector3d& x) { return x.norm() - 1 / (2 * c); };
  const isotet::Sdm s1 = isotet::test::sampled_sdm(cube_grid(1.6, 0.05), saddle);
  const isotet::Sdm s2 = isotet::test::sampled_sdm(cube_grid(1.6, 0.05), sphere);
  const isotet::BsplineVolume b1(s1), b2(s2);
  const auto k1 = isotet::surface_curvatures(b1, Vector3d(0, 0, 0.01));
  const auto k2 = isotet::surface_curvatures(b2, Vector3d(0, 0, 1.01));
  CHECK(k1.mean == doctest::Approx(0).scale(1));
  CHECK(k1.gaussian < 0);  // a saddle
  CHECK(k1.max_abs == doctest::Approx(2 * c).epsilon(0.03));
  CHECK(k2.max_abs == doctest::Approx(2 * c).epsilon(0.03));
  const double E = 0.01;
  for (double h0 : {0.8, 1.0, 1.3}) {
    const int l1 = isotet::level_for_spacing(h0, isotet::required_spacing(k1.max_abs, INFINITY, INFINITY, E), 0, 4);
    const int l2 = isotet::level_for_spacing(h0, isotet::required_spacing(k2.max_abs, INFINITY, INFINITY, E), 0, 4);
    CHECK(l1 == l2);
    CHECK(l1 == isotet::level_for_spacing(h0, std::sqrt(8 * E / (2 * c)), 0, 4));
  }
}

TEST_CASE("sizing: bad error bounds are refused") {
  const isotet::Sdm sdm = isotet::test::sampled_sdm(cube_grid(1.5, 0.1), [](const Vector3d& x) { return x.norm() - 1; });
  isotet::CandidateBccOptions o;
  for (double bad : {-1.0, double(NAN), double(INFINITY)}) {
    o.max_error = bad;
    CHECK_THROWS_AS(isotet::candidate_bcc(sdm, o), isotet::InputError);
  }
  o.max_error = 0.01;
  o.thickness_tets = 0;
  CHECK_THROWS_AS(isotet::candidate_bcc(sdm, o), isotet::InputError);
  o.thickness_tets = 2;
  o.max_error = 0;
  CHECK_THROWS_AS(isotet::error_bound_spacing(sdm, o), isotet::InputError);
  // Without a spacing the bound sets it: h_f = sqrt(8 E R) on the unit sphere (κ = 1).
  o.max_error = 0.02;
  o.levels = 2;
  const double hf = isotet::error_bound_spacing(sdm, o);
  CHECK(hf == doctest::Approx(0.4).epsilon(0.05));
  const isotet::CandidateBccResult c = isotet::candidate_bcc(sdm, o);
  CHECK(c.spacing == doctest::Approx(4 * hf));
}
