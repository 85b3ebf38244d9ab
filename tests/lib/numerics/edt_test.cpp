#include "lib/numerics/edt.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

#include "lib/core/error.h"

using isotet::squared_edt;

namespace {

// Brute force: min over all feature voxels of the anisotropic squared distance.
double brute_force(const std::vector<std::uint8_t>& feature, const std::array<int, 3>& size,
                   const Eigen::Vector3d& h, int i, int j, int k) {
  double best = std::numeric_limits<double>::infinity();
  for (int c = 0; c < size[2]; ++c)
    for (int b = 0; b < size[1]; ++b)
      for (int a = 0; a < size[0]; ++a)
        if (feature[a + size[0] * (b + size[1] * c)]) {
          const double dx = (i - a) * h[0], dy = (j - b) * h[1], dz = (k - c) * h[2];
          best = std::min(best, dx * dx + dy * dy + dz * dz);
        }
  return best;
}

}  // namespace

TEST_CASE("edt: equals brute force on random anisotropic masks, nearest is a feature at that distance") {
  std::mt19937 rng(7);
  const Eigen::Vector3d spacings[] = {{1, 1, 1}, {1, 1, 2.5}, {0.7, 1.3, 0.45}};
  int cases = 0;
  for (const Eigen::Vector3d& h : spacings)
    for (double density : {0.002, 0.05, 0.4}) {
      const std::array<int, 3> size{int(rng() % 14) + 3, int(rng() % 11) + 1, int(rng() % 9) + 2};
      std::vector<std::uint8_t> feature(std::size_t(size[0]) * size[1] * size[2]);
      std::bernoulli_distribution on(density);
      for (auto& f : feature) f = on(rng);
      feature[rng() % feature.size()] = 1;  // at least one feature
      const auto r = squared_edt(feature, size, h);
      for (int k = 0; k < size[2]; ++k)
        for (int j = 0; j < size[1]; ++j)
          for (int i = 0; i < size[0]; ++i) {
            const std::size_t n = i + size[0] * (j + std::size_t(size[1]) * k);
            const double expected = brute_force(feature, size, h, i, j, k);
            REQUIRE(std::abs(r.squared_distance[n] - expected) <= 1e-12 * std::max(1.0, expected));
            const int m = r.nearest[n];
            REQUIRE(m >= 0);
            REQUIRE(feature[m]);
            const int a = m % size[0], b = (m / size[0]) % size[1], c = m / (size[0] * size[1]);
            const double dx = (i - a) * h[0], dy = (j - b) * h[1], dz = (k - c) * h[2];
            CHECK(std::abs(dx * dx + dy * dy + dz * dz - expected) <= 1e-12 * std::max(1.0, expected));
          }
      ++cases;
    }
  CHECK(cases == 9);
}

TEST_CASE("edt: no feature gives +inf and -1") {
  const std::vector<std::uint8_t> none(4 * 3 * 2, 0);
  const auto r = squared_edt(none, {4, 3, 2}, Eigen::Vector3d::Ones());
  for (std::size_t n = 0; n < none.size(); ++n) {
    CHECK(std::isinf(r.squared_distance[n]));
    CHECK(r.nearest[n] == -1);
  }
}

TEST_CASE("edt: bad sizes and spacing are InputError") {
  const std::vector<std::uint8_t> f(8, 1);
  CHECK_THROWS_AS(squared_edt(f, {2, 2, 3}, Eigen::Vector3d::Ones()), isotet::InputError);
  CHECK_THROWS_AS(squared_edt(f, {2, 2, 2}, Eigen::Vector3d(1, 0, 1)), isotet::InputError);
  CHECK_THROWS_AS(squared_edt(f, {2, 0, 2}, Eigen::Vector3d::Ones()), isotet::InputError);
}

TEST_CASE("edt: zero-crossing voxels and Φ_zc of a 3x3x3 cube in a 5x5x5 grid") {
  const std::array<int, 3> size{5, 5, 5};
  std::vector<std::uint8_t> inside(125, 0);
  for (int k = 1; k < 4; ++k)
    for (int j = 1; j < 4; ++j)
      for (int i = 1; i < 4; ++i) inside[i + 5 * (j + 5 * k)] = 1;
  const auto zc = isotet::zero_crossing_voxels(inside, size);
  // Inside: all 26 cube voxels but the centre; outside: the 6*9 face neighbours.
  int count = 0;
  for (auto z : zc) count += z;
  CHECK(count == 26 + 54);
  CHECK(zc[2 + 5 * (2 + 5 * 2)] == 0);
  const auto phi = isotet::zero_crossing_distance(inside, size, Eigen::Vector3d(1, 1, 2));
  CHECK(phi.phi[2 + 5 * (2 + 5 * 2)] == -1.0);       // centre: one step along i to a zc voxel
  CHECK(phi.phi[0] == doctest::Approx(std::sqrt(2.0)).epsilon(1e-15));  // corner to (1,1,0)
  CHECK(phi.phi[1 + 5 * (1 + 5 * 1)] == 0.0);
  // A full mask is closed by the border (every border voxel is a zero-crossing); an empty one has none.
  const std::vector<std::uint8_t> full(125, 1), empty(125, 0);
  CHECK(isotet::zero_crossing_distance(full, size, Eigen::Vector3d::Ones()).phi[62] == -2.0);
  CHECK_THROWS_AS(isotet::zero_crossing_distance(empty, size, Eigen::Vector3d::Ones()), isotet::InputError);
}
