#include "lib/numerics/covariance_measures.h"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>

#include "lib/core/error.h"

using isotet::CovarianceMeasure;
using isotet::TetCorners;

namespace {

constexpr std::array<CovarianceMeasure, 3> kMeasures = {CovarianceMeasure::Eig, CovarianceMeasure::Log,
                                                        CovarianceMeasure::Tr};

TetCorners regular_tet() {
  TetCorners v;
  v.col(0) << 1, 1, 1;
  v.col(1) << 1, -1, -1;
  v.col(2) << -1, 1, -1;
  v.col(3) << -1, -1, 1;
  return v;  // negatively oriented (det[v1−v0, v2−v0, v3−v0] = −16), edge 2√2
}

TetCorners bcc_tet() {
  TetCorners v;
  v.col(0) << 0, 0, 0;
  v.col(1) << 1, 0, 0;
  v.col(2) << 0.5, 0.5, 0.5;
  v.col(3) << 0.5, -0.5, 0.5;
  return v;
}

// A random tet near the regular one, well shaped (every corner moved by at most `noise`).
TetCorners random_tet(std::mt19937& rng, double noise) {
  std::uniform_real_distribution<double> u(-noise, noise);
  TetCorners v = regular_tet();
  for (int i = 0; i < 4; ++i)
    for (int d = 0; d < 3; ++d) v(d, i) += u(rng);
  return v;
}

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

// Central finite differences of measure `m` at `v` with step `h`.
TetCorners finite_difference_gradient(CovarianceMeasure m, const TetCorners& v, double h) {
  TetCorners g;
  for (int i = 0; i < 4; ++i)
    for (int d = 0; d < 3; ++d) {
      TetCorners plus = v, minus = v;
      plus(d, i) += h;
      minus(d, i) -= h;
      g(d, i) = (isotet::covariance_measure(m, plus) - isotet::covariance_measure(m, minus)) / (2 * h);
    }
  return g;
}

double gradient_error(CovarianceMeasure m, const TetCorners& v) {
  TetCorners analytic;
  const double value = isotet::covariance_measure(m, v, &analytic);
  REQUIRE(std::isfinite(value));
  const TetCorners fd = finite_difference_gradient(m, v, 1e-5);
  return (analytic - fd).norm() / std::max(fd.norm(), 1e-3);
}

}  // namespace

TEST_CASE("covariance_measures: zero at the regular tet") {
  for (CovarianceMeasure m : kMeasures) {
    CAPTURE(std::string(isotet::covariance_measure_name(m)));
    TetCorners g;
    CHECK(std::abs(isotet::covariance_measure(m, regular_tet(), &g)) < 1e-14);
    CHECK(g.norm() < 1e-13);  // a minimum: the gradient vanishes
  }
}

TEST_CASE("covariance_measures: BCC tet values computed by hand") {
  // Corners (0,0,0), (1,0,0), (½,½,½), (½,−½,½); centroid (½,0,¼), so the centred corners are
  // (−½,0,−¼), (½,0,−¼), (0,½,¼), (0,−½,¼) and Σ = Σ xxᵀ = diag(½, ½, ¼) (off-diagonals cancel).
  // p = 1/16 (= D²/4 with D = ½), p^{1/3} = 2^{-4/3}, so N = diag(2^{1/3}, 2^{1/3}, 2^{-2/3}).
  //   r_eig = ¼ Σ(nᵢ − 1)² = ¼ (2 (2^{1/3} − 1)² + (2^{-2/3} − 1)²) = ¼ (3 + 9·2^{-4/3} − 10·2^{-2/3})
  //   r_log = ¾ Σ log² nᵢ = ¾ ln²2 (1/9 + 1/9 + 4/9) = ½ ln²2
  //   r_tr: μ = 3λ/trΣ = (6/5, 6/5, 3/5), r_tr = ¾ (2 ln²(6/5) + ln²(3/5))
  const double r_eig = 0.25 * (3 + 9 * std::pow(2.0, -4.0 / 3) - 10 * std::pow(2.0, -2.0 / 3));
  const double r_log = 0.5 * std::log(2.0) * std::log(2.0);
  const double r_tr = 0.75 * (2 * std::pow(std::log(1.2), 2) + std::pow(std::log(0.6), 2));
  CHECK(r_eig == doctest::Approx(0.068011779).epsilon(1e-8));
  CHECK(isotet::r_eig(bcc_tet()) == doctest::Approx(r_eig).epsilon(1e-14));
  CHECK(isotet::r_log(bcc_tet()) == doctest::Approx(r_log).epsilon(1e-13));
  CHECK(isotet::r_tr(bcc_tet()) == doctest::Approx(r_tr).epsilon(1e-13));
}

TEST_CASE("covariance_measures: gradients match central finite differences") {
  std::mt19937 rng(7);
  for (CovarianceMeasure m : kMeasures) {
    CAPTURE(std::string(isotet::covariance_measure_name(m)));
    double worst = 0;
    for (int trial = 0; trial < 200; ++trial) worst = std::max(worst, gradient_error(m, random_tet(rng, 0.6)));
    CHECK(worst < 1e-6);
    // Nearly repeated eigenvalues (the eigenvector basis is ill-conditioned, ∂r/∂Σ is not).
    double worst_near_regular = 0;
    for (int trial = 0; trial < 50; ++trial)
      worst_near_regular = std::max(worst_near_regular, gradient_error(m, random_tet(rng, 1e-3)));
    CHECK(worst_near_regular < 1e-6);
    CHECK(gradient_error(m, bcc_tet()) < 1e-6);
    // At the regular tet the gradient is zero and finite differences agree absolutely.
    TetCorners g;
    isotet::covariance_measure(m, regular_tet(), &g);
    CHECK((g - finite_difference_gradient(m, regular_tet(), 1e-5)).norm() < 1e-8);
    MESSAGE(std::string(isotet::covariance_measure_name(m)) << ": worst relative gradient error " << worst << " (random), "
                                               << worst_near_regular << " (near regular)");
  }
}

TEST_CASE("covariance_measures: invariant under rotation, translation, uniform scale and vertex permutation") {
  std::mt19937 rng(11);
  for (CovarianceMeasure m : kMeasures) {
    CAPTURE(std::string(isotet::covariance_measure_name(m)));
    for (int trial = 0; trial < 20; ++trial) {
      const TetCorners v = random_tet(rng, 0.8);
      const double r = isotet::covariance_measure(m, v);
      const Eigen::Matrix3d rot = random_rotation(rng);
      const Eigen::Vector3d shift(3.0, -7.0, 11.0);
      TetCorners moved = (rot * v).colwise() + shift;
      CHECK(isotet::covariance_measure(m, moved) == doctest::Approx(r).epsilon(1e-11));
      CHECK(isotet::covariance_measure(m, v * 1e-3) == doctest::Approx(r).epsilon(1e-11));
      CHECK(isotet::covariance_measure(m, v * 250.0) == doctest::Approx(r).epsilon(1e-11));
      std::array<int, 4> order = {0, 1, 2, 3};
      while (std::next_permutation(order.begin(), order.end())) {
        TetCorners permuted;
        for (int i = 0; i < 4; ++i) permuted.col(i) = v.col(order[i]);
        CHECK(isotet::covariance_measure(m, permuted) == doctest::Approx(r).epsilon(1e-12));
      }
      // The gradient rotates with the tet and scales as 1/length.
      TetCorners g, g_moved, g_scaled;
      isotet::covariance_measure(m, v, &g);
      isotet::covariance_measure(m, moved, &g_moved);
      isotet::covariance_measure(m, v * 4.0, &g_scaled);
      CHECK((g_moved - rot * g).norm() < 1e-10 * std::max(1.0, g.norm()));
      CHECK((4.0 * g_scaled - g).norm() < 1e-10 * std::max(1.0, g.norm()));
    }
  }
}

TEST_CASE("covariance_measures: the mirror image has the same value (inversion is not seen)") {
  TetCorners mirrored = bcc_tet();
  mirrored.row(0) *= -1.0;
  for (CovarianceMeasure m : kMeasures)
    CHECK(isotet::covariance_measure(m, mirrored) == doctest::Approx(isotet::covariance_measure(m, bcc_tet())));
}

TEST_CASE("covariance_measures: the oriented form equals the plain one on positive tets, +inf on inverted or flat ones") {
  std::mt19937 rng(11);
  for (CovarianceMeasure m : kMeasures) {
    CAPTURE(std::string(isotet::covariance_measure_name(m)));
    for (int k = 0; k < 20; ++k) {
      TetCorners v = k == 0 ? bcc_tet() : random_tet(rng, 0.2);
      if ((v.col(1) - v.col(0)).dot((v.col(2) - v.col(0)).cross(v.col(3) - v.col(0))) < 0.0) v.col(0).swap(v.col(1));
      TetCorners g_plain, g_oriented;
      const double plain = isotet::covariance_measure(m, v, &g_plain);
      const double oriented = isotet::oriented_covariance_measure(m, v, &g_oriented);
      CHECK(oriented == plain);  // the same bits: one code path
      CHECK(g_oriented == g_plain);
    }
    TetCorners mirrored = bcc_tet();
    mirrored.row(0) *= -1.0;
    TetCorners g = TetCorners::Constant(7.0);
    CHECK(std::isinf(isotet::oriented_covariance_measure(m, mirrored, &g)));
    CHECK(g == TetCorners::Constant(7.0));  // untouched
    CHECK(std::isfinite(isotet::covariance_measure(m, mirrored)));
    TetCorners flat = bcc_tet();
    flat.col(3) = flat.col(2);
    CHECK(std::isinf(isotet::oriented_covariance_measure(m, flat, &g)));
  }
}

TEST_CASE("covariance_measures: four at a time equals one at a time (r_eig), lane by lane, +inf where inverted or flat") {
  std::mt19937 rng(23);
  auto six_volume = [](const TetCorners& v) {
    return (v.col(1) - v.col(0)).dot((v.col(2) - v.col(0)).cross(v.col(3) - v.col(0)));
  };
  std::vector<TetCorners> tets = {bcc_tet()};
  for (int k = 0; k < 200; ++k) {
    TetCorners v = random_tet(rng, k % 2 ? 0.2 : 0.5);
    if ((six_volume(v) < 0.0) != (k % 10 == 0)) v.col(0).swap(v.col(1));  // every tenth inverted
    tets.push_back(v);
  }
  TetCorners sliver = bcc_tet();
  sliver.col(3) = 0.5 * (sliver.col(0) + sliver.col(1)) + 1e-7 * (sliver.col(2) - sliver.col(0)).cross(sliver.col(1) - sliver.col(0));
  tets.push_back(sliver);
  TetCorners flat = bcc_tet();
  flat.col(3) = flat.col(2);
  tets.push_back(flat);
  TetCorners mirrored = bcc_tet();
  mirrored.row(0) *= -1.0;
  tets.push_back(mirrored);
  TetCorners nan = bcc_tet();
  nan(1, 2) = std::nan("");
  tets.push_back(nan);
  while (tets.size() % 4) tets.push_back(bcc_tet());
  int finite = 0, infinite = 0;
  for (std::size_t b = 0; b < tets.size(); b += 4) {
    const TetCorners* corners[4];
    TetCorners gradient[4];
    TetCorners* gradients[4];
    double value[4];
    for (int l = 0; l < 4; ++l) {
      corners[l] = &tets[b + std::size_t(l)];
      gradient[l] = TetCorners::Constant(7.0);
      gradients[l] = l == 2 ? nullptr : &gradient[l];  // a lane without a gradient
    }
    isotet::oriented_r_eig_x4(corners, value, gradients);
    for (int l = 0; l < 4; ++l) {
      CAPTURE(b + std::size_t(l));
      TetCorners expected_gradient = TetCorners::Constant(7.0);
      const double expected = isotet::oriented_covariance_measure(CovarianceMeasure::Eig, tets[b + std::size_t(l)], &expected_gradient);
      if (!std::isfinite(expected)) {
        ++infinite;
        CHECK(std::isinf(value[l]));
        CHECK(gradient[l] == TetCorners::Constant(7.0));  // untouched
        continue;
      }
      ++finite;
      REQUIRE(std::isfinite(value[l]));
      CHECK(value[l] == doctest::Approx(expected).epsilon(1e-12));
      if (l == 2) {
        CHECK(gradient[l] == TetCorners::Constant(7.0));
        continue;
      }
      CHECK((gradient[l] - expected_gradient).cwiseAbs().maxCoeff() <= 1e-11 * expected_gradient.cwiseAbs().maxCoeff());
    }
  }
  CHECK(finite > 150);
  CHECK(infinite >= 20);  // flat, mirrored, NaN and the inverted random ones
}

TEST_CASE("covariance_measures: blow up as a tet flattens, +inf when flat") {
  for (CovarianceMeasure m : kMeasures) {
    CAPTURE(std::string(isotet::covariance_measure_name(m)));
    double previous = 0;
    for (double height : {0.5, 0.1, 0.01, 1e-3, 1e-4}) {
      TetCorners v = regular_tet();
      v.row(2) *= height;  // squash along z
      const double r = isotet::covariance_measure(m, v);
      CHECK(r > previous);
      previous = r;
    }
    CHECK(previous > 10.0);
    TetCorners flat = regular_tet();
    flat.row(2).setZero();
    TetCorners g = TetCorners::Constant(42.0);
    CHECK(std::isinf(isotet::covariance_measure(m, flat, &g)));
    CHECK(g(0, 0) == 42.0);  // untouched
    // A needle (three corners together) is degenerate too.
    TetCorners needle = regular_tet();
    needle.col(1) = needle.col(0);
    CHECK(std::isinf(isotet::covariance_measure(m, needle)));
  }
}

TEST_CASE("covariance_measures: names round-trip and unknown names are rejected") {
  for (CovarianceMeasure m : kMeasures)
    CHECK(isotet::parse_covariance_measure(isotet::covariance_measure_name(m)) == m);
  CHECK_THROWS_AS(isotet::parse_covariance_measure("quadratic"), isotet::InputError);
}
