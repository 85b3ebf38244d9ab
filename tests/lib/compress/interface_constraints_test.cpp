// The interface constraints' slide (what worst-tet smoothing moves a label vertex with) against
// exact answers: linear fields, so the level sets are planes and the B-splines reproduce them.
#include "lib/compress/interface_constraints.h"

#include <doctest/doctest.h>

#include <memory>
#include <vector>

#include "tests/support/compress_test_meshes.h"

using Eigen::Vector3d;

namespace {

// Fields of labels 1, 2, 3 sampled from linear functions on a 41³ grid of unit voxels (the
// spline's boundary effect decays as 0.27 per voxel: ~1e-11 at the centre).
std::shared_ptr<const isotet::LabelFields> linear_fields(const std::vector<std::function<double(const Vector3d&)>>& phi) {
  isotet::Grid grid;
  grid.size = {41, 41, 41};
  std::vector<isotet::Sdm> sdms;
  for (const auto& f : phi) sdms.push_back(isotet::test::sampled_sdm(grid, f));
  std::vector<int> labels;
  std::vector<const isotet::Sdm*> pointers;
  for (std::size_t i = 0; i < sdms.size(); ++i) {
    labels.push_back(int(i) + 1);
    pointers.push_back(&sdms[i]);
  }
  return std::make_shared<isotet::LabelFields>(labels, pointers);  // the fields keep their splines, not the SDMs
}

// Tets around vertex 0, one per label, each positively oriented.
isotet::TetMesh fan(int labels) {
  isotet::TetMesh m;
  const Vector3d c(20.3, 20.1, 19.8);
  m.vertices.push_back(c);
  const Vector3d offsets[3][3] = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
                                  {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                                  {{0, -1, 0}, {1, 0, 0}, {0, 0, -1}}};
  for (int t = 0; t < labels; ++t) {
    const int first = int(m.vertices.size());
    for (const Vector3d& o : offsets[t]) m.vertices.push_back(c + o);
    m.tets.push_back({0, first, first + 1, first + 2});
    if (!(isotet::signed_volume(m, t) > 0)) std::swap(m.tets.back()[2], m.tets.back()[3]);
    m.tet_labels.push_back(t + 1);
  }
  return m;
}

}  // namespace

TEST_CASE("interface constraints: slide keeps a vertex's offsets from its interfaces, moving it along them") {
  // Labels 1 | 2 across the plane x = 20: Φ1 − Φ2 = 2(x − 20) and, on the outer boundary, Φ1 = x − 20;
  // both level sets through the vertex are the plane x = 20.3, so slide restores x and keeps y, z.
  const auto two = interface_constraints(linear_fields({[](const Vector3d& p) { return p.x() - 20; },
                                                        [](const Vector3d& p) { return 20 - p.x(); }}));
  const isotet::TetMesh m = fan(2);
  const std::vector<signed char> constrained = two->classify(m);
  REQUIRE(constrained[0] == 1);
  REQUIRE(two->slide);
  const Vector3d from = m.vertices[0];
  Vector3d to(20.8, 20.6, 19.5);
  REQUIRE(two->slide(0, from, to));
  CHECK(to.x() == doctest::Approx(from.x()).epsilon(1e-9));
  CHECK(to.y() == doctest::Approx(20.6).epsilon(1e-9));
  CHECK(to.z() == doctest::Approx(19.5).epsilon(1e-9));
  // Its distance from the interface never changes: the residual (Σ f²) is the start's.
  Vector3d g;
  CHECK(two->residual(0, to, g) == doctest::Approx(two->residual(0, from, g)).epsilon(1e-9));

  // Three labels on three independent planes: the junction point is isolated, slide goes back to it.
  const auto three = interface_constraints(linear_fields({[](const Vector3d& p) { return p.x() - 20; },
                                                          [](const Vector3d& p) { return p.y() - 20; },
                                                          [](const Vector3d& p) { return p.z() - 20; }}));
  const isotet::TetMesh m3 = fan(3);
  REQUIRE(three->classify(m3)[0] == 1);
  Vector3d to3 = m3.vertices[0] + Vector3d(0.4, -0.3, 0.2);
  REQUIRE(three->slide(0, m3.vertices[0], to3));
  CHECK((to3 - m3.vertices[0]).norm() < 1e-9);
}
