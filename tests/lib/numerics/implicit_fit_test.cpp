#include "lib/numerics/implicit_fit.h"

#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "lib/numerics/closest_point.h"
#include "lib/core/error.h"

using isotet::ImplicitFitOptions;
using isotet::ImplicitFitSamples;
using isotet::ImplicitSpline;

namespace {

// Samples of a field at every voxel of a grid with |field| <= band.
template <class F>
ImplicitFitSamples band_samples(const std::array<int, 3>& size, const Eigen::Vector3d& spacing, double band,
                                double half_width, F field) {
  ImplicitFitSamples s;
  s.size = size;
  s.spacing = spacing;
  for (int k = 0; k < size[2]; ++k)
    for (int j = 0; j < size[1]; ++j)
      for (int i = 0; i < size[0]; ++i) {
        const double v = field(Eigen::Vector3d(i * spacing[0], j * spacing[1], k * spacing[2]));
        if (std::abs(v) > band) continue;
        s.voxel.push_back(i + size[0] * (j + size[1] * k));
        s.target.push_back(v);
        s.half_width.push_back(half_width);
      }
  return s;
}

}  // namespace

TEST_CASE("implicit_fit: the spline reproduces a linear function exactly, with its gradient") {
  const Eigen::Vector3d spacing(1.0, 0.5, 2.0), a(0.3, -1.2, 0.7);
  const std::array<int, 3> knots_every{2, 3, 1};
  ImplicitSpline spline({10, 12, 6}, spacing, knots_every);
  for (int c = 0; c < spline.knots()[2]; ++c)
    for (int b = 0; b < spline.knots()[1]; ++b)
      for (int i = 0; i < spline.knots()[0]; ++i) {
        // Knot (i, b, c) sits at voxel ((i − 1) K₀, (b − 1) K₁, (c − 1) K₂).
        const Eigen::Vector3d p((i - 1) * knots_every[0] * spacing[0], (b - 1) * knots_every[1] * spacing[1],
                                (c - 1) * knots_every[2] * spacing[2]);
        spline.coefficients()[spline.knot_index(i, b, c)] = a.dot(p) + 0.25;
      }
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(3.3, 2.1, 4.7), Eigen::Vector3d(0.0, 0.0, 0.0),
                                   Eigen::Vector3d(8.9, 5.4, 9.99), Eigen::Vector3d(4.0, 3.0, 6.0)}) {
    Eigen::Vector3d g;
    const double v = spline.value_and_gradient(p, g);
    CHECK(v == doctest::Approx(a.dot(p) + 0.25).epsilon(1e-12));
    CHECK((g - a).norm() < 1e-12);
  }
}

TEST_CASE("implicit_fit: fits a plane's signed distance and a sphere's zero set") {
  const Eigen::Vector3d n = Eigen::Vector3d(1, 2, 2).normalized();
  auto plane = [&](const Eigen::Vector3d& p) { return n.dot(p) - 9.3; };
  ImplicitFitOptions o;
  o.max_iterations = 100;
  const auto samples = band_samples({18, 17, 16}, Eigen::Vector3d::Ones(), 3.0, 0.0, plane);
  const auto fit = isotet::fit_implicit(samples, o);
  CHECK(fit.unknowns > 100);
  CHECK(fit.objective < 1e-4 * double(samples.voxel.size()));
  CHECK(fit.objective <= fit.initial_objective);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(5, 5, 6), Eigen::Vector3d(9, 4, 4), Eigen::Vector3d(3, 6, 5)}) {
    Eigen::Vector3d g;
    CHECK(fit.spline.value_and_gradient(p, g) == doctest::Approx(plane(p)).epsilon(0).scale(1).epsilon(0.02));
    CHECK((g - n).norm() < 0.05);
  }
  // Sphere of radius 6 with anisotropic spacing, dead zone ±0.5: the zero set within 0.1.
  const Eigen::Vector3d c(10.2, 9.7, 10.4), sp(1.0, 1.0, 1.5);
  auto sphere = [&](const Eigen::Vector3d& p) { return (p - c).norm() - 6.0; };
  const auto fs = isotet::fit_implicit(band_samples({21, 20, 15}, sp, 3.0, 0.5, sphere), {});
  int checked = 0;
  for (double t = 0; t < 6.28; t += 0.7)
    for (double u = -1.2; u < 1.3; u += 0.6) {
      const Eigen::Vector3d dir(std::cos(t) * std::cos(u), std::sin(t) * std::cos(u), std::sin(u));
      const Eigen::Vector3d x = c + 8.0 * dir;  // outside, 2 from the surface
      const auto cp = isotet::closest_point_on_zero_set(fs.spline, x, c + 6.4 * dir);
      REQUIRE(cp.converged);
      CHECK(std::abs(fs.spline.value(cp.y)) < 1e-3);
      CHECK(std::abs((cp.y - c).norm() - 6.0) < 0.1);
      CHECK(std::abs((x - cp.y).norm() - 2.0) < 0.1);
      ++checked;
    }
  CHECK(checked == 45);
}

TEST_CASE("implicit_fit: with no iterations the fit is the quasi-interpolant, exact for a linear field") {
  // wⱼ = Σ β(xᵢ − cⱼ) dᵢ / Σ β(xᵢ − cⱼ): for a linear d sampled at every voxel of a knot's
  // (symmetric) support, wⱼ = d(cⱼ), and a spline of such coefficients reproduces d exactly
  // where its 4×4×4 knots have full supports (8 voxels from the borders for K = 2).
  const Eigen::Vector3d a(0.4, -0.7, 0.25), spacing(1.0, 1.0, 1.0);
  auto linear = [&](const Eigen::Vector3d& p) { return a.dot(p) - 3.0; };
  const auto samples = band_samples({26, 26, 26}, spacing, 1e9, 0.0, linear);
  ImplicitFitOptions o;
  o.ls_iterations = 0;
  o.max_iterations = 0;
  const auto fit = isotet::fit_implicit(samples, o);
  CHECK(fit.ls_iterations == 0);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(9, 10, 11), Eigen::Vector3d(12.5, 9.25, 14), Eigen::Vector3d(16, 16, 9)}) {
    Eigen::Vector3d g;
    CHECK(fit.spline.value_and_gradient(p, g) == doctest::Approx(linear(p)).epsilon(1e-12));
    CHECK((g - a).norm() < 1e-12);
  }
  // Near a border the support is cut and the quotient is no longer the knot's value.
  CHECK(std::abs(fit.spline.value(Eigen::Vector3d(0, 0, 0)) - linear(Eigen::Vector3d(0, 0, 0))) > 1e-3);
}

TEST_CASE("implicit_fit: the F it reports is the definition evaluated with the public spline") {
  // Anisotropic grid and knots, a sphere's distance with a dead zone reaching the grid's borders:
  // recompute F = Σ C(Δd)/u² + λ Δd²/u² + α (‖∇I‖ − 1)² + μ Σ (Δ³ₐ w)²/u² (u the smallest
  // spacing; the runs of 4 consecutive knots along an axis whose supports all hold a sample) from
  // ImplicitSpline::value_and_gradient and the coefficients, independently of the fit's row sums.
  const Eigen::Vector3d c(7.1, 6.6, 8.3), spacing(1.0, 0.8, 1.5);
  const std::array<int, 3> size{15, 17, 12}, every{2, 3, 1};
  auto sphere = [&](const Eigen::Vector3d& p) { return (p - c).norm() - 4.5; };
  const auto samples = band_samples(size, spacing, 2.5, 0.3, sphere);
  ImplicitFitOptions o;
  o.knot_spacing = every;
  o.smoothness = 0.1;
  o.ls_iterations = 5;  // far from converged: a wrong value or gradient of I shows in F
  o.max_iterations = 5;
  const auto fit = isotet::fit_implicit(samples, o);
  const double unit2 = 0.8 * 0.8;
  double data = 0;
  std::vector<std::array<int, 3>> voxels;
  for (std::size_t n = 0; n < samples.voxel.size(); ++n) {
    const int v = samples.voxel[n], i = v % size[0], j = (v / size[0]) % size[1], k = v / (size[0] * size[1]);
    voxels.push_back({i, j, k});
    Eigen::Vector3d g;
    const double I = fit.spline.value_and_gradient(Eigen::Vector3d(i * spacing[0], j * spacing[1], k * spacing[2]), g);
    const double d = samples.target[n] - I, h = samples.half_width[n];
    const double dead = d > h ? d - h : d < -h ? d + h : 0.0;
    data += (dead * dead + o.anchor * d * d) / unit2 + o.alpha * (g.norm() - 1) * (g.norm() - 1);
  }
  const auto& knots = fit.spline.knots();
  auto unknown = [&](const std::array<int, 3>& q) {  // knot q's support (open, 2 knot steps) holds a sample
    for (const auto& v : voxels) {
      bool inside = true;
      for (int a = 0; a < 3; ++a) inside = inside && std::abs(v[a] - (q[a] - 1) * every[a]) < 2 * every[a];
      if (inside) return true;
    }
    return false;
  };
  double penalty = 0;
  for (int a = 0; a < 3; ++a)
    for (int z = 0; z < knots[2]; ++z)
      for (int y = 0; y < knots[1]; ++y)
        for (int x = 0; x < knots[0]; ++x) {
          std::array<int, 3> q{x, y, z};
          if (q[a] + 3 >= knots[a]) continue;
          double third = 0;
          bool all = true;
          for (int p = 0; p < 4; ++p, ++q[a]) {
            all = all && unknown(q);
            third += std::array<double, 4>{-1, 3, -3, 1}[std::size_t(p)] *
                     fit.spline.coefficients()[fit.spline.knot_index(q[0], q[1], q[2])];
          }
          if (all) penalty += o.smoothness * third * third / unit2;
        }
  CHECK(penalty > 1e-3 * data);  // the penalty term is large enough to tell
  CHECK(fit.objective > 1.0);
  CHECK(fit.objective == doctest::Approx(data + penalty).epsilon(1e-10));
}

TEST_CASE("implicit_fit: closest point on a plane is the foot of the perpendicular") {
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.4, 1).normalized();
  ImplicitSpline spline({12, 12, 12}, Eigen::Vector3d::Ones(), {1, 1, 1});
  for (int c = 0; c < spline.knots()[2]; ++c)
    for (int b = 0; b < spline.knots()[1]; ++b)
      for (int a = 0; a < spline.knots()[0]; ++a)
        spline.coefficients()[spline.knot_index(a, b, c)] = n.dot(Eigen::Vector3d(a - 1, b - 1, c - 1)) - 5.0;
  const Eigen::Vector3d x(4.2, 6.1, 8.3);
  const auto cp = isotet::closest_point_on_zero_set(spline, x, Eigen::Vector3d(6, 5, 5));
  REQUIRE(cp.converged);
  const Eigen::Vector3d foot = x - n * (n.dot(x) - 5.0);
  CHECK((cp.y - foot).norm() < 2e-3);
  CHECK(cp.iterations < 40);
  // A flat (zero) spline has no zero set to find.
  ImplicitSpline flat({5, 5, 5}, Eigen::Vector3d::Ones(), {1, 1, 1});
  CHECK_FALSE(isotet::closest_point_on_zero_set(flat, x, x).converged);
}

TEST_CASE("implicit_fit: same coefficients whatever the thread count") {
  const Eigen::Vector3d c(8.3, 7.9, 8.6);
  auto sphere = [&](const Eigen::Vector3d& p) { return (p - c).norm() - 5.2 + 0.3 * std::sin(3 * p[0]); };
  const auto s = band_samples({17, 17, 17}, Eigen::Vector3d::Ones(), 3.0, 0.5, sphere);
  const auto a = isotet::fit_implicit(s, {});
#ifdef _OPENMP
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto b = isotet::fit_implicit(s, {});
  omp_set_num_threads(std::max(3, threads));
  const auto d = isotet::fit_implicit(s, {});
  omp_set_num_threads(threads);
  CHECK(a.spline.coefficients() == b.spline.coefficients());
  CHECK(a.spline.coefficients() == d.spline.coefficients());
#else
  CHECK(a.spline.coefficients() == isotet::fit_implicit(s, {}).spline.coefficients());
#endif
}

TEST_CASE("implicit_fit: a warm start skips the least-squares stage and keeps improving F") {
  const Eigen::Vector3d c(8.3, 7.9, 8.6);
  auto sphere = [&](const Eigen::Vector3d& p) { return (p - c).norm() - 5.2; };
  const auto s = band_samples({17, 17, 17}, Eigen::Vector3d::Ones(), 3.0, 0.5, sphere);
  ImplicitFitOptions short_run;
  short_run.max_iterations = 5;
  const auto a = isotet::fit_implicit(s, short_run);
  ImplicitFitOptions resumed;
  resumed.start = &a.spline.coefficients();
  const auto b = isotet::fit_implicit(s, resumed);
  CHECK(b.ls_iterations == 0);
  CHECK(b.initial_objective == doctest::Approx(a.objective).epsilon(1e-12));
  CHECK(b.objective < a.objective);
  // The wrong lattice size is refused.
  const std::vector<double> wrong(3, 0.0);
  resumed.start = &wrong;
  CHECK_THROWS_AS(isotet::fit_implicit(s, resumed), isotet::InputError);
}

TEST_CASE("implicit_fit: inconsistent samples and options are InputError") {
  ImplicitFitSamples s;
  s.size = {4, 4, 4};
  CHECK_THROWS_AS(isotet::fit_implicit(s, {}), isotet::InputError);  // no sample
  s.voxel = {3};
  s.target = {0.5};
  s.half_width = {0.5, 0.5};
  CHECK_THROWS_AS(isotet::fit_implicit(s, {}), isotet::InputError);
  s.half_width = {0.5};
  s.voxel = {64};
  CHECK_THROWS_AS(isotet::fit_implicit(s, {}), isotet::InputError);
  s.voxel = {3};
  s.target = {NAN};
  CHECK_THROWS_AS(isotet::fit_implicit(s, {}), isotet::InputError);
  s.target = {0.5};
  ImplicitFitOptions o;
  o.knot_spacing = {1, 0, 1};
  CHECK_THROWS_AS(isotet::fit_implicit(s, o), isotet::InputError);
  o.knot_spacing = {1, 1, 1};
  o.alpha = -1;
  CHECK_THROWS_AS(isotet::fit_implicit(s, o), isotet::InputError);
  o.alpha = 1;
  CHECK_NOTHROW(isotet::fit_implicit(s, o));
}
