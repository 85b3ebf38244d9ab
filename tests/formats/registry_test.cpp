// The registry's region outputs (issue 18): a labelled mesh with its interface triangles and names
// through every tet format and back through our readers, and the per-region surfaces.
#include "formats/registry.h"

#include <doctest/doctest.h>

#include <filesystem>
#include <set>

#include "formats/gltf.h"
#include "lib/core/error.h"
#include "lib/core/region_interfaces.h"
#include "tests/support/compress_test_meshes.h"
#include "tests/test_support.h"

using Eigen::Vector3d;

namespace {

// A BCC block in two labels, 1 (x < 1) and 2, with its interface triangles and names.
isotet::TetMesh two_regions() {
  isotet::TetMesh m = isotet::test::bcc_block(Vector3d::Zero(), 2, 1.0);
  for (const auto& t : m.tets) {
    const Vector3d c = 0.25 * (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]] + m.vertices[t[3]]);
    m.tet_labels.push_back(c.x() < 1 ? 1 : 2);
  }
  isotet::add_interface_triangles(m, 0);
  m.tet_label_names = {{1, "left lobe"}, {2, "right\"lobe"}};
  return m;
}

}  // namespace

TEST_CASE("registry: interface triangles and names round trip through .msh (binary, ASCII), .mesh and TetGen") {
  const isotet::TetMesh m = two_regions();
  REQUIRE(std::set<int>(m.triangle_labels.begin(), m.triangle_labels.end()) == std::set<int>{1, 2, 12});
  isotet::test::TempDir dir("registry");
  for (const char* format : {"msh", "msh-ascii", "mesh", "tetgen"}) {
    CAPTURE(format);
    const std::string path = dir.file(std::string("m.") + (format[1] == 's' ? "msh" : format[0] == 'm' ? "mesh" : "node"));
    isotet::formats::write_tet_mesh(path, m, format);
    const isotet::TetMesh back = isotet::formats::read_tet_mesh(path);
    // Gmsh groups the tets by label (the pairs (tet, label) are the same); triangles are sorted by
    // pair already, so their grouping by marker keeps the order.
    std::vector<std::pair<std::array<int, 4>, int>> tets, back_tets;
    for (std::size_t t = 0; t < m.tets.size(); ++t) tets.emplace_back(m.tets[t], m.tet_labels[t]);
    REQUIRE(back.tet_labels.size() == back.tets.size());
    for (std::size_t t = 0; t < back.tets.size(); ++t) back_tets.emplace_back(back.tets[t], back.tet_labels[t]);
    std::sort(tets.begin(), tets.end());
    std::sort(back_tets.begin(), back_tets.end());
    CHECK(back_tets == tets);
    CHECK(back.vertices == m.vertices);
    CHECK(back.triangles == m.triangles);
    CHECK(back.triangle_labels == m.triangle_labels);
    if (format[1] == 's') {  // Gmsh: the names as physical names
      CHECK(back.triangle_label_names == m.triangle_label_names);
      CHECK(back.tet_label_names == std::map<int, std::string>{{1, "left lobe"}, {2, "right'lobe"}});
    }
  }
}

TEST_CASE("registry: VTK and VTU keep the tets only, with the region names as field data") {
  const isotet::TetMesh m = two_regions();
  isotet::test::TempDir dir("registry");
  for (const char* format : {"vtk", "vtk-ascii"}) {
    CAPTURE(format);
    isotet::formats::write_tet_mesh(dir.file("m.vtk"), m, format);
    const isotet::TetMesh back = isotet::formats::read_tet_mesh(dir.file("m.vtk"));
    CHECK(back.tets == m.tets);
    CHECK(back.tet_labels == m.tet_labels);
    CHECK(back.triangles.empty());
    CHECK(back.cell_data.empty());
    CHECK(back.tet_label_names == m.tet_label_names);
  }
  isotet::formats::write_tet_mesh(dir.file("m.vtu"), m);
  const std::string xml = isotet::test::file_bytes(dir.file("m.vtu"));
  CHECK(xml.find("<FieldData>\n      <DataArray type=\"Int32\" Name=\"left lobe\" NumberOfTuples=\"1\"") != std::string::npos);
  CHECK(xml.find("Name=\"right&quot;lobe\"") != std::string::npos);
  CHECK(xml.find("NumberOfCells=\"" + std::to_string(m.tets.size()) + "\"") != std::string::npos);
}

TEST_CASE("registry: per-region surfaces, one file each (STEM_label_L.EXT) or one glTF node each") {
  const isotet::TetMesh m = two_regions();
  const std::vector<isotet::RegionSurface> regions = isotet::region_surfaces(m, 0);
  REQUIRE(regions.size() == 2);
  isotet::test::TempDir dir("registry");
  CHECK(isotet::formats::region_surface_path("a/b.c/seg.ply", 5) == "a/b.c/seg_label_5.ply");
  CHECK(isotet::formats::region_surface_path("a/b.c/seg", 5) == "a/b.c/seg_label_5");
  const auto written = isotet::formats::write_region_surfaces(dir.file("seg.off"), regions, m.tet_label_names);
  CHECK(written == std::vector<std::string>{dir.file("seg_label_1.off"), dir.file("seg_label_2.off")});
  CHECK(!std::filesystem::exists(dir.file("seg.off")));
  for (std::size_t r = 0; r < 2; ++r) {
    const isotet::TriMesh back = isotet::formats::read_surface(written[r]);
    CHECK(back.triangles == regions[r].surface.triangles);
    CHECK(back.vertices.size() == regions[r].surface.vertices.size());
  }
  isotet::formats::write_region_surfaces(dir.file("seg.gltf"), regions, {{2, "right"}});
  const std::string json = isotet::test::file_bytes(dir.file("seg.gltf"));
  CHECK(json.find("\"name\": \"region_1\"") != std::string::npos);
  CHECK(json.find("\"name\": \"right\"") != std::string::npos);
  const isotet::TriMesh all = isotet::formats::read_surface(dir.file("seg.gltf"));
  CHECK(all.triangles.size() == regions[0].surface.triangles.size() + regions[1].surface.triangles.size());
  CHECK_THROWS_AS(isotet::formats::write_region_surfaces("-", regions, {}, "ply"), isotet::InputError);
}

TEST_CASE("registry: a failing region surface removes the ones already written") {
  std::vector<isotet::RegionSurface> regions = isotet::region_surfaces(two_regions(), 0);
  regions[1].surface.triangles[0][0] = 99999;  // refused by validation
  isotet::test::TempDir dir("registry");
  CHECK_THROWS_AS(isotet::formats::write_region_surfaces(dir.file("seg.ply"), regions, {}), isotet::FormatError);
  CHECK(!std::filesystem::exists(dir.file("seg_label_1.ply")));
  CHECK(!std::filesystem::exists(dir.file("seg_label_2.ply")));
}
