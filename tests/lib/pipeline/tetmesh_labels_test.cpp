// tetmesh_from_labels against truths computed here, independently of lib/candidate/region_labels:
// conformity, each region's boundary a closed manifold, the clean-up rules (checked by this file's
// own code), region volumes against the voxel volumes and interface/junction vertices against the
// exact planes, spheres and lines of the synthetic label volumes.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "lib/candidate/region_labels.h"
#include "lib/core/error.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#include "tests/test_support.h"

using Eigen::Vector3d;

namespace {

// A label volume of unit voxels (world = index) filled by `label_at(i, j, k)`.
isotet::Volume label_volume(int n, const std::function<int(int, int, int)>& label_at) {
  isotet::Volume v;
  v.grid.size = {n, n, n};
  v.type = isotet::ScalarType::UInt8;
  v.values.assign(v.grid.sample_count(), 0.0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) v.at(i, j, k) = label_at(i, j, k);
  return v;
}

using Face = std::array<int, 3>;
Face sorted_face(const isotet::TetMesh& m, std::size_t t, int f) {
  Face s{m.tets[t][std::size_t(isotet::kTetFaces[f][0])], m.tets[t][std::size_t(isotet::kTetFaces[f][1])],
         m.tets[t][std::size_t(isotet::kTetFaces[f][2])]};
  std::sort(s.begin(), s.end());
  return s;
}

// What this file checks a labelled mesh against, computed from the tets alone.
struct RegionCheck {
  std::size_t faces_in_three_or_more = 0;        // conformity: 0
  std::map<int, double> volume;                  // per label, world units³
  std::map<int, bool> closed_manifold;           // each region's boundary (oriented from its side)
  std::size_t all_four_on_boundaries = 0;        // rule (ii)
  std::size_t interior_edges_between_boundaries = 0;  // rule (iii)
  std::vector<std::set<int>> vertex_labels;      // labels of the tets around each vertex
  std::vector<char> outer;                       // vertex on a face of one tet
};

RegionCheck check_regions(const isotet::TetMesh& m) {
  RegionCheck c;
  REQUIRE(m.tet_labels.size() == m.tets.size());
  std::map<Face, std::vector<std::pair<std::size_t, int>>> faces;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int f = 0; f < 4; ++f) faces[sorted_face(m, t, f)].push_back({t, f});
  c.outer.assign(m.vertices.size(), 0);
  c.vertex_labels.assign(m.vertices.size(), {});
  std::map<int, std::vector<std::array<int, 3>>> region_faces;
  for (const auto& [key, uses] : faces) {
    if (uses.size() > 2) ++c.faces_in_three_or_more;
    if (uses.size() == 1)
      for (int v : key) c.outer[std::size_t(v)] = 1;
    for (const auto& [t, f] : uses) {
      const bool other = uses.size() == 1 || m.tet_labels[uses[0].first] != m.tet_labels[uses[1].first];
      if (!other) continue;
      region_faces[m.tet_labels[t]].push_back({m.tets[t][std::size_t(isotet::kTetFaces[f][0])],
                                               m.tets[t][std::size_t(isotet::kTetFaces[f][1])],
                                               m.tets[t][std::size_t(isotet::kTetFaces[f][2])]});
    }
  }
  for (const auto& [label, tris] : region_faces) c.closed_manifold[label] = isotet::surface_topology(tris).closed_manifold();
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    c.volume[m.tet_labels[t]] += isotet::signed_volume(m, int(t));
    for (int v : m.tets[t]) c.vertex_labels[std::size_t(v)].insert(m.tet_labels[t]);
  }
  auto on_boundaries = [&](int v) { return c.outer[std::size_t(v)] || c.vertex_labels[std::size_t(v)].size() > 1; };
  for (const auto& tet : m.tets)
    c.all_four_on_boundaries += on_boundaries(tet[0]) && on_boundaries(tet[1]) && on_boundaries(tet[2]) && on_boundaries(tet[3]);
  // Edges: the labels around each, and whether an outer face holds it.
  std::map<std::pair<int, int>, std::set<int>> edge_labels;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (const auto& e : isotet::kTetEdges) {
      const int a = m.tets[t][std::size_t(e[0])], b = m.tets[t][std::size_t(e[1])];
      edge_labels[{std::min(a, b), std::max(a, b)}].insert(m.tet_labels[t]);
    }
  std::set<std::pair<int, int>> outer_edges;
  for (const auto& [key, uses] : faces)
    if (uses.size() == 1)
      for (int i = 0; i < 3; ++i)
        for (int j = i + 1; j < 3; ++j) outer_edges.insert({key[std::size_t(i)], key[std::size_t(j)]});
  for (const auto& [edge, labels] : edge_labels)
    if (labels.size() == 1 && !outer_edges.count(edge) && on_boundaries(edge.first) && on_boundaries(edge.second))
      ++c.interior_edges_between_boundaries;
  return c;
}

isotet::TetmeshResult mesh_labels(const isotet::Volume& v, std::size_t tets, const std::string& labels = "all") {
  isotet::TetmeshOptions o;
  o.target_tets = tets;
  o.quality = false;
  o.regions = isotet::parse_label_selection(labels);
  return isotet::tetmesh_from_labels(v, o);
}

double min_dihedral_deg(const isotet::TetMesh& m) {
  double lo = 180;
  for (const auto& t : m.tets) {
    const Vector3d p[4] = {m.vertices[std::size_t(t[0])], m.vertices[std::size_t(t[1])], m.vertices[std::size_t(t[2])],
                           m.vertices[std::size_t(t[3])]};
    for (const auto& e : isotet::kTetEdges) {  // the dihedral angle at edge (a, b), between faces abc and abd
      int o[2], n = 0;
      for (int k = 0; k < 4; ++k)
        if (k != e[0] && k != e[1]) o[n++] = k;
      const Vector3d axis = (p[e[1]] - p[e[0]]).normalized();
      Vector3d u = p[o[0]] - p[e[0]], w = p[o[1]] - p[e[0]];
      u -= u.dot(axis) * axis;
      w -= w.dot(axis) * axis;
      lo = std::min(lo, std::acos(std::clamp(u.normalized().dot(w.normalized()), -1.0, 1.0)) * 180.0 / M_PI);
    }
  }
  return lo;
}

void check_common(const isotet::TetmeshResult& r, const RegionCheck& c) {
  CHECK(c.faces_in_three_or_more == 0);
  for (const auto& entry : c.closed_manifold) {  // no structured binding: doctest's INFO captures it in a lambda (clang 14)
    const int label = entry.first;
    const bool closed = entry.second;
    INFO("label " << label);
    CHECK(closed);
  }
  CHECK(c.all_four_on_boundaries == 0);
  CHECK(c.interior_edges_between_boundaries == 0);
  CHECK(r.regions.remaining.total() == 0);
  for (std::size_t t = 0; t < r.mesh.tets.size(); ++t) REQUIRE(isotet::signed_volume(r.mesh, int(t)) > 0.0);
}

}  // namespace

TEST_CASE("tetmesh_labels: two touching boxes share one flat interface, conforming, with their voxel volumes") {
  // Label 1 on voxels x in [6, 16), label 2 on [16, 26), both y, z in [6, 20): the interface is the
  // plane x = 15.5 (voxel centres at integers), each box 10 x 14 x 14 = 1960 voxels.
  const isotet::Volume v = label_volume(32, [](int i, int j, int k) {
    if (j < 6 || j >= 20 || k < 6 || k >= 20 || i < 6 || i >= 26) return 0;
    return i < 16 ? 1 : 2;
  });
  const isotet::TetmeshResult r = mesh_labels(v, 8000);
  const RegionCheck c = check_regions(r.mesh);
  check_common(r, c);
  REQUIRE(c.volume.size() == 2);
  // The union's SDM rounds the box's outer edges and corners (sub-voxel fit, radius about one
  // voxel): per region 8 edges of length 10-14 lose (1 − π/4)·r² each, ≈ 25 of 1960 voxels (1.3 %);
  // the interface itself is flat and exact. Measured: see docs/decisions.md#labels-test-tolerances.
  for (int label : {1, 2}) {
    INFO("label " << label << " volume " << c.volume.at(label));
    CHECK(std::abs(c.volume.at(label) / 1960.0 - 1.0) < 0.03);
  }
  // Interface vertices (both labels around them, off the outer boundary) on the plane x = 15.5.
  double worst = 0;
  std::size_t on_interface = 0;
  for (std::size_t p = 0; p < r.mesh.vertices.size(); ++p)
    if (c.vertex_labels[p].size() == 2 && !c.outer[p]) {
      ++on_interface;
      worst = std::max(worst, std::abs(r.mesh.vertices[p].x() - 15.5));
    }
  CHECK(on_interface > 20);
  INFO("worst interface vertex off the plane: " << worst);
  CHECK(worst < 0.05);
  CHECK(min_dihedral_deg(r.mesh) > 5.0);
}

TEST_CASE("tetmesh_labels: a ball inside a ball: the nested interface on its sphere") {
  // Label 2: voxel centres within radius 5 of c; label 1: within 10 (and outside 5).
  const double cx = 13.5;
  const isotet::Volume v = label_volume(28, [&](int i, int j, int k) {
    const double r = std::sqrt((i - cx) * (i - cx) + (j - cx) * (j - cx) + (k - cx) * (k - cx));
    return r < 5.0 ? 2 : r < 10.0 ? 1 : 0;
  });
  const isotet::TetmeshResult r = mesh_labels(v, 6000);
  const RegionCheck c = check_regions(r.mesh);
  check_common(r, c);
  // The voxelised spheres lie within half a voxel of radius 5 and 10 (a voxel centre inside is
  // within r, its outer faces within r + √3/2; the sub-voxel fit passes between the centres).
  double worst_inner = 0, worst_outer = 0;
  std::size_t inner = 0;
  const Vector3d centre(cx, cx, cx);
  for (std::size_t p = 0; p < r.mesh.vertices.size(); ++p) {
    const double radius = (r.mesh.vertices[p] - centre).norm();
    if (c.outer[p]) worst_outer = std::max(worst_outer, std::abs(radius - 10.0));
    else if (c.vertex_labels[p].size() == 2) ++inner, worst_inner = std::max(worst_inner, std::abs(radius - 5.0));
  }
  CHECK(inner > 20);
  INFO("inner " << worst_inner << ", outer " << worst_outer);
  CHECK(worst_inner < 0.5);
  CHECK(worst_outer < 0.5);
  // Volumes: the exact balls', within the voxelisation's own error (5 % at radius 5 voxels).
  CHECK(std::abs(c.volume.at(2) / (4.0 / 3.0 * M_PI * 125.0) - 1.0) < 0.05);
  CHECK(std::abs(c.volume.at(1) / (4.0 / 3.0 * M_PI * (1000.0 - 125.0)) - 1.0) < 0.05);
}

TEST_CASE("tetmesh_labels: three labels meeting along a line keep their junction curve") {
  // Label 1: x < 16; label 2: x ≥ 16, y < 16; label 3: x ≥ 16, y ≥ 16; all in the box [6, 26)³.
  // The three meet on the line x = y = 15.5.
  const isotet::Volume v = label_volume(32, [](int i, int j, int k) {
    if (i < 6 || i >= 26 || j < 6 || j >= 26 || k < 6 || k >= 26) return 0;
    return i < 16 ? 1 : j < 16 ? 2 : 3;
  });
  const isotet::TetmeshResult r = mesh_labels(v, isotet::test::kSanitizerBuild ? 3000 : 6000);
  const RegionCheck c = check_regions(r.mesh);
  check_common(r, c);
  double worst = 0;
  std::size_t junction = 0;
  for (std::size_t p = 0; p < r.mesh.vertices.size(); ++p)
    if (c.vertex_labels[p].size() == 3 && !c.outer[p]) {
      ++junction;
      const Vector3d& x = r.mesh.vertices[p];
      worst = std::max(worst, std::hypot(x.x() - 15.5, x.y() - 15.5));
    }
  CHECK(junction >= 5);
  // The truth is the line; the fields' own junction is off it: each label's sub-voxel fit rounds
  // its edges (label 2's Φ is 0.71 voxel on the line, label 1's 0.01), which puts the point where
  // all three are equal about 0.4 voxel from the line; junction vertices are pulled there by the
  // solves, not snapped (interface_constraints.h). Measured worst: 0.57 voxel. Bound: 0.75 voxel.
  INFO("worst junction vertex off the line: " << worst);
  CHECK(worst < 0.75);
}

TEST_CASE("tetmesh_labels: a one-voxel label is meshed or reported, never lost silently") {
  const isotet::Volume v = label_volume(24, [](int i, int j, int k) {
    if (i == 12 && j == 12 && k == 12) return 2;
    return (i >= 4 && i < 20 && j >= 4 && j < 20 && k >= 4 && k < 20) ? 1 : 0;
  });
  const isotet::TetmeshResult r = mesh_labels(v, 3000);
  REQUIRE(r.regions.labels == std::vector<int>{1, 2});
  const bool meshed = r.regions.tets[1] > 0;
  const bool reported = r.regions.empty_labels == std::vector<int>{2};
  CHECK(meshed != reported);
  CHECK(r.regions.tets[0] > 0);
  const RegionCheck c = check_regions(r.mesh);
  CHECK(c.faces_in_three_or_more == 0);
  CHECK(r.regions.remaining.total() == 0);
}

TEST_CASE("tetmesh_labels: an absent label is an error naming it") {
  const isotet::Volume v = label_volume(12, [](int i, int, int) { return i > 3 && i < 9 ? 1 : 0; });
  isotet::TetmeshOptions o;
  o.name = "seg.nii.gz";
  o.regions = isotet::parse_label_selection("1,7");
  CHECK_THROWS_WITH_AS(isotet::tetmesh_from_labels(v, o), "seg.nii.gz: label 7 is not in the volume", isotet::InputError);
}

TEST_CASE("tetmesh_labels: --tets counts the tets the interface clean-up adds (eight blocks, many interfaces)") {
  // Eight labels in 2 x 2 x 2 blocks of 8 voxels: interfaces on three planes and junctions where
  // they meet, so the clean-up splits many edges; the size search counts them (it did not: the
  // result overshot the target by the splits, 2.5x on the brain tissues).
  const isotet::Volume v = label_volume(24, [](int i, int j, int k) {
    if (i < 4 || i >= 20 || j < 4 || j >= 20 || k < 4 || k >= 20) return 0;
    return 1 + (i >= 12) + 2 * (j >= 12) + 4 * (k >= 12);
  });
  const std::size_t target = 6000;
  const isotet::TetmeshResult r = mesh_labels(v, target);
  INFO("tets " << r.mesh.tets.size() << ", split edges " << r.regions.split_edges);
  CHECK(r.regions.split_edges * 20 > target);  // the splits matter here: > 5 % of the target in edges
  CHECK(r.candidate_tets == r.mesh.tets.size());
  CHECK(std::abs(double(r.mesh.tets.size()) / double(target) - 1.0) <= 0.05);
  // Not asserted: this many junctions leave a few clean-up violations (issue 18's open part).
  MESSAGE("violations left: " << r.regions.remaining.total());
}
