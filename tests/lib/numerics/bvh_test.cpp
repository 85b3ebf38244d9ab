#include "lib/numerics/bvh.h"

#include <doctest/doctest.h>

#include <omp.h>

#include <random>

#include "tests/support/sdm_test_meshes.h"

using Eigen::Vector3d;
using isotet::TriangleBvh;
using isotet::TriMesh;

namespace {

TriangleBvh::Hit brute_force(const TriMesh& m, const Vector3d& p) {
  TriangleBvh::Hit best;
  best.squared_distance = INFINITY;
  for (int t = 0; t < int(m.triangles.size()); ++t) {
    const auto& f = m.triangles[t];
    const Vector3d q = isotet::closest_point_on_triangle(p, m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]);
    const double d2 = (q - p).squaredNorm();
    if (d2 < best.squared_distance) best.squared_distance = d2, best.point = q, best.triangle = t;
  }
  return best;
}

// A random soup with degenerate members: segments, points, exact duplicates.
TriMesh random_soup(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), small(-0.05, 0.05);
  TriMesh m;
  for (int t = 0; t < n; ++t) {
    const Vector3d a(u(rng), u(rng), u(rng));
    Vector3d b = a + Vector3d(small(rng), small(rng), small(rng)), c = a + Vector3d(small(rng), small(rng), small(rng));
    if (t % 17 == 0) c = 0.5 * (a + b);  // collinear
    if (t % 23 == 0) b = c = a;          // a point
    const int base = int(m.vertices.size());
    m.vertices.insert(m.vertices.end(), {a, b, c});
    m.triangles.push_back({base, base + 1, base + 2});
    if (t % 29 == 0) m.triangles.push_back({base, base + 1, base + 2});  // duplicate
  }
  return m;
}

}  // namespace

TEST_CASE("bvh: closest point on a triangle in each Voronoi region") {
  const Vector3d a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
  auto cp = [&](const Vector3d& p) { return isotet::closest_point_on_triangle(p, a, b, c); };
  CHECK((cp({-1, -1, 3}) - a).norm() == 0);                              // vertex a
  CHECK((cp({3, -1, -2}) - b).norm() == 0);                              // vertex b
  CHECK((cp({-1, 3, 1}) - c).norm() == 0);                               // vertex c
  CHECK((cp({1, -2, 5}) - Vector3d(1, 0, 0)).norm() < 1e-15);            // edge ab
  CHECK((cp({-3, 1, 5}) - Vector3d(0, 1, 0)).norm() < 1e-15);            // edge ac
  CHECK((cp({2, 2, -1}) - Vector3d(1, 1, 0)).norm() < 1e-15);            // edge bc
  CHECK((cp({0.5, 0.25, -7}) - Vector3d(0.5, 0.25, 0)).norm() < 1e-15);  // face
  CHECK(isotet::squared_distance_to_triangle({0.5, 0.25, -7}, a, b, c) == doctest::Approx(49.0));
}

TEST_CASE("bvh: degenerate triangles give the closest point on their segment or point") {
  const Vector3d a(0, 0, 0), b(2, 0, 0), mid(1, 0, 0);
  // collinear triangle a, b, mid: the segment [a, b]
  CHECK((isotet::closest_point_on_triangle({0.5, 3, 0}, a, b, mid) - Vector3d(0.5, 0, 0)).norm() < 1e-15);
  CHECK((isotet::closest_point_on_triangle({5, 1, 1}, a, mid, b) - b).norm() < 1e-15);
  // all corners equal: the point
  CHECK((isotet::closest_point_on_triangle({5, 1, 1}, mid, mid, mid) - mid).norm() == 0);
  CHECK(isotet::closest_point_on_triangle({0.3, 0.1, 0}, a, b, b).allFinite());
}

TEST_CASE("bvh: closest hits equal brute force on an icosphere and on a degenerate soup") {
  const TriMesh sphere = isotet::test::icosphere(3, 1.0);
  const TriMesh soup = random_soup(3000, 7);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.6, 1.6);
  for (const TriMesh* m : {&sphere, &soup}) {
    const TriangleBvh bvh(*m);
    CHECK(bvh.depth() < 64);
    int mismatches = 0;
    for (int q = 0; q < 2000; ++q) {
      const Vector3d p(u(rng), u(rng), u(rng));
      const auto hit = bvh.closest(p), ref = brute_force(*m, p);
      if (std::abs(hit.squared_distance - ref.squared_distance) > 1e-14 * (1 + ref.squared_distance)) ++mismatches;
      if (hit.triangle < 0 || std::abs((hit.point - p).squaredNorm() - hit.squared_distance) > 1e-14) ++mismatches;
    }
    CHECK(mismatches == 0);
  }
}

TEST_CASE("bvh: max_squared_distance prunes and returns triangle -1 when nothing is closer") {
  const TriMesh sphere = isotet::test::icosphere(2, 1.0);
  const TriangleBvh bvh(sphere);
  const auto far = bvh.closest({3, 0, 0}, 1.0);  // the sphere is ~2 away
  CHECK(far.triangle == -1);
  const auto near = bvh.closest({3, 0, 0}, 4.5);
  CHECK(near.triangle >= 0);
  CHECK(std::sqrt(near.squared_distance) == doctest::Approx(2.0).epsilon(1e-12));  // (1,0,0) is a vertex after subdivision
}

TEST_CASE("bvh: an empty mesh builds and its queries find nothing") {
  const TriMesh empty;
  const TriangleBvh bvh(empty);
  CHECK(bvh.nodes().empty());
  CHECK(bvh.closest({0, 0, 0}).triangle == -1);
}

TEST_CASE("bvh: many coincident triangles still give a shallow tree") {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (int t = 0; t < 5000; ++t) m.triangles.push_back({0, 1, 2});
  const TriangleBvh bvh(m);
  CHECK(bvh.depth() <= 14);
  const auto hit = bvh.closest({0.2, 0.2, 1});
  CHECK(hit.triangle == 0);  // ties go to the first triangle in traversal order, deterministic
  CHECK(hit.squared_distance == doctest::Approx(1.0));
}

TEST_CASE("bvh: the parallel build gives the same tree for any thread count, and exact hits") {
  const TriMesh soup = random_soup(20000, 13);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const TriangleBvh one(soup);
  omp_set_num_threads(3);
  const TriangleBvh three(soup);
  omp_set_num_threads(threads);
  REQUIRE(one.nodes().size() == three.nodes().size());
  CHECK(one.order() == three.order());
  int differ = 0;
  for (std::size_t n = 0; n < one.nodes().size(); ++n) {
    const auto &a = one.nodes()[n], &b = three.nodes()[n];
    if (a.first != b.first || a.count != b.count || a.lo != b.lo || a.hi != b.hi) ++differ;
  }
  CHECK(differ == 0);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  int mismatches = 0;
  for (int q = 0; q < 300; ++q) {
    const Vector3d p(u(rng), u(rng), u(rng));
    if (three.closest(p).squared_distance != brute_force(soup, p).squared_distance) ++mismatches;
  }
  CHECK(mismatches == 0);
}

TEST_CASE("bvh: a box's leaf list answers every point in the box as the tree does, and prunes") {
  const TriMesh sphere = isotet::test::icosphere(4, 1.0);
  const TriMesh soup = random_soup(5000, 19);
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1.3, 1.3), side(0.01, 0.2), unit(0, 1);
  for (const TriMesh* m : {&sphere, &soup}) {
    const TriangleBvh bvh(*m);
    // Node boxes hold their triangles (the build rounds them outwards to float).
    int leaves_total = 0, outside = 0;
    for (const auto& node : bvh.nodes()) {
      if (node.count == 0) continue;
      ++leaves_total;
      for (int i = node.first; i < node.first + node.count; ++i)
        for (int k = 0; k < 3; ++k) {
          const Vector3d& v = bvh.corners()[3 * std::size_t(i) + k];
          if ((v.array() < node.lo.array()).any() || (v.array() > node.hi.array()).any()) ++outside;
        }
    }
    CHECK(outside == 0);
    TriangleBvh::LeafList leaves;
    int mismatches = 0;
    std::int64_t listed = 0;
    const int boxes = 200;
    for (int b = 0; b < boxes; ++b) {
      const Vector3d lo(u(rng), u(rng), u(rng)), hi = lo + Vector3d(side(rng), side(rng), side(rng));
      // A bound for every point of the box: the centre's distance plus half the diagonal.
      const double bound = std::sqrt(bvh.closest(0.5 * (lo + hi)).squared_distance) + 0.5 * (hi - lo).norm();
      bvh.leaves_near(lo, hi, bound * bound, leaves);
      listed += leaves.size();
      for (int q = 0; q < 10; ++q) {
        const Vector3d p = lo + (hi - lo).cwiseProduct(Vector3d(unit(rng), unit(rng), unit(rng)));
        const auto hit = bvh.closest_among(p, leaves, bound * bound), ref = brute_force(*m, p);
        if (hit.triangle < 0 || hit.squared_distance != ref.squared_distance) ++mismatches;
        if (hit.triangle >= 0 && (hit.point - p).squaredNorm() != hit.squared_distance) ++mismatches;
      }
    }
    CHECK(mismatches == 0);
    MESSAGE("leaves listed per box: " << double(listed) / boxes << " of " << leaves_total);
    CHECK(listed < std::int64_t(boxes) * leaves_total / 4);
  }
}
