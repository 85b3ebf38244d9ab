#include "lib/numerics/bspline.h"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

using isotet::BsplineVolume;
using isotet::Grid;
using isotet::Volume;

namespace {

// A grid with anisotropic spacing and a rotated direction matrix.
Grid rotated_grid(std::array<int, 3> size) {
  Grid g;
  g.size = size;
  g.origin = Eigen::Vector3d(-3.0, 2.0, 5.0);
  g.spacing = Eigen::Vector3d(0.7, 1.1, 1.6);
  g.directions = (Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  return g;
}

Volume sample(const Grid& grid, const std::function<double(const Eigen::Vector3d&)>& f) {
  Volume v;
  v.grid = grid;
  v.type = isotet::ScalarType::Float64;
  v.values.resize(grid.sample_count());
  for (int k = 0; k < grid.size[2]; ++k)
    for (int j = 0; j < grid.size[1]; ++j)
      for (int i = 0; i < grid.size[0]; ++i) v.at(i, j, k) = f(grid.world(i, j, k));
  return v;
}

// Central finite differences of the spline's gradient and Hessian at x.
void finite_differences(const BsplineVolume& s, const Eigen::Vector3d& x, double h, Eigen::Vector3d& g,
                        Eigen::Matrix3d& hess) {
  for (int d = 0; d < 3; ++d) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e(d) = h;
    g(d) = (s.value(x + e) - s.value(x - e)) / (2 * h);
    Eigen::Vector3d gp, gm;
    s.value_and_gradient(x + e, gp);
    s.value_and_gradient(x - e, gm);
    hess.col(d) = (gp - gm) / (2 * h);
  }
}

}  // namespace

TEST_CASE("bspline: interpolates the samples on an anisotropic rotated grid") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  const Grid grid = rotated_grid({9, 7, 40});  // one line longer than the filter horizon
  const Volume v = sample(grid, [&](const Eigen::Vector3d&) { return u(rng); });
  const BsplineVolume s(v);
  double worst = 0;
  for (int k = 0; k < grid.size[2]; ++k)
    for (int j = 0; j < grid.size[1]; ++j)
      for (int i = 0; i < grid.size[0]; ++i)
        worst = std::max(worst, std::abs(s.value(grid.world(i, j, k)) - v.at(i, j, k)));
  CHECK(worst < 1e-12);
}

TEST_CASE("bspline: tiny grids (one and two samples per axis) interpolate") {
  Grid grid;
  grid.size = {1, 2, 3};
  const Volume v = sample(grid, [](const Eigen::Vector3d& x) { return 1.0 + x(1) + 2.0 * x(2) * x(2); });
  const BsplineVolume s(v);
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 2; ++j) CHECK(s.value(grid.world(0, j, k)) == doctest::Approx(v.at(0, j, k)).epsilon(1e-12));
}

TEST_CASE("bspline: reproduces a cubic polynomial, its gradient and Hessian in the interior") {
  // Cubic B-splines reproduce polynomials of degree ≤ 3; the mirror boundary perturbs the
  // coefficients by a term decaying as |√3 − 2|^distance, ~1e-12 at 20 samples from the edge.
  const Grid grid = rotated_grid({48, 48, 48});
  const Eigen::Vector3d c = grid.world(Eigen::Vector3d(23.5, 23.5, 23.5));
  auto poly = [&](const Eigen::Vector3d& w) {
    const Eigen::Vector3d x = (w - c) / 10.0;
    return 1.0 + 2.0 * x(0) - x(1) + 0.5 * x(2) + x(0) * x(1) - 3.0 * x(2) * x(2) + x(0) * x(0) * x(0) -
           2.0 * x(0) * x(1) * x(2) + x(1) * x(1) * x(2);
  };
  auto grad = [&](const Eigen::Vector3d& w) -> Eigen::Vector3d {
    const Eigen::Vector3d x = (w - c) / 10.0;
    return Eigen::Vector3d(2.0 + x(1) + 3.0 * x(0) * x(0) - 2.0 * x(1) * x(2),
                           -1.0 + x(0) - 2.0 * x(0) * x(2) + 2.0 * x(1) * x(2),
                           0.5 - 6.0 * x(2) - 2.0 * x(0) * x(1) + x(1) * x(1)) / 10.0;
  };
  auto hess = [&](const Eigen::Vector3d& w) {
    const Eigen::Vector3d x = (w - c) / 10.0;
    Eigen::Matrix3d h;
    h << 6.0 * x(0), 1.0 - 2.0 * x(2), -2.0 * x(1),  //
        1.0 - 2.0 * x(2), 2.0 * x(2), -2.0 * x(0) + 2.0 * x(1),  //
        -2.0 * x(1), -2.0 * x(0) + 2.0 * x(1), -6.0;
    return Eigen::Matrix3d(h / 100.0);
  };
  const BsplineVolume s(sample(grid, poly));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(20.0, 27.0);
  double value_error = 0, gradient_error = 0, hessian_error = 0;
  for (int n = 0; n < 200; ++n) {
    const Eigen::Vector3d x = grid.world(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    Eigen::Vector3d g;
    Eigen::Matrix3d h;
    const double value = s.value_gradient_hessian(x, g, h);
    value_error = std::max(value_error, std::abs(value - poly(x)));
    gradient_error = std::max(gradient_error, (g - grad(x)).norm());
    hessian_error = std::max(hessian_error, (h - hess(x)).norm());
  }
  CHECK(value_error < 1e-10);
  CHECK(gradient_error < 1e-10);
  CHECK(hessian_error < 1e-10);
}

TEST_CASE("bspline: gradient and Hessian match finite differences, inside and outside the grid") {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> noise(-1.0, 1.0);
  const Grid grid = rotated_grid({12, 10, 9});
  const BsplineVolume s(sample(grid, [&](const Eigen::Vector3d&) { return noise(rng); }));
  std::uniform_real_distribution<double> ui(-3.0, 14.0);
  int outside = 0;
  for (int n = 0; n < 300; ++n) {
    const Eigen::Vector3d index(ui(rng), ui(rng), ui(rng));
    const Eigen::Vector3d x = grid.world(index);
    Eigen::Vector3d g, g_fd, g2;
    Eigen::Matrix3d h, h_fd;
    const double value = s.value_gradient_hessian(x, g, h);
    CHECK(s.value(x) == value);
    CHECK(s.value_and_gradient(x, g2) == value);
    CHECK((g2 - g).norm() == 0.0);
    finite_differences(s, x, 1e-6, g_fd, h_fd);
    CAPTURE(index.transpose());
    CHECK((g - g_fd).norm() <= 1e-6 * std::max(1.0, g.norm()));
    CHECK((h - h_fd).norm() <= 1e-5 * std::max(1.0, h.norm()));
    CHECK((h - h.transpose()).norm() < 1e-12);
    if ((index.array() < 0).any() || (index.array() > Eigen::Array3d(11, 9, 8)).any()) ++outside;
  }
  CHECK(outside > 100);
}

TEST_CASE("bspline: outside the grid, value at the nearest box point plus the distance to the box") {
  Grid grid;
  grid.size = {8, 8, 8};
  grid.spacing = Eigen::Vector3d(1.0, 2.0, 0.5);
  const BsplineVolume s(sample(grid, [](const Eigen::Vector3d& x) { return x(0) - x(1) + x(2); }));
  const Eigen::Vector3d face(7.0, 5.0, 1.5);  // on the +i face
  CHECK(s.value(face + Eigen::Vector3d(3.0, 0, 0)) == doctest::Approx(s.value(face) + 3.0).epsilon(1e-12));
  const Eigen::Vector3d corner(0, 0, 0);
  CHECK(s.value(corner - Eigen::Vector3d(3, 4, 0)) == doctest::Approx(s.value(corner) + 5.0).epsilon(1e-12));
  Eigen::Vector3d g;
  s.value_and_gradient(face + Eigen::Vector3d(3.0, 0, 0), g);
  CHECK(g(0) == doctest::Approx(1.0));  // away from the box
  // Continuous across the face.
  CHECK(s.value(face + Eigen::Vector3d(1e-9, 0, 0)) == doctest::Approx(s.value(face - Eigen::Vector3d(1e-9, 0, 0))));
}

TEST_CASE("bspline: sphere SDM value and gradient are accurate (|grad| close to 1)") {
  Grid grid = rotated_grid({40, 30, 22});
  grid.spacing = Eigen::Vector3d(0.5, 0.7, 1.0);
  const Eigen::Vector3d centre = grid.world(Eigen::Vector3d(19.5, 14.5, 10.5));
  const double radius = 6.0;
  const BsplineVolume s(sample(grid, [&](const Eigen::Vector3d& x) { return (x - centre).norm() - radius; }));
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> r(radius - 2.0, radius + 2.0);
  double value_error = 0, gradient_error = 0;
  for (int k = 0; k < 500; ++k) {
    // Drawn one by one: the evaluation order of constructor arguments differs between gcc and
    // clang, which gave the two builds different sample points.
    const double dx = n(rng), dy = n(rng), dz = n(rng);
    const Eigen::Vector3d dir = Eigen::Vector3d(dx, dy, dz).normalized();
    const Eigen::Vector3d x = centre + r(rng) * dir;
    Eigen::Vector3d g;
    const double value = s.value_and_gradient(x, g);
    value_error = std::max(value_error, std::abs(value - ((x - centre).norm() - radius)));
    gradient_error = std::max(gradient_error, (g - (x - centre).normalized()).norm());
  }
  MESSAGE("sphere SDM, voxels 0.5/0.7/1.0, radius 6: max value error " << value_error << ", max gradient error "
                                                                         << gradient_error);
  // Cubic-spline error ~ h^4 Phi'''' with curvature up to 1/4 here: about 1% of the largest voxel
  // (1.0); 0.0080 and 0.0105 seen on two sample sets.
  CHECK(value_error < 1.5e-2);
  CHECK(gradient_error < 3e-2);
}

TEST_CASE("bspline: project_to_zero_level reaches the surface, also from a crease where Newton stalls") {
  Grid grid;
  grid.size = {32, 24, 24};
  grid.origin = Eigen::Vector3d::Zero();
  // Two balls of radius 5 whose centres are 9.7 apart: the union's SDM has a crease around the
  // neck, and at the midpoint (a sample) Φ = -0.15, a local maximum along the axis, ∇Φ = 0.
  const Eigen::Vector3d a(10.15, 12, 12), b(19.85, 12, 12);
  const BsplineVolume s(sample(grid, [&](const Eigen::Vector3d& x) {
    return std::min((x - a).norm(), (x - b).norm()) - 5.0;
  }));
  Eigen::Vector3d g;
  const Eigen::Vector3d start(15, 12, 12);
  CHECK(s.value_and_gradient(start, g) == doctest::Approx(-0.15));
  CHECK(g.norm() < 1e-3);  // Newton has no direction here (zero but for the prefilter's border asymmetry)
  Eigen::Vector3d p = start;
  const double left = isotet::project_to_zero_level(s, p, 1.0);
  CHECK(left <= 1e-3);
  CHECK(std::abs(s.value(p)) <= 1e-3);
  // The neck circle: radius sqrt(25 - 4.85²) = 1.22 around the axis in the mid-plane (the spline
  // rounds the crease a little).
  MESSAGE("crease start: moved " << (p - start).norm() << " to " << p.transpose());
  CHECK((p - start).norm() > 0.9);
  CHECK((p - start).norm() < 1.6);

  // An ordinary point: plain Newton lands on the ball's surface.
  Eigen::Vector3d q = a + Eigen::Vector3d(0.3, 6.1, 0.4);
  CHECK(isotet::project_to_zero_level(s, q, 1.0) <= 1e-6);
  CHECK((q - a).norm() == doctest::Approx(5.0).epsilon(0.01));
}
