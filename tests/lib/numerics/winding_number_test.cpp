#include "lib/numerics/winding_number.h"

#include <doctest/doctest.h>

#include <random>

#include "tests/support/sdm_test_meshes.h"

using Eigen::Vector3d;
using isotet::FastWindingNumber;
using isotet::TriangleBvh;
using isotet::TriMesh;

TEST_CASE("winding_number: solid angle of an octant triangle is 4π/8") {
  const double omega = isotet::triangle_solid_angle({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  CHECK(omega == doctest::Approx(4 * M_PI / 8).epsilon(1e-14));
  CHECK(isotet::triangle_solid_angle({0, 0, 0}, {1, 0, 0}, {0, 0, 1}, {0, 1, 0}) == doctest::Approx(-omega));
}

TEST_CASE("winding_number: exact w is 1 inside and 0 outside a closed icosphere, −1 when flipped") {
  TriMesh m = isotet::test::icosphere(2);
  CHECK(isotet::winding_number_exact(m, {0.1, 0.2, -0.3}) == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(isotet::winding_number_exact(m, {1.5, 0.2, -0.3}) == doctest::Approx(0.0).scale(1).epsilon(1e-12));
  for (auto& f : m.triangles) std::swap(f[1], f[2]);
  CHECK(isotet::winding_number_exact(m, {0.1, 0.2, -0.3}) == doctest::Approx(-1.0).epsilon(1e-12));
}

TEST_CASE("winding_number: fast w agrees with exact w (worst 0.06, mean 0.01) on a torus and an open sphere") {
  const TriMesh torus = isotet::test::torus_mesh(1.0, 0.4, 96, 48);
  TriMesh holed = isotet::test::icosphere(4);  // not const: triangles dropped below
  holed.triangles.resize(holed.triangles.size() - 40);  // open surface: w is not an integer
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.8, 1.8);
  for (const TriMesh* m : {&torus, static_cast<const TriMesh*>(&holed)}) {
    const TriangleBvh bvh(*m);
    const FastWindingNumber fast(bvh);
    double worst = 0, mean = 0;
    for (int q = 0; q < 400; ++q) {
      const Vector3d p(u(rng), u(rng), 0.5 * u(rng));
      const double error = std::abs(fast(p) - isotet::winding_number_exact(*m, p));
      worst = std::max(worst, error);
      mean += error / 400;
    }
    CHECK(worst < 0.06);
    CHECK(mean < 0.01);
  }
}

TEST_CASE("winding_number: back-to-back duplicate faces cancel, same-side duplicates add") {
  TriMesh m = isotet::test::icosphere(2);
  TriMesh sheet = m;
  // A zero-thickness sheet: a disc of the sphere's faces with both orientations, placed inside.
  for (int t = 0; t < 30; ++t) {
    auto f = m.triangles[t];
    sheet.triangles.push_back(f);
    std::swap(f[1], f[2]);
    sheet.triangles.push_back(f);
  }
  CHECK(isotet::winding_number_exact(sheet, {0.05, 0.1, 0.1}) == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(isotet::winding_number_exact(sheet, {2.0, 0.1, 0.1}) == doctest::Approx(0.0).scale(1).epsilon(1e-12));
  const TriangleBvh bvh(sheet), plain_bvh(m);
  const FastWindingNumber fast(bvh), plain(plain_bvh);
  for (const Vector3d& p : {Vector3d(0.05, 0.1, 0.1), Vector3d(2.0, 0.1, 0.1), Vector3d(0.5, 0.5, 0.3)})
    CHECK(std::abs(fast(p) - plain(p)) < 5e-3);
  CHECK(fast({0.05, 0.1, 0.1}) > 0.9);
  CHECK(fast({2.0, 0.1, 0.1}) < 0.1);
  TriMesh doubled = m;
  doubled.triangles.insert(doubled.triangles.end(), m.triangles.begin(), m.triangles.end());
  CHECK(isotet::winding_number_exact(doubled, {0.05, 0.1, 0.1}) == doctest::Approx(2.0).epsilon(1e-12));
}

TEST_CASE("winding_number: an open sphere still reads inside and outside away from its hole") {
  TriMesh m = isotet::test::icosphere(3);
  // Remove the faces around the +z pole (a hole of ~20° radius).
  std::vector<std::array<int, 3>> kept;
  for (const auto& f : m.triangles) {
    const Vector3d c = (m.vertices[f[0]] + m.vertices[f[1]] + m.vertices[f[2]]) / 3.0;
    if (c.normalized().z() < 0.94) kept.push_back(f);
  }
  REQUIRE(kept.size() < m.triangles.size());
  m.triangles = kept;
  const TriangleBvh bvh(m);
  const FastWindingNumber fast(bvh);
  CHECK(fast({0, 0, 0}) > 0.9);
  CHECK(fast({0, 0, -0.8}) > 0.95);
  CHECK(fast({0, 0, 1.5}) < 0.1);
  CHECK(fast({0, 0, 0.9}) > 0.5);  // just inside, under the hole: still more inside than out
}

TEST_CASE("winding_number: an empty mesh has w = 0 everywhere") {
  const TriMesh empty;
  const TriangleBvh bvh(empty);
  CHECK(FastWindingNumber(bvh)({0, 0, 0}) == 0.0);
}
