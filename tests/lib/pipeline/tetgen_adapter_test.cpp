// Runs only in builds with ISOTET_WITH_TETGEN (./run always enables it); without it one test case
// stands in and reports itself skipped (doctest's skip; ctest shows it as Skipped, see
// tests/CMakeLists.txt), so the missing tests are visible instead of silently gone.
#ifdef ISOTET_WITH_TETGEN
#include "lib/pipeline/tetgen_adapter.h"

#include <doctest/doctest.h>

#include "lib/core/error.h"

namespace {

isotet::TriMesh unit_cube_surface() {
  isotet::TriMesh cube;
  for (int v = 0; v < 8; ++v) cube.vertices.push_back({double(v & 1), double((v >> 1) & 1), double((v >> 2) & 1)});
  // Outward, counter-clockwise faces.
  cube.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                    {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return cube;
}

}  // namespace

TEST_CASE("tetgen_adapter: the switch string follows the options") {
  isotet::TetgenOptions options;
  CHECK(options.switches() == "pq1.2Q");
  options.min_dihedral_deg = 15;
  options.max_radius_edge = 1.1;
  options.max_volume = 0.01;
  CHECK(options.switches() == "pq1.1/15a0.01Q");
}

TEST_CASE("tetgen_adapter: a unit cube is filled by positively oriented tets of total volume 1") {
  isotet::TetgenOptions options;
  options.max_volume = 0.01;
  const isotet::TetMesh mesh = isotet::tetgen_tetrahedralize(unit_cube_surface(), options);
  REQUIRE(mesh.tets.size() >= 100);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) REQUIRE(isotet::signed_volume(mesh, int(t)) > 0);
  CHECK(isotet::mesh_volume(mesh) == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(isotet::surface_topology(isotet::boundary_faces(mesh)).closed_manifold());
}

TEST_CASE("tetgen_adapter: an empty surface is an input error") {
  CHECK_THROWS_AS(isotet::tetgen_tetrahedralize(isotet::TriMesh{}), isotet::InputError);
}
#else
#include <doctest/doctest.h>

TEST_CASE("tetgen_adapter: skipped, this build has ISOTET_WITH_TETGEN=OFF (configure with -DISOTET_WITH_TETGEN=ON)" *
          doctest::skip()) {
  FAIL("the TetGen adapter is not built");
}
#endif
