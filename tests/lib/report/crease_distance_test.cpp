// Crease distance: samples of polylines against a boundary surface, with distances known exactly.
#include "lib/report/crease_distance.h"

#include <doctest/doctest.h>

#include <cmath>

#include "lib/core/error.h"

using Eigen::Vector3d;

namespace {

// The unit square [0,1]² at z = 0, two triangles.
isotet::TriMesh square() {
  isotet::TriMesh m;
  m.vertices = {Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(1, 1, 0), Vector3d(0, 1, 0)};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

}  // namespace

TEST_CASE("crease_distance: a segment above the square at a constant height, and one sloping away") {
  isotet::CreaseDistanceOptions o;
  o.sample_spacing = 0.1;
  // At height 0.25 over the square: every sample 0.25 away.
  isotet::CreaseDistance d = isotet::crease_distance({{Vector3d(0, 0.5, 0.25), Vector3d(1, 0.5, 0.25)}}, {false}, {},
                                                     square(), o);
  CHECK(d.samples == 11);  // both ends and 9 inside
  CHECK(d.mean == doctest::Approx(0.25));
  CHECK(d.max == doctest::Approx(0.25));
  // From (0.5, 0.5, 0) straight out along x to (2.5, 0.5, 0): distances max(0, x − 1) over 21 samples.
  d = isotet::crease_distance({{Vector3d(0.5, 0.5, 0), Vector3d(2.5, 0.5, 0)}}, {false}, {}, square(), o);
  REQUIRE(d.samples == 21);
  double sum = 0;
  for (int k = 0; k <= 20; ++k) sum += std::max(0.0, 0.5 + 0.1 * k - 1.0);
  CHECK(d.mean == doctest::Approx(sum / 21));
  CHECK(d.max == doctest::Approx(1.5));
}

TEST_CASE("crease_distance: a closed polyline samples its closing segment, corners are measured") {
  isotet::CreaseDistanceOptions o;
  o.sample_spacing = 0.5;
  const std::vector<Vector3d> tri{Vector3d(0, 0, 1), Vector3d(1, 0, 1), Vector3d(0, 1, 1)};
  const isotet::CreaseDistance open = isotet::crease_distance({tri}, {false}, {}, square(), o);
  const isotet::CreaseDistance loop = isotet::crease_distance({tri}, {true}, {Vector3d(3, 0, 0), Vector3d(0.5, 0.5, 0.5)},
                                                              square(), o);
  CHECK(open.samples == 2 + 3 + 1);  // segments of length 1 and √2: 2 and 3 steps, plus the last point
  CHECK(loop.samples == 2 + 3 + 2);  // and the closing segment of length 1
  CHECK(loop.max == doctest::Approx(1.0));
  CHECK(loop.corners == 2);
  CHECK(loop.corner_max == doctest::Approx(2.0));
  CHECK(loop.corner_mean == doctest::Approx(1.25));
}

TEST_CASE("crease_distance: bad options and budgets are refused") {
  isotet::CreaseDistanceOptions o;
  const std::vector<std::vector<Vector3d>> line{{Vector3d(0, 0, 0), Vector3d(1, 0, 0)}};
  CHECK_THROWS_AS(isotet::crease_distance(line, {false}, {}, square(), o), isotet::InputError);  // spacing 0
  o.sample_spacing = 1e-9;
  o.max_samples = 1000;
  CHECK_THROWS_WITH_AS(isotet::crease_distance(line, {false}, {}, square(), o),
                       doctest::Contains("1000000001 samples needed"), isotet::InputError);
  o.sample_spacing = 0.1;
  CHECK_THROWS_AS(isotet::crease_distance(line, {}, {}, square(), o), isotet::InputError);
  CHECK_THROWS_AS(isotet::crease_distance(line, {false}, {}, isotet::TriMesh{}, o), isotet::InputError);
  CHECK(isotet::crease_distance({}, {}, {}, isotet::TriMesh{}, o).samples == 0);
}
