#include "lib/sdm/sdm_from_shape.h"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "lib/core/error.h"
#include "tests/test_support.h"

using Eigen::Vector3d;
using isotet::Shape;
using isotet::ShapeKind;

namespace {

// Dense samples of the surface from a parametrisation over [0,1]², n × n.
std::vector<Vector3d> surface_samples(const std::function<Vector3d(double, double)>& at, int n) {
  std::vector<Vector3d> points;
  points.reserve(std::size_t(n + 1) * (n + 1));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) points.push_back(at(double(i) / n, double(j) / n));
  return points;
}

double nearest(const std::vector<Vector3d>& points, const Vector3d& p) {
  double best = INFINITY;
  for (const auto& x : points) best = std::min(best, (x - p).squaredNorm());
  return std::sqrt(best);
}

// |shape_distance| must equal the distance to the sampled surface: never more (the samples lie on
// the surface) and less only by the sampling gap.
void check_against_samples(const Shape& shape, const std::vector<Vector3d>& points, double gap, double extent) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-extent, extent);
  int bad = 0;
  const int queries = isotet::test::kSanitizerBuild ? 100 : 300;
  for (int q = 0; q < queries; ++q) {
    const Vector3d p = shape.centre + Vector3d(u(rng), u(rng), u(rng));
    const double analytic = std::abs(isotet::shape_distance(shape, p)), sampled = nearest(points, p);
    if (analytic > sampled + 1e-12 || analytic < sampled - gap) {
      if (bad == 0) MESSAGE("at " << p.transpose() << ": analytic " << analytic << ", sampled " << sampled);
      ++bad;
    }
  }
  CHECK(bad == 0);
}

}  // namespace

TEST_CASE("sdm_from_shape: sphere and box distances are exact, negative inside") {
  Shape sphere;
  sphere.radius = 2;
  sphere.centre = {1, 0, 0};
  CHECK(isotet::shape_distance(sphere, {1, 0, 0}) == -2);
  CHECK(isotet::shape_distance(sphere, {4, 0, 0}) == 1);
  Shape box;
  box.kind = ShapeKind::Box;
  box.size = {2, 4, 6};
  CHECK(isotet::shape_distance(box, {0, 0, 0}) == -1);
  CHECK(isotet::shape_distance(box, {2, 0, 0}) == 1);
  CHECK(isotet::shape_distance(box, {4, 5, 3}) == doctest::Approx(std::sqrt(9.0 + 9.0)));
  CHECK(isotet::shape_distance(box, {0.5, 1.5, 2.9}) == doctest::Approx(-0.1));
}

TEST_CASE("sdm_from_shape: torus, capsule, box and ellipsoid distances match brute-force surface sampling") {
  const int n = 700;
  Shape torus;
  torus.kind = ShapeKind::Torus;
  torus.major = 1.0, torus.minor = 0.4, torus.centre = {0.2, -0.1, 0.3};
  check_against_samples(torus, surface_samples([&](double a, double b) -> Vector3d {
    const double u = 2 * M_PI * a, v = 2 * M_PI * b;
    return torus.centre + Vector3d((1 + 0.4 * std::cos(v)) * std::cos(u), (1 + 0.4 * std::cos(v)) * std::sin(u), 0.4 * std::sin(v));
  }, n), 0.01, 1.8);
  Shape capsule;
  capsule.kind = ShapeKind::Capsule;
  capsule.radius = 0.3, capsule.length = 1.0;
  std::vector<Vector3d> cap = surface_samples([&](double a, double b) -> Vector3d {  // cylinder
    return Vector3d(0.3 * std::cos(2 * M_PI * a), 0.3 * std::sin(2 * M_PI * a), b - 0.5);
  }, n);
  for (double side : {-1.0, 1.0}) {  // hemispheres
    const auto half = surface_samples([&](double a, double b) -> Vector3d {
      const double t = 2 * M_PI * a, f = 0.5 * M_PI * b;
      return Vector3d(0.3 * std::cos(t) * std::cos(f), 0.3 * std::sin(t) * std::cos(f), side * (0.5 + 0.3 * std::sin(f)));
    }, n / 2);
    cap.insert(cap.end(), half.begin(), half.end());
  }
  check_against_samples(capsule, cap, 0.01, 1.2);
  Shape ellipsoid;
  ellipsoid.kind = ShapeKind::Ellipsoid;
  ellipsoid.radii = {1.0, 0.6, 0.3};
  check_against_samples(ellipsoid, surface_samples([&](double a, double b) -> Vector3d {
    const double t = 2 * M_PI * a, f = M_PI * (b - 0.5);
    return Vector3d(1.0 * std::cos(t) * std::cos(f), 0.6 * std::sin(t) * std::cos(f), 0.3 * std::sin(f));
  }, 2 * n), 0.006, 1.4);
}

TEST_CASE("sdm_from_shape: ellipsoid distance on the symmetry planes and axes, and the sphere limit") {
  Shape e;
  e.kind = ShapeKind::Ellipsoid;
  e.radii = {0.5, 2.0, 1.0};  // unsorted on purpose
  CHECK(isotet::shape_distance(e, {0, 3, 0}) == doctest::Approx(1.0));
  CHECK(isotet::shape_distance(e, {0, 0, -1.5}) == doctest::Approx(0.5));
  CHECK(isotet::shape_distance(e, {0, 0, 0}) == doctest::Approx(-0.5));  // nearest: the short axis
  CHECK(isotet::shape_distance(e, {0.5, 0, 0}) == doctest::Approx(0.0).scale(1));
  // The centre of a prolate ellipsoid off its long axis, inside, on a symmetry plane: the closest point
  // is not on an axis (Eberly's interior case). Check against dense sampling.
  std::vector<Vector3d> points = surface_samples([&](double a, double b) -> Vector3d {
    const double t = 2 * M_PI * a, f = M_PI * (b - 0.5);
    return Vector3d(0.5 * std::cos(t) * std::cos(f), 2.0 * std::sin(t) * std::cos(f), 1.0 * std::sin(f));
  }, 1500);
  for (const Vector3d& p : {Vector3d(0, 1.2, 0), Vector3d(0.1, 1.0, 0), Vector3d(0, 1.5, 0.2), Vector3d(0.3, 0, 0.5)}) {
    const double d = isotet::shape_distance(e, p);
    CHECK(d < 0);
    CHECK(std::abs(d) <= nearest(points, p) + 1e-12);
    CHECK(std::abs(d) >= nearest(points, p) - 0.004);
  }
  Shape round = e;
  round.radii = {0.7, 0.7, 0.7};
  Shape sphere;
  sphere.radius = 0.7;
  for (const Vector3d& p : {Vector3d(0.3, 0.2, 0.1), Vector3d(2, -1, 0.5), Vector3d(0, 0, 0.9)})
    CHECK(isotet::shape_distance(round, p) == doctest::Approx(isotet::shape_distance(sphere, p)).epsilon(1e-9));
}

TEST_CASE("sdm_from_shape: the paper's torus grid: size, origin, spacing and values") {
  Shape torus;
  torus.kind = ShapeKind::Torus;
  torus.major = 1.0, torus.minor = 0.4;
  isotet::SdmFromShapeOptions o;
  o.voxel_size = 0.02;
  const isotet::Sdm sdm = isotet::sdm_from_shape(torus, o);
  CHECK(sdm.type == isotet::ScalarType::Float32);
  CHECK(sdm.grid.size == std::array<int, 3>{141 + 32, 141 + 32, 41 + 32});  // default padding 16 a side
  CHECK((sdm.grid.origin - Vector3d(-1.4 - 0.32, -1.4 - 0.32, -0.4 - 0.32)).norm() < 1e-12);
  CHECK(sdm.grid.spacing == Vector3d::Constant(0.02));
  CHECK(sdm.at(86, 86, 36) == doctest::Approx(1.0 - 0.4));     // the centre: on the z axis, 0.6 from the tube
  CHECK(sdm.at(86 + 50, 86, 36) == doctest::Approx(-0.4));     // (1, 0, 0): the tube's core
}

TEST_CASE("sdm_from_shape: bad shapes and options throw InputError or ResourceError") {
  Shape torus;
  torus.kind = ShapeKind::Torus;
  torus.major = 0.3, torus.minor = 0.4;
  CHECK_THROWS_WITH_AS(isotet::sdm_from_shape(torus), "torus: minor radius must be smaller than the major radius", isotet::InputError);
  Shape sphere;
  sphere.radius = -1;
  CHECK_THROWS_AS(isotet::sdm_from_shape(sphere), isotet::InputError);
  sphere.radius = NAN;
  CHECK_THROWS_AS(isotet::sdm_from_shape(sphere), isotet::InputError);
  sphere.radius = 1;
  isotet::SdmFromShapeOptions o;
  o.voxel_size = 0;
  CHECK_THROWS_AS(isotet::sdm_from_shape(sphere, o), isotet::InputError);
  o.voxel_size = 1e-5;
  CHECK_THROWS_AS(isotet::sdm_from_shape(sphere, o), isotet::ResourceError);
  CHECK_THROWS_AS(isotet::shape_kind_from_name("cone"), isotet::InputError);
  CHECK(isotet::shape_kind_from_name("ellipsoid") == ShapeKind::Ellipsoid);
}
