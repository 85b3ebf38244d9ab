#include "lib/pipeline/tetmesh_pipeline.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "lib/core/error.h"
#include "tests/support/compress_test_meshes.h"
#include "tests/support/sdm_test_meshes.h"
#include "tests/test_support.h"
#include "lib/sdm/sdm_from_shape.h"
#include "tests/support/fidelity.h"

using Eigen::Vector3d;

namespace {

// Fidelity to the exact unit sphere, sampled both ways (tests/support/fidelity.h): measured max
// 0.0096 / 0.0104, mean 0.005 (at about 4000 tets; SDM voxel 0.1, so 0.1 voxel); bounds 1.5x that.
constexpr double kFidelityMax = 0.015, kFidelityMean = 0.0075;

isotet::Sdm sphere_sdm() {
  isotet::Shape sphere;
  sphere.radius = 1.0;
  isotet::SdmFromShapeOptions o;
  o.voxel_size = 0.1;
  return isotet::sdm_from_shape(sphere, o);
}

// A 20³ label volume holding a ball of label 3 in a block of label 1.
isotet::Volume label_volume() {
  isotet::Volume v;
  v.grid.size = {20, 20, 20};
  v.type = isotet::ScalarType::UInt8;
  v.values.assign(v.grid.sample_count(), 0.0);
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 20; ++i) {
        const double r = std::sqrt((i - 9.5) * (i - 9.5) + (j - 9.5) * (j - 9.5) + (k - 9.5) * (k - 9.5));
        v.at(i, j, k) = r < 6.0 ? 3.0 : (i > 2 && i < 17 && j > 2 && j < 17 && k > 2 && k < 17) ? 1.0 : 0.0;
      }
  return v;
}

}  // namespace

TEST_CASE("tetmesh_pipeline: an SDM is meshed near the target size with a good, positive mesh") {
  isotet::TetmeshOptions o;
  o.target_tets = 4000;
  std::vector<std::string> lines, stages;
  o.log = [&](const std::string& line) { lines.push_back(line); };
  o.progress = [&](const std::string& stage, double) { stages.push_back(stage); };
  const isotet::TetmeshResult r = isotet::tetmesh_from_sdm(sphere_sdm(), o);
  CHECK(r.input_kind == "sdm");
  CHECK(r.candidate_trials >= 1);
  CHECK(r.candidate_trials <= o.size_trials);
  CHECK(double(r.mesh.tets.size()) > 0.6 * 4000);
  CHECK(double(r.mesh.tets.size()) < 1.6 * 4000);
  CHECK(r.candidate_tets == r.mesh.tets.size());  // compression keeps the connectivity
  CHECK(r.quality.n_tets == r.mesh.tets.size());
  CHECK(r.quality.n_inverted == 0);
  CHECK(r.quality.MiDA > 20.0);
  CHECK(r.quality.boundary.closed_manifold());
  CHECK(r.quality.fidelity.computed);
  CHECK(r.quality.fidelity.max_abs_phi_voxels < 0.5);
  CHECK(r.quality.volume == doctest::Approx(4.0 / 3.0 * M_PI).epsilon(0.05));
  // Fidelity against the exact unit sphere, both ways (METHOD.md "Fidelity"; voxel 0.1).
  const auto exact = [](const Eigen::Vector3d& x) { return x.norm() - 1.0; };
  const auto to_surface = isotet::test::mesh_to_surface(r.mesh, exact);
  const auto to_mesh = isotet::test::surface_to_mesh(r.mesh, isotet::test::sphere_points(Eigen::Vector3d::Zero(), 1.0, 1000));
  MESSAGE("unit sphere fidelity: mesh->sphere max " << to_surface.max << " mean " << to_surface.mean << ", sphere->mesh max "
                                                    << to_mesh.max << " mean " << to_mesh.mean);
  CHECK(to_surface.max <= kFidelityMax);
  CHECK(to_surface.mean <= kFidelityMean);
  CHECK(to_mesh.max <= kFidelityMax);
  CHECK(to_mesh.mean <= kFidelityMean);
  CHECK(!lines.empty());
  bool saw_candidate = false;
  for (const auto& s : stages) saw_candidate |= s.rfind("candidate: ", 0) == 0;
  CHECK(saw_candidate);
}

TEST_CASE("tetmesh_pipeline: r_log and an explicit spacing give the same candidate, compressed differently") {
  isotet::TetmeshOptions o;
  o.spacing = 0.8;  // with one level: finest 0.4 on the unit sphere, small enough for the sanitizer run
  o.levels = 1;
  o.quality = false;
  const isotet::TetmeshResult a = isotet::tetmesh_from_sdm(sphere_sdm(), o);
  o.measure = isotet::CovarianceMeasure::Log;
  const isotet::TetmeshResult b = isotet::tetmesh_from_sdm(sphere_sdm(), o);
  CHECK(a.spacing == doctest::Approx(0.8));
  CHECK(a.candidate_trials == 1);
  CHECK(a.mesh.tets == b.mesh.tets);
  // compress moves the vertices, and the measure is visible there: r_log ends elsewhere.
  REQUIRE(a.mesh.vertices.size() == b.mesh.vertices.size());
  double moved = 0;
  for (std::size_t v = 0; v < a.mesh.vertices.size(); ++v) moved = std::max(moved, (a.mesh.vertices[v] - b.mesh.vertices[v]).norm());
  CHECK(moved > 1e-3);
  CHECK(a.quality.n_tets == 0);  // not computed
}

TEST_CASE("tetmesh_pipeline: integer volumes are masks, float volumes SDMs unless a label is given") {
  isotet::TetmeshOptions o;
  isotet::Volume v = label_volume();
  CHECK(isotet::volume_is_mask(v, o));
  v.type = isotet::ScalarType::Float32;
  CHECK(!isotet::volume_is_mask(v, o));
  o.label = 3.0;
  CHECK(isotet::volume_is_mask(v, o));
}

TEST_CASE("tetmesh_pipeline: a label of a label map is meshed from the mask") {
  isotet::TetmeshOptions o;
  o.label = 3.0;
  const isotet::TetmeshResult r = isotet::tetmesh_from_volume(label_volume(), o);
  CHECK(r.input_kind == "mask");
  CHECK(r.quality.n_inverted == 0);
  CHECK(r.quality.boundary.closed_manifold());
  // The ball of radius 6 voxels, not the block of label 1.
  CHECK(r.quality.volume == doctest::Approx(4.0 / 3.0 * M_PI * 216).epsilon(0.1));
  // Fidelity against the SDM's zero level, the volume against the mask's voxels (counted here).
  const isotet::Volume v = label_volume();
  const double voxels = double(std::count(v.values.begin(), v.values.end(), 3.0));
  REQUIRE(r.quality.distance.computed);
  CHECK(r.quality.distance.voxel_size == doctest::Approx(1.0));
  CHECK(r.quality.distance.reference_volume == doctest::Approx(voxels).epsilon(1e-12));
  CHECK(r.quality.distance.volume_error == doctest::Approx((r.quality.volume - voxels) / voxels).epsilon(1e-12));
  CHECK(r.quality.distance.diagonal == doctest::Approx(12 * std::sqrt(3.0)).epsilon(0.1));
  CHECK(r.quality.distance.mesh_to_reference.p999 < 0.5);  // within half a voxel of the zero level
  CHECK(r.quality.distance.mesh_to_reference.mean < 0.1);
}

TEST_CASE("tetmesh_pipeline: --tets --error-sizing searches the error bound and lands within 5 %") {
  isotet::TetmeshOptions o;
  o.target_tets = 6000;
  o.error_sizing = true;
  o.quality = false;
  std::vector<std::string> lines;
  o.log = [&](const std::string& line) { lines.push_back(line); };
  const isotet::TetmeshResult r = isotet::tetmesh_from_sdm(sphere_sdm(), o);
  INFO(lines.size());
  CHECK(r.max_error > 0);  // the error-bounded layer was used
  CHECK(std::abs(double(r.mesh.tets.size()) / 6000 - 1) <= 0.05);
  CHECK(r.candidate_trials <= o.size_trials);
  // The bound given directly reproduces the chosen candidate.
  isotet::TetmeshOptions d;
  d.max_error = r.max_error;
  d.quality = false;
  const isotet::TetmeshResult again = isotet::tetmesh_from_sdm(sphere_sdm(), d);
  CHECK(again.mesh.tets.size() == r.mesh.tets.size());
  // Bad bounds and combinations.
  for (double bad : {-1.0, double(NAN), double(INFINITY)}) {
    d.max_error = bad;
    CHECK_THROWS_AS(isotet::tetmesh_from_sdm(sphere_sdm(), d), isotet::InputError);
  }
  d.max_error = 0.01;
  d.spacing = 0.5;
  CHECK_THROWS_AS(isotet::tetmesh_from_sdm(sphere_sdm(), d), isotet::InputError);
  d.spacing = 0;
  d.max_error_voxels = 0.5;
  CHECK_THROWS_AS(isotet::tetmesh_from_sdm(sphere_sdm(), d), isotet::InputError);
}

TEST_CASE("tetmesh_pipeline: two balls a small gap apart stay two components, a torus keeps genus 1") {
  // Balls of radius 0.5 whose surfaces are 0.2 apart (4 voxels). With a bound whose finest spacing
  // is below the gap's (E = 2e-3 on κ = 2: h_f = sqrt(8E/κ) = 0.089 < 0.2 / 2) they stay apart; with
  // a coarse budget the clean-up bridges the gap, and the report's topology check says so.
  const double gap = 0.2, c = 0.5 + gap / 2;
  isotet::Grid g;
  g.size = {53, 29, 29};
  g.origin = Vector3d(-1.3, -0.7, -0.7);
  g.spacing = Vector3d::Constant(0.05);
  const isotet::Sdm balls = isotet::test::sampled_sdm(g, [c](const Vector3d& x) {
    return std::min((x - Vector3d(-c, 0, 0)).norm(), (x - Vector3d(c, 0, 0)).norm()) - 0.5;
  });
  isotet::TetmeshOptions o;
  // The sanitizer build (about 10x slower; this test took 58 s there) runs the coarse parts only.
  if (!isotet::test::kSanitizerBuild) {
    o.max_error = 2e-3;
    const isotet::TetmeshResult r = isotet::tetmesh_from_sdm(balls, o);
    CHECK(r.quality.boundary.components == 2);
    CHECK(r.quality.boundary.euler_characteristic == 4);
    REQUIRE(r.quality.distance.computed);  // against the SDM's zero level
    CHECK(r.quality.distance.reference_components == 2);
    CHECK(r.quality.distance.topology_kept);
  }
  o.max_error = 0;
  o.target_tets = 1500;
  const isotet::TetmeshResult coarse = isotet::tetmesh_from_sdm(balls, o);
  CHECK(coarse.quality.boundary.components == 1);  // joined across the gap ...
  CHECK(!coarse.quality.distance.topology_kept);   // ... and reported
  CHECK(isotet::format_quality_table({"balls"}, {coarse.quality}).find("NO (a gap or thin part not resolved)") != std::string::npos);
  // Torus R 1, r 0.35.
  isotet::Grid t;
  t.size = {61, 61, 25};
  t.origin = Vector3d(-1.5, -1.5, -0.6);
  t.spacing = Vector3d::Constant(0.05);
  const isotet::Sdm torus = isotet::test::sampled_sdm(t, [](const Vector3d& x) {
    return std::hypot(std::hypot(x.x(), x.y()) - 1.0, x.z()) - 0.35;
  });
  o.target_tets = 3000;
  const isotet::TetmeshResult s = isotet::tetmesh_from_sdm(torus, o);
  CHECK(s.quality.boundary.components == 1);
  CHECK(s.quality.boundary.euler_characteristic == 0);
  CHECK(s.quality.distance.topology_kept);
}

TEST_CASE("tetmesh_pipeline: a surface input's fidelity is measured against that surface") {
  isotet::TetmeshOptions o;
  o.target_tets = 3000;
  o.resolution = 32;
  const isotet::TriMesh sphere = isotet::test::icosphere(4, 1.0);
  const isotet::TetmeshResult r = isotet::tetmesh_from_surface(sphere, o);
  REQUIRE(r.quality.distance.computed);
  CHECK(r.quality.distance.mesh_to_reference.samples == 9 * r.quality.boundary_triangles);
  CHECK(r.quality.distance.reference_to_mesh.samples == 9 * sphere.triangles.size());
  CHECK(r.quality.distance.voxel_size == 0);
  CHECK(r.quality.distance.reference_volume == doctest::Approx(isotet::enclosed_volume(sphere)).epsilon(1e-12));
  // Every boundary sample is within the chord error of the mesh's spacing: check against |1 − |p||.
  double worst = 0;
  for (const auto& p : isotet::face_samples(isotet::boundary_surface(r.mesh))) worst = std::max(worst, std::abs(1 - p.norm()));
  CHECK(r.quality.distance.mesh_to_reference.max <= worst + 0.005);  // 0.005: icosphere level 4's sagitta
  CHECK(r.quality.distance.mesh_to_reference.max >= worst - 0.005);
}

TEST_CASE("tetmesh_pipeline: bad options and inputs throw InputError naming the input") {
  isotet::TetmeshOptions o;
  o.name = "ball.nrrd";
  o.size_trials = 0;
  o.target_tets = 1000;
  CHECK_THROWS_WITH_AS(isotet::tetmesh_from_sdm(sphere_sdm(), o), "ball.nrrd: size_trials must be at least 1",
                       isotet::InputError);
  o.size_trials = 3;
  o.target_tets = 5;
  CHECK_THROWS_AS(isotet::tetmesh_from_sdm(sphere_sdm(), o), isotet::InputError);
  o.target_tets = 1000;
  isotet::Sdm outside = sphere_sdm();
  for (double& v : outside.values) v = std::abs(v) + 0.1;
  CHECK_THROWS_AS(isotet::tetmesh_from_sdm(outside, o), isotet::InputError);
}

TEST_CASE("tetmesh_pipeline: a mask cut by the box keeps its cut face on the box plane, without features it does not") {
  // Label 1 is the block 3..16; a block of label 2 over i = 0..9 touches the face i = 0: its cut
  // face is a square rim (4 corners where it turns 90 degrees) on that face.
  isotet::Volume v = label_volume();
  for (int k = 5; k < 15; ++k)
    for (int j = 5; j < 15; ++j)
      for (int i = 0; i < 10; ++i) v.at(i, j, k) = 2.0;
  isotet::TetmeshOptions o;
  o.label = 2.0;
  o.target_tets = 2000;
  o.keep_features = true;
  const isotet::TetmeshResult with = isotet::tetmesh_from_volume(v, o);
  REQUIRE(!with.features.curves.empty());
  for (const auto& c : with.features.curves)
    for (const auto& p : c.points) CHECK(p.x() == 0.0);  // on the box face i = 0
  CHECK(with.features.corners.size() == 4);
  CHECK(with.quality.n_inverted == 0);
  CHECK(with.compress.constrained_vertices > 0);
  // Boundary vertices: none beyond the plane x = 0; those of the cut face exactly on it.
  auto on_plane = [](const isotet::TetmeshResult& r, double& beyond) {
    std::size_t count = 0;
    beyond = 0;
    for (int b : isotet::boundary_vertices(isotet::boundary_faces(r.mesh))) {
      const double x = r.mesh.vertices[std::size_t(b)].x();
      count += x == 0.0;
      beyond = std::max(beyond, -x);
    }
    return count;
  };
  double beyond_with = 0, beyond_without = 0;
  const std::size_t flat_with = on_plane(with, beyond_with);
  CHECK(flat_with > 20);
  CHECK(beyond_with == 0.0);
  // The cut face itself, not only its rim, is on the plane: the boundary vertices within half a
  // voxel of it are all exactly on it, and some of them lie well inside the rim (y, z in (6.5, 12.5)).
  std::size_t inside_rim = 0, near_plane_off = 0;
  for (int b : isotet::boundary_vertices(isotet::boundary_faces(with.mesh))) {
    const Eigen::Vector3d& p = with.mesh.vertices[std::size_t(b)];
    if (p.x() < 0.5 && p.x() != 0.0) ++near_plane_off;
    if (p.x() == 0.0 && p.y() > 6.5 && p.y() < 12.5 && p.z() > 6.5 && p.z() < 12.5) ++inside_rim;
  }
  CHECK(near_plane_off == 0);
  CHECK(inside_rim > 0);
  // The corners of the rim are mesh vertices.
  for (const auto& corner : with.features.corners) {
    bool found = false;
    for (const auto& p : with.mesh.vertices) found |= p == corner;
    CHECK(found);
  }
  o.keep_features = false;  // detected (the default), not used
  const isotet::TetmeshResult without = isotet::tetmesh_from_volume(v, o);
  CHECK(!without.features.empty());
  CHECK(without.compress.constrained_vertices == 0);
  on_plane(without, beyond_without);
  CHECK(beyond_without > 0.0);  // today's closing of the cut bulges past the plane
}

TEST_CASE("tetmesh_pipeline: a cube surface keeps its corners and edges exactly") {
  isotet::TriMesh cube;
  for (int i = 0; i < 8; ++i) cube.vertices.push_back(Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    cube.triangles.push_back({q[0], q[1], q[2]});
    cube.triangles.push_back({q[0], q[2], q[3]});
  }
  isotet::TetmeshOptions s;
  s.resolution = 24;
  s.target_tets = 1000;
  s.keep_features = true;
  const isotet::TetmeshResult r = isotet::tetmesh_from_surface(cube, s);
  CHECK(r.features.curves.size() == 12);
  CHECK(r.features.corners.size() == 8);
  CHECK(r.quality.n_inverted == 0);
  CHECK(r.quality.MiDA > 20.0);
  // Every boundary vertex lies on the cube's surface (one coordinate 0 or 1, all in [0, 1]).
  for (int b : isotet::boundary_vertices(isotet::boundary_faces(r.mesh))) {
    const Eigen::Vector3d& p = r.mesh.vertices[std::size_t(b)];
    int on = 0;
    for (int a = 0; a < 3; ++a) {
      CHECK(p[a] >= -1e-12);
      CHECK(p[a] <= 1 + 1e-12);
      on += std::abs(p[a]) < 1e-12 || std::abs(p[a] - 1) < 1e-12;
    }
    CHECK(on >= 1);
  }
  for (const auto& corner : r.features.corners) {
    bool found = false;
    for (const auto& p : r.mesh.vertices) found |= (p - corner).norm() < 1e-12;
    CHECK(found);
  }
  // With the layer refined around the features (its rule: candidate_bcc's test): the same exactness.
  s.feature_levels = 1;
  const isotet::TetmeshResult fine = isotet::tetmesh_from_surface(cube, s);
  CHECK(fine.quality.n_inverted == 0);
  CHECK(fine.quality.MiDA > 20.0);
  for (const auto& corner : fine.features.corners) {
    bool found = false;
    for (const auto& p : fine.mesh.vertices) found |= (p - corner).norm() < 1e-12;
    CHECK(found);
  }
  s.feature_levels = -1;
  CHECK_THROWS_AS(isotet::tetmesh_from_surface(cube, s), isotet::InputError);
  s.feature_levels = 0;
  s.feature_options.feature_angle = 0.0;
  CHECK_THROWS_AS(isotet::tetmesh_from_surface(cube, s), isotet::InputError);
}
