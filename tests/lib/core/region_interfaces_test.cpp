// region_interfaces against truths computed here by brute force from the tets (every pair of tets
// compared), on a BCC block cut into three labels along staircase interfaces: the triangles of
// each label pair, their orientation, the markers, and each region's closed surface (its enclosed
// volume by the divergence theorem against the sum of its tet volumes).
#include "lib/core/region_interfaces.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <set>

#include "lib/core/error.h"
#include "tests/support/compress_test_meshes.h"

using Eigen::Vector3d;
using Face = std::array<int, 3>;
using Pair = std::array<int, 2>;

namespace {

// 216 tets on [0,3]^3: label 1 where the centroid has x < 1.5, else 2 below z = 1.5, else 12.
isotet::TetMesh three_labels() {
  isotet::TetMesh m = isotet::test::bcc_block(Vector3d::Zero(), 3, 1.0);
  for (const auto& t : m.tets) {
    const Vector3d c = 0.25 * (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]] + m.vertices[t[3]]);
    m.tet_labels.push_back(c.x() < 1.5 ? 1 : c.z() < 1.5 ? 2 : 12);
  }
  return m;
}

Face sorted(Face f) {
  std::sort(f.begin(), f.end());
  return f;
}

// Per pair (a < b; 0 = outside) the sorted faces, by comparing every tet with every other.
std::map<Pair, std::set<Face>> brute_force_pairs(const isotet::TetMesh& m) {
  std::map<Pair, std::set<Face>> out;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int f = 0; f < 4; ++f) {
      const Face face = sorted({m.tets[t][isotet::kTetFaces[f][0]], m.tets[t][isotet::kTetFaces[f][1]],
                                m.tets[t][isotet::kTetFaces[f][2]]});
      int other = 0;  // the outside, unless another tet has these three vertices
      for (std::size_t u = 0; u < m.tets.size(); ++u) {
        if (u == t) continue;
        int shared = 0;
        for (int v : m.tets[u]) shared += std::count(face.begin(), face.end(), v) > 0;
        if (shared == 3) other = m.tet_labels[u];
      }
      const int a = m.tet_labels[t];
      if (a != other) out[{std::min(a, other), std::max(a, other)}].insert(face);
    }
  return out;
}

// The tet with label `label` having `face`; its fourth vertex.
Vector3d apex_of(const isotet::TetMesh& m, const Face& face, int label) {
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    if (m.tet_labels[t] != label) continue;
    for (int f = 0; f < 4; ++f) {
      const Face k = sorted({m.tets[t][isotet::kTetFaces[f][0]], m.tets[t][isotet::kTetFaces[f][1]],
                             m.tets[t][isotet::kTetFaces[f][2]]});
      if (k == sorted(face)) return m.vertices[m.tets[t][f]];
    }
  }
  FAIL("no tet of label " << label << " has the face");
  return {};
}

}  // namespace

TEST_CASE("region_interfaces: each pair's triangles are exactly the faces between a tet of each label (brute force)") {
  const isotet::TetMesh m = three_labels();
  const auto truth = brute_force_pairs(m);
  REQUIRE(truth.size() == 6);  // 1|2, 1|12, 2|12 and the three boundaries
  const isotet::InterfaceTriangles found = isotet::interface_triangles(m, 0);
  REQUIRE(found.triangles.size() == found.pairs.size());
  std::map<Pair, std::set<Face>> got;
  for (std::size_t i = 0; i < found.triangles.size(); ++i) {
    const bool fresh = got[found.pairs[i]].insert(sorted(found.triangles[i])).second;
    CHECK(fresh);  // each face once
  }
  CHECK(got == truth);
  CHECK(std::is_sorted(found.pairs.begin(), found.pairs.end()));
  CHECK(found.base == 100);
}

TEST_CASE("region_interfaces: triangles point out of their region (the lower label between two regions)") {
  const isotet::TetMesh m = three_labels();
  const isotet::InterfaceTriangles found = isotet::interface_triangles(m, 0);
  for (std::size_t i = 0; i < found.triangles.size(); ++i) {
    const Face& t = found.triangles[i];
    const int region = found.pairs[i][0] == 0 ? found.pairs[i][1] : found.pairs[i][0];
    const Vector3d& a = m.vertices[t[0]];
    const Vector3d normal = (m.vertices[t[1]] - a).cross(m.vertices[t[2]] - a);
    CHECK(normal.dot(apex_of(m, t, region) - a) < 0);  // the region's tet lies behind the triangle
  }
}

TEST_CASE("region_interfaces: markers a*base+b with names interface_a_b and boundary_a") {
  isotet::TetMesh m = three_labels();
  isotet::add_interface_triangles(m, 0);
  const std::set<int> markers(m.triangle_labels.begin(), m.triangle_labels.end());
  CHECK(markers == std::set<int>{1, 2, 12, 102, 112, 212});
  CHECK(m.triangle_labels.size() == m.triangles.size());
  CHECK(m.triangle_label_names.at(102) == "interface_1_2");
  CHECK(m.triangle_label_names.at(212) == "interface_2_12");
  CHECK(m.triangle_label_names.at(12) == "boundary_12");
  CHECK(m.triangle_label_names.at(1) == "boundary_1");
  // Background 255 outside: pairs (L, 255), base 1000.
  const isotet::InterfaceTriangles with_255 = isotet::interface_triangles(m, 255);
  CHECK(with_255.base == 1000);
  std::set<Pair> pairs(with_255.pairs.begin(), with_255.pairs.end());
  CHECK(pairs == std::set<Pair>{{1, 2}, {1, 12}, {1, 255}, {2, 12}, {2, 255}, {12, 255}});
  CHECK(isotet::interface_name({12, 255}, 255) == "boundary_12");
  CHECK(isotet::interface_name({0, 5}, 0) == "boundary_5");
}

TEST_CASE("region_interfaces: region surfaces are closed, outward, hold the region's volume, interfaces twice and opposite") {
  const isotet::TetMesh m = three_labels();
  const std::vector<isotet::RegionSurface> regions = isotet::region_surfaces(m, 0);
  REQUIRE(regions.size() == 3);
  std::map<int, double> tet_volume;
  for (std::size_t t = 0; t < m.tets.size(); ++t) tet_volume[m.tet_labels[t]] += isotet::signed_volume(m, int(t));
  std::map<std::array<Vector3d::Scalar, 9>, int> directed;  // each triangle by its corner coordinates, in order
  for (const isotet::RegionSurface& r : regions) {
    CHECK(isotet::surface_topology(r.surface.triangles).closed_manifold());
    double enclosed = 0;  // divergence theorem: Σ a·(b×c)/6
    for (const auto& t : r.surface.triangles) {
      const Vector3d &a = r.surface.vertices[t[0]], &b = r.surface.vertices[t[1]], &c = r.surface.vertices[t[2]];
      enclosed += a.dot(b.cross(c)) / 6;
      ++directed[{a.x(), a.y(), a.z(), b.x(), b.y(), b.z(), c.x(), c.y(), c.z()}];
    }
    CHECK(enclosed == doctest::Approx(tet_volume.at(r.label)));
    CHECK(enclosed > 0);
  }
  CHECK(regions[0].label == 1);
  CHECK(regions[2].label == 12);
  // Every face between two regions: once in each direction (as a, b, c and as a, c, b up to rotation).
  const auto truth = brute_force_pairs(m);
  std::size_t between = 0;
  for (const auto& [pair, faces] : truth)
    if (pair[0] != 0) between += faces.size();
  std::size_t twice = 0;
  for (const isotet::RegionSurface& r : regions)
    for (const auto& t : r.surface.triangles) {
      const Vector3d &a = r.surface.vertices[t[0]], &b = r.surface.vertices[t[1]], &c = r.surface.vertices[t[2]];
      const std::array<Vector3d::Scalar, 9> reversed[3] = {{a.x(), a.y(), a.z(), c.x(), c.y(), c.z(), b.x(), b.y(), b.z()},
                                                           {c.x(), c.y(), c.z(), b.x(), b.y(), b.z(), a.x(), a.y(), a.z()},
                                                           {b.x(), b.y(), b.z(), a.x(), a.y(), a.z(), c.x(), c.y(), c.z()}};
      int opposite = 0;
      for (const auto& key : reversed) opposite += directed.count(key) ? directed.at(key) : 0;
      twice += opposite == 1;
    }
  CHECK(twice == 2 * between);
}

TEST_CASE("region_interfaces: non-conforming meshes, negative labels and markers beyond 32 bits are refused") {
  isotet::TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}, {0.2, 0.2, 1}};
  m.tets = {{0, 1, 2, 3}, {0, 2, 1, 4}, {0, 1, 2, 5}};
  m.tet_labels = {1, 2, 3};
  CHECK_THROWS_AS(isotet::interface_triangles(m, 0), isotet::InputError);
  m.tets.pop_back();
  m.tet_labels = {1, -2};
  CHECK_THROWS_AS(isotet::interface_triangles(m, 0), isotet::InputError);
  m.tet_labels = {1, 2};
  CHECK(isotet::interface_triangles(m, 0).triangles.size() == 7);
  CHECK(isotet::interface_marker_base(9) == 10);
  CHECK(isotet::interface_marker_base(10) == 100);
  CHECK(isotet::interface_marker_base(21474) == 100000);
  CHECK_THROWS_AS(isotet::interface_marker_base(21475), isotet::InputError);
  m.tet_labels = {1};
  CHECK_THROWS_AS(isotet::interface_triangles(m, 0), isotet::InputError);  // labels for 2 tets
}
