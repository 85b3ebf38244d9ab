#include "lib/sdm/sdm_from_mesh.h"

#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <random>

#include "lib/numerics/bvh.h"
#include "formats/registry.h"
#include "lib/core/error.h"
#include "lib/numerics/winding_number.h"
#include "tests/support/sdm_test_meshes.h"
#include "tests/test_support.h"

using Eigen::Vector3d;
using isotet::Sdm;
using isotet::SdmFromMeshOptions;
using isotet::TriMesh;

namespace {

double brute_force_distance(const TriMesh& m, const Vector3d& p) {
  double best = INFINITY;
  for (const auto& f : m.triangles)
    best = std::min(best, isotet::squared_distance_to_triangle(p, m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]));
  return std::sqrt(best);
}

SdmFromMeshOptions at_resolution(int resolution, bool exact = false) {
  SdmFromMeshOptions o;
  o.resolution = resolution;
  o.exact = exact;
  o.padding = 6;  // the tests sample the grid: keep most of it near the object
  return o;
}

// Counts samples whose sign disagrees with `inside` (negative inside), skipping |margin| samples.
template <class Inside>
int sign_mismatches(const Sdm& sdm, Inside inside) {
  int bad = 0;
  for (int k = 0; k < sdm.grid.size[2]; ++k)
    for (int j = 0; j < sdm.grid.size[1]; ++j)
      for (int i = 0; i < sdm.grid.size[0]; ++i) {
        const int expected = inside(sdm.grid.world(i, j, k));  // 1 inside, 0 outside, -1 don't care
        if (expected < 0) continue;
        if ((sdm.at(i, j, k) < 0) != (expected == 1)) ++bad;
      }
  return bad;
}

}  // namespace

TEST_CASE("sdm_from_mesh: grid overlays the mesh: origin, spacing, size, float32") {
  const TriMesh box = isotet::test::box_mesh({-1, -0.5, 0}, {1, 0.5, 0.5});
  SdmFromMeshOptions o;
  o.voxel_size = 0.1;
  o.padding = 3;
  const Sdm sdm = isotet::sdm_from_mesh(box, o);
  CHECK(sdm.type == isotet::ScalarType::Float32);
  CHECK(sdm.grid.size == std::array<int, 3>{21 + 6, 11 + 6, 6 + 6});
  CHECK((sdm.grid.origin - Vector3d(-1.3, -0.8, -0.3)).norm() < 1e-12);
  CHECK(sdm.grid.spacing == Vector3d::Constant(0.1));
  // A sample on the face x = -1 has distance 0; the centre is 0.25 inside.
  CHECK(std::abs(sdm.at(3, 8, 6)) < 1e-12);
  CHECK(sdm.at(13, 8, 5) == doctest::Approx(-0.2).epsilon(1e-12));  // (0, 0, 0.2): 0.2 from z = 0
  SdmFromMeshOptions r;
  r.resolution = 20;  // 20 cells on x: voxel 0.1 again
  CHECK(isotet::sdm_from_mesh(box, r).grid.spacing[0] == doctest::Approx(0.1));
}

TEST_CASE("sdm_from_mesh: band distances equal brute force on an icosphere and a cube") {
  const TriMesh sphere = isotet::test::icosphere(3, 1.0, {0.1, -0.2, 0.05});
  const TriMesh cube = isotet::test::box_mesh({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  for (const TriMesh* m : {&sphere, &cube}) {
    const SdmFromMeshOptions o = at_resolution(24);
    const Sdm sdm = isotet::sdm_from_mesh(*m, o);
    const double h = sdm.grid.spacing[0];
    int checked = 0, bad = 0;
    const int step = isotet::test::kSanitizerBuild ? 2 : 1;  // every 8th sample there
    for (int k = 0; k < sdm.grid.size[2]; k += step)
      for (int j = 0; j < sdm.grid.size[1]; j += step)
        for (int i = 0; i < sdm.grid.size[0]; i += step) {
          const double exact = brute_force_distance(*m, sdm.grid.world(i, j, k));
          if (exact > o.band * h) continue;
          ++checked;
          if (std::abs(std::abs(sdm.at(i, j, k)) - exact) > 1e-5 * exact + 1e-12) ++bad;
        }
    CHECK(checked > 1000 / (step * step * step));
    CHECK(bad == 0);
  }
}

TEST_CASE("sdm_from_mesh: the band by BVH search and by triangle scatter agree exactly") {
  const TriMesh sphere = isotet::test::icosphere(3, 1.0, {0.1, -0.2, 0.05});
  TriMesh torus = isotet::test::torus_mesh(1.0, 0.35, 64, 32);
  for (const TriMesh* m : {&sphere, static_cast<const TriMesh*>(&torus)}) {
    SdmFromMeshOptions o = at_resolution(40);
    o.band_method = SdmFromMeshOptions::Band::Search;
    const Sdm search = isotet::sdm_from_mesh(*m, o);
    o.band_method = SdmFromMeshOptions::Band::Scatter;
    const Sdm scatter = isotet::sdm_from_mesh(*m, o);
    REQUIRE(search.values.size() == scatter.values.size());
    const double h = search.grid.spacing[0];
    int band = 0, differ = 0;
    double worst = 0;  // outside the band: ties between equally close triangles may propagate differently
    for (std::size_t s = 0; s < search.values.size(); ++s) {
      if (std::abs(search.values[s]) <= o.band * h) {
        ++band;
        differ += search.values[s] != scatter.values[s];
      }
      worst = std::max(worst, std::abs(search.values[s] - scatter.values[s]));
    }
    CHECK(band > 5000);
    CHECK(differ == 0);
    CHECK(worst <= h);
  }
}

TEST_CASE("sdm_from_mesh: outside the band the distance is an upper bound within one voxel of exact") {
  const TriMesh torus = isotet::test::torus_mesh(1.0, 0.35, 64, 32);
  TriMesh two = isotet::test::icosphere(2, 0.5, {-0.6, 0, 0});
  const TriMesh other = isotet::test::icosphere(2, 0.3, {0.5, 0.1, 0.2});
  for (const auto& f : other.triangles)
    two.triangles.push_back({f[0] + int(two.vertices.size()), f[1] + int(two.vertices.size()), f[2] + int(two.vertices.size())});
  two.vertices.insert(two.vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const TriMesh* m : {&torus, static_cast<const TriMesh*>(&two)}) {
    SdmFromMeshOptions o = at_resolution(48);
    o.padding = 12;
    o.band = 2;
    const Sdm fast = isotet::sdm_from_mesh(*m, o);
    o.exact = true;
    const Sdm exact = isotet::sdm_from_mesh(*m, o);
    const double h = fast.grid.spacing[0];
    double worst_over = 0, worst_under = 0;
    int sign_differs = 0;
    for (std::size_t s = 0; s < fast.values.size(); ++s) {
      const double e = std::abs(exact.values[s]), f = std::abs(fast.values[s]);
      worst_over = std::max(worst_over, f - e);
      worst_under = std::max(worst_under, e - f);
      if ((fast.values[s] < 0) != (exact.values[s] < 0)) ++sign_differs;
    }
    MESSAGE("largest overestimate outside the band: " << worst_over / h << " voxel");
    CHECK(worst_over <= h);
    CHECK(worst_under <= 1e-12);
    CHECK(sign_differs == 0);
  }
}

TEST_CASE("sdm_from_mesh: sign agrees with the analytic sphere and torus") {
  const TriMesh sphere = isotet::test::icosphere(4, 1.0);
  const Sdm s = isotet::sdm_from_mesh(sphere, at_resolution(40));
  CHECK(sign_mismatches(s, [](const Vector3d& p) { return std::abs(p.norm() - 1) < 0.01 ? -1 : int(p.norm() < 1); }) == 0);
  const double R = 1.0, r = 0.4;
  const TriMesh torus = isotet::test::torus_mesh(R, r, 128, 64);
  const Sdm t = isotet::sdm_from_mesh(torus, at_resolution(48));
  auto torus_sdf = [&](const Vector3d& p) { return std::hypot(std::hypot(p.x(), p.y()) - R, p.z()) - r; };
  CHECK(sign_mismatches(t, [&](const Vector3d& p) { return std::abs(torus_sdf(p)) < 0.01 ? -1 : int(torus_sdf(p) < 0); }) == 0);
}

TEST_CASE("sdm_from_mesh: an open (holed) sphere keeps the right sign away from the hole") {
  TriMesh m = isotet::test::icosphere(3);
  std::vector<std::array<int, 3>> kept;
  for (const auto& f : m.triangles) {
    const Vector3d c = (m.vertices[f[0]] + m.vertices[f[1]] + m.vertices[f[2]]) / 3.0;
    if (c.normalized().z() < 0.94) kept.push_back(f);  // a hole of about 20° around +z
  }
  REQUIRE(kept.size() + 20 < m.triangles.size());
  m.triangles = kept;
  const Sdm sdm = isotet::sdm_from_mesh(m, at_resolution(32));
  const Vector3d pole(0, 0, 1);
  CHECK(sign_mismatches(sdm, [&](const Vector3d& p) {
          if (std::abs(p.norm() - 1) < 0.02 || (p - pole).norm() < 0.6) return -1;
          return int(p.norm() < 1);
        }) == 0);
}

TEST_CASE("sdm_from_mesh: duplicate, degenerate and globally flipped faces give the clean result") {
  const TriMesh clean = isotet::test::icosphere(3);
  // exact: propagated distances depend on tie-breaks between equally close triangles
  const Sdm reference = isotet::sdm_from_mesh(clean, at_resolution(24, true));
  TriMesh messy = clean;
  for (int t = 0; t < 200; ++t) {
    auto f = clean.triangles[t];
    messy.triangles.push_back(f);  // same-side duplicate
    messy.triangles.push_back(f);  // and a back-to-back pair on top of it
    std::swap(f[1], f[2]);
    messy.triangles.push_back(f);
  }
  const auto f0 = clean.triangles[0];
  messy.triangles.push_back({f0[0], f0[0], f0[0]});  // degenerate: a point on the surface
  messy.triangles.push_back({f0[0], f0[1], f0[0]});  // degenerate: an edge of the surface
  messy.vertices.push_back({7, 7, 7});   // unreferenced, outside the box
  const Sdm a = isotet::sdm_from_mesh(messy, at_resolution(24, true));
  TriMesh flipped = clean;
  for (auto& f : flipped.triangles) std::swap(f[1], f[2]);
  const Sdm b = isotet::sdm_from_mesh(flipped, at_resolution(24, true));
  REQUIRE(a.values.size() == reference.values.size());
  REQUIRE(b.values.size() == reference.values.size());
  double worst_a = 0, worst_b = 0;  // rounding differs in the closest-point formulas, signs must not
  for (std::size_t s = 0; s < reference.values.size(); ++s) {
    worst_a = std::max(worst_a, std::abs(a.values[s] - reference.values[s]));
    worst_b = std::max(worst_b, std::abs(b.values[s] - reference.values[s]));
  }
  CHECK(worst_a < 1e-12);
  CHECK(worst_b < 1e-12);
}

TEST_CASE("sdm_from_mesh: a few flipped faces only disturb the sign close to them") {
  TriMesh m = isotet::test::icosphere(3);
  std::vector<Vector3d> flipped_centres;
  for (std::size_t t = 0; t < m.triangles.size(); t += 97) {
    auto& f = m.triangles[t];
    flipped_centres.push_back((m.vertices[f[0]] + m.vertices[f[1]] + m.vertices[f[2]]) / 3.0);
    std::swap(f[1], f[2]);
  }
  const Sdm sdm = isotet::sdm_from_mesh(m, at_resolution(32));
  CHECK(sign_mismatches(sdm, [&](const Vector3d& p) {
          if (std::abs(p.norm() - 1) < 0.02) return -1;
          for (const auto& c : flipped_centres)
            if ((p - c).norm() < 0.25) return -1;
          return int(p.norm() < 1);
        }) == 0);
}

TEST_CASE("sdm_from_mesh: results do not depend on the thread count") {
  const TriMesh torus = isotet::test::torus_mesh(1.0, 0.3, 48, 24);
  const int threads = omp_get_max_threads();
  for (auto method : {SdmFromMeshOptions::Band::Search, SdmFromMeshOptions::Band::Scatter}) {
    SdmFromMeshOptions o = at_resolution(32);
    o.band_method = method;
    omp_set_num_threads(1);
    const Sdm one = isotet::sdm_from_mesh(torus, o);
    omp_set_num_threads(3);
    const Sdm three = isotet::sdm_from_mesh(torus, o);
    omp_set_num_threads(threads);
    CHECK(one.values == three.values);
  }
}

TEST_CASE("sdm_from_mesh: bad input throws InputError or ResourceError with the size needed") {
  const TriMesh sphere = isotet::test::icosphere(1);
  TriMesh empty;
  CHECK_THROWS_AS(isotet::sdm_from_mesh(empty), isotet::InputError);
  TriMesh no_faces = sphere;
  no_faces.triangles.clear();
  CHECK_THROWS_WITH_AS(isotet::sdm_from_mesh(no_faces), "mesh: mesh has no faces", isotet::InputError);
  TriMesh nan = sphere;
  nan.vertices[3].y() = NAN;
  CHECK_THROWS_WITH_AS(isotet::sdm_from_mesh(nan), "mesh: vertex 3 is NaN or infinite", isotet::InputError);
  TriMesh bad_index = sphere;
  bad_index.triangles[0][1] = 1000;
  CHECK_THROWS_AS(isotet::sdm_from_mesh(bad_index), isotet::InputError);
  SdmFromMeshOptions tiny;
  tiny.voxel_size = 1e-6;
  tiny.name = "ball.ply";
  try {
    isotet::sdm_from_mesh(sphere, tiny);
    FAIL("expected ResourceError");
  } catch (const isotet::ResourceError& e) {
    const std::string what = e.what();
    CHECK(what.rfind("ball.ply: SDM of 2000033x", 0) == 0);  // 2/1e-6 + 1 + 2·16 padding
    CHECK(what.find("would need") != std::string::npos);
  }
  SdmFromMeshOptions negative;
  negative.voxel_size = -1;
  CHECK_THROWS_AS(isotet::sdm_from_mesh(sphere, negative), isotet::InputError);
  SdmFromMeshOptions thin;
  thin.band = 0.5;
  CHECK_THROWS_AS(isotet::sdm_from_mesh(sphere, thin), isotet::InputError);
  TriMesh point;
  point.vertices = {{1, 1, 1}};
  point.triangles = {{0, 0, 0}};
  CHECK_THROWS_WITH_AS(isotet::sdm_from_mesh(point), "mesh: mesh has zero extent; give a voxel size", isotet::InputError);
}

TEST_CASE("sdm_from_mesh: the bundled dragon (res4: duplicate sheets, non-manifold edges) agrees with exact w") {
  const TriMesh dragon = isotet::formats::read_surface(ISOTET_SAMPLES_DIR "/dragon/dragon_vrip_res4.ply");
  REQUIRE(dragon.triangles.size() == 11102);
  const Sdm sdm = isotet::sdm_from_mesh(dragon, at_resolution(48));
  const double h = sdm.grid.spacing[0];
  int checked = 0, disagree = 0, inside = 0;
  std::mt19937 rng(23);
  for (int q = 0; q < 4000 && checked < 300; ++q) {
    const int i = int(rng() % sdm.grid.size[0]), j = int(rng() % sdm.grid.size[1]), k = int(rng() % sdm.grid.size[2]);
    if (std::abs(sdm.at(i, j, k)) < h) continue;  // w is steep right at the surface
    ++checked;
    const bool in = isotet::winding_number_exact(dragon, sdm.grid.world(i, j, k)) > 0.5;
    inside += in;
    if (in != (sdm.at(i, j, k) < 0)) ++disagree;
  }
  CHECK(checked == 300);
  CHECK(inside > 10);
  CHECK(disagree == 0);
}
