// region_violations on hand-built labelled meshes: each rule of lib/candidate/region_labels.h
// provoked on its own small input, counted by hand.
#include "lib/candidate/region_labels.h"

#include <doctest/doctest.h>

#include <array>
#include <vector>

#include "lib/core/error.h"

namespace {

// The 8 tets of an octahedron around its centre (vertex 0), positively oriented; tet k spans the
// octant with signs of its axis vertices (+x: 1, −x: 2, +y: 3, −y: 4, +z: 5, −z: 6).
isotet::TetMesh octahedron_star() {
  isotet::TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int x : {1, 2})
    for (int y : {3, 4})
      for (int z : {5, 6}) {
        std::array<int, 4> t{0, x, y, z};
        if (isotet::six_signed_volume(m.vertices[0], m.vertices[std::size_t(x)], m.vertices[std::size_t(y)],
                                      m.vertices[std::size_t(z)]) < 0)
          std::swap(t[2], t[3]);
        m.tets.push_back(t);
      }
  return m;
}

}  // namespace

TEST_CASE("region_labels: two tets of one label meeting at a vertex make it non-manifold (rule i)") {
  isotet::TetMesh m = octahedron_star();
  REQUIRE(m.tets.size() == 8);
  // Octants (+,+,+) = tet 0 and (−,−,−) = tet 7 are label 1, the other six label 2: around the
  // centre each region's boundary is two separate fans of three faces.
  m.tet_labels = {1, 2, 2, 2, 2, 2, 2, 1};
  const isotet::RegionViolations v = isotet::region_violations(m);
  CHECK(v.nonmanifold_vertices == 1);
  CHECK(v.nonmanifold_edges == 0);
  // Every tet has its three outer vertices and the centre, on the interfaces: rule (ii) for all 8.
  CHECK(v.boundary_vertex_tets == 8);
  // No edge inside one region off the outer boundary: the centre's six edges each touch both labels.
  CHECK(v.interior_boundary_edges == 0);
}

TEST_CASE("region_labels: one label in a half-space of the star is clean but for the centre's tets") {
  isotet::TetMesh m = octahedron_star();
  // x > 0 octants label 1, x < 0 label 2: each region's boundary around the centre is one disc.
  m.tet_labels.clear();
  for (const auto& t : m.tets) m.tet_labels.push_back(t[1] == 1 || t[2] == 1 || t[3] == 1 ? 1 : 2);
  const isotet::RegionViolations v = isotet::region_violations(m);
  CHECK(v.nonmanifold_vertices == 0);
  CHECK(v.nonmanifold_edges == 0);
  CHECK(v.boundary_vertex_tets == 8);
}

TEST_CASE("region_labels: one label everywhere has no interface violation") {
  isotet::TetMesh m = octahedron_star();
  m.tet_labels.assign(8, 3);
  const isotet::RegionViolations v = isotet::region_violations(m);
  CHECK(v.nonmanifold_vertices == 0);
  CHECK(v.boundary_vertex_tets == 0);  // the centre is interior
  m.tet_labels.pop_back();  // one label short
  CHECK_THROWS_AS(isotet::region_violations(m), isotet::InputError);
}
