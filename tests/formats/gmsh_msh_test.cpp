#include "formats/gmsh_msh.h"

#include <doctest/doctest.h>

#include <chrono>
#include <sstream>

#include "lib/core/error.h"

using isotet::TetMesh;
using isotet::formats::read_gmsh_msh;
using isotet::formats::write_gmsh_msh;

namespace {

// Three positively oriented tets around the edge (0,1), coordinates not exact in float.
TetMesh three_tets(std::vector<int> labels) {
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0.1, 1.0 / 3.0, 0}, {0.2, 0.3, 0.7}, {0.4, -2.0 / 3.0, 0.1}, {0.3, 0.1, -0.9}};
  m.tets = {{0, 1, 2, 3}, {0, 4, 1, 3}, {0, 2, 1, 5}};
  m.tet_labels = std::move(labels);
  m.cell_data = {{"quality", {0.5, 1.0 / 7.0, 0.25}}};
  m.point_data = {{"distance", {0, 1, 2, 3, 4.5, -1e-300}}};
  return m;
}

std::string write(const TetMesh& m, bool binary) {
  std::ostringstream out(std::ios::binary);
  write_gmsh_msh(out, m, binary);
  return out.str();
}

void check_equal(const TetMesh& a, const TetMesh& b) {
  CHECK(a.vertices == b.vertices);
  CHECK(a.tets == b.tets);
  CHECK(a.tet_labels == b.tet_labels);
  REQUIRE(a.cell_data.size() == b.cell_data.size());
  for (std::size_t f = 0; f < a.cell_data.size(); ++f) {
    CHECK(a.cell_data[f].name == b.cell_data[f].name);
    CHECK(a.cell_data[f].values == b.cell_data[f].values);
  }
  REQUIRE(a.point_data.size() == b.point_data.size());
  for (std::size_t f = 0; f < a.point_data.size(); ++f) {
    CHECK(a.point_data[f].name == b.point_data[f].name);
    CHECK(a.point_data[f].values == b.point_data[f].values);
  }
}

}  // namespace

TEST_CASE("gmsh_msh: ASCII and binary round trips are exact (coordinates, tets, labels, fields)") {
  const TetMesh m = three_tets({1, 1, 7});
  for (bool binary : {false, true}) {
    CAPTURE(binary);
    check_equal(m, read_gmsh_msh(write(m, binary), binary ? "t.msh(binary)" : "t.msh"));
  }
}

TEST_CASE("gmsh_msh: ASCII layout: MeshFormat, PhysicalNames, one volume entity per label, type-4 blocks") {
  const std::string text = write(three_tets({1, 1, 7}), false);
  CHECK(text.rfind("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n", 0) == 0);
  CHECK(text.find("$PhysicalNames\n2\n3 1 \"region_1\"\n3 7 \"region_7\"\n$EndPhysicalNames\n") != std::string::npos);
  CHECK(text.find("$Entities\n0 0 0 2 \n") != std::string::npos);
  // Entity 2 (label 7) holds tet 2 only: its bounding box is that tet's.
  CHECK(text.find("\n2 0 0 -0.90000000000000002 1 0.33333333333333331 0 1 7 0 \n") != std::string::npos);
  CHECK(text.find("$Nodes\n1 6 1 6 \n3 1 0 6 \n1 \n2 \n") != std::string::npos);
  CHECK(text.find("$Elements\n2 3 1 3 \n3 1 4 2 \n1 1 2 3 4 \n2 1 5 2 4 \n3 2 4 1 \n3 1 3 2 6 \n$EndElements\n") !=
        std::string::npos);
  CHECK(text.find("$ElementData\n1\n\"quality\"\n1\n0\n3\n0\n1\n3\n") != std::string::npos);
}

TEST_CASE("gmsh_msh: binary layout: endianness int, size_t counts") {
  const std::string bytes = write(three_tets({1, 1, 7}), true);
  REQUIRE(bytes.rfind("$MeshFormat\n4.1 1 8\n", 0) == 0);
  std::int32_t one;
  std::memcpy(&one, bytes.data() + 20, 4);
  CHECK(one == 1);
  CHECK(bytes.compare(24, 16, "\n$EndMeshFormat\n") == 0);
  const std::size_t nodes = bytes.find("$Nodes\n");
  REQUIRE(nodes != std::string::npos);
  std::uint64_t header[4];
  std::memcpy(header, bytes.data() + nodes + 7, sizeof header);
  CHECK(header[0] == 1);
  CHECK(header[1] == 6);
  CHECK(header[2] == 1);
  CHECK(header[3] == 6);
}

TEST_CASE("gmsh_msh: interleaved labels come back grouped by label, fields following their tets") {
  const TetMesh m = three_tets({5, 2, 5});
  for (bool binary : {false, true}) {
    const TetMesh back = read_gmsh_msh(write(m, binary), "t.msh");
    CHECK(back.tets == std::vector<std::array<int, 4>>{m.tets[1], m.tets[0], m.tets[2]});
    CHECK(back.tet_labels == std::vector<int>{2, 5, 5});
    REQUIRE(back.cell_data.size() == 1);
    CHECK(back.cell_data[0].values == std::vector<double>{1.0 / 7.0, 0.5, 0.25});
    CHECK(back.vertices == m.vertices);
  }
}

TEST_CASE("gmsh_msh: labels <= 0 get physical tags 1..K and survive through the group names") {
  const TetMesh m = three_tets({-3, 0, 0});
  const std::string text = write(m, false);
  CHECK(text.find("3 1 \"region_-3\"\n3 2 \"region_0\"\n") != std::string::npos);
  CHECK(read_gmsh_msh(text, "t.msh").tet_labels == m.tet_labels);
}

TEST_CASE("gmsh_msh: a mesh without labels is one entity without physical groups") {
  const TetMesh m = three_tets({});
  const std::string text = write(m, false);
  CHECK(text.find("$PhysicalNames") == std::string::npos);
  const TetMesh back = read_gmsh_msh(text, "t.msh");
  CHECK(back.tet_labels.empty());
  CHECK(back.tets == m.tets);
}

TEST_CASE("gmsh_msh: reads a Gmsh-style file with sparse node tags, a triangle block and named groups") {
  const std::string msh =
      "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
      "$PhysicalNames\n2\n2 10 \"skin\"\n3 20 \"body\"\n$EndPhysicalNames\n"
      "$Entities\n0 0 1 1\n5 0 0 0 1 1 0 1 10 0\n8 0 0 0 1 1 1 1 20 1 5\n$EndEntities\n"
      "$Comments\nignored $Nodes text\n$EndComments\n"
      "$Nodes\n2 4 10 40\n2 5 0 3\n10\n20\n30\n0 0 0\n1 0 0\n0 1 0\n3 8 0 1\n40\n0 0 1\n$EndNodes\n"
      "$Elements\n2 2 1 7\n2 5 2 1\n1 10 30 20\n3 8 4 1\n7 10 20 30 40\n$EndElements\n";
  const TetMesh m = read_gmsh_msh(msh, "gmsh.msh");
  REQUIRE(m.vertices.size() == 4);
  CHECK(m.vertices[3] == Eigen::Vector3d(0, 0, 1));
  CHECK(m.tets == std::vector<std::array<int, 4>>{{0, 1, 2, 3}});
  CHECK(m.tet_labels == std::vector<int>{20});
  CHECK(m.triangles == std::vector<std::array<int, 3>>{{0, 2, 1}});
  CHECK(m.triangle_labels == std::vector<int>{10});
}

TEST_CASE("gmsh_msh: malformed files are FormatErrors naming the file") {
  const std::string text = write(three_tets({1, 1, 7}), false);
  const std::string bytes = write(three_tets({1, 1, 7}), true);
  auto fails = [](const std::string& data, const std::string& start) {
    try {
      read_gmsh_msh(data, "bad.msh");
      return std::string("accepted");
    } catch (const isotet::FormatError& e) {
      return std::string(e.what()).rfind(start, 0) == 0 ? std::string("ok") : std::string(e.what());
    }
  };
  CHECK(fails("", "bad.msh: file is empty") == "ok");
  CHECK(fails("garbage\n", "bad.msh:1: expected a $Section") == "ok");
  CHECK(fails("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n", "bad.msh:2: MSH version 2.2 is not read") == "ok");
  CHECK(fails(text.substr(0, text.size() / 2), "bad.msh:") == "ok");
  CHECK(fails(bytes.substr(0, bytes.size() / 2), "bad.msh: ") == "ok");
  std::string undefined = text;
  undefined.replace(undefined.find("\n1 1 2 3 4 \n"), 12, "\n1 1 2 3 99 \n");
  CHECK(fails(undefined, "bad.msh:33: element 1 refers to node 99, which $Nodes does not define") == "ok");
  const auto start = std::chrono::steady_clock::now();
  // Found by fuzzing: a huge tag count in $ElementData used to spin.
  std::string tags = text;
  tags.replace(tags.find("$ElementData\n1\n"), 15, "$ElementData\n13222808754\n");
  CHECK(fails(tags, "bad.msh:") == "ok");
  CHECK(fails("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1000000000000 1 1000000000000\n", "bad.msh:5: nodes: "
              "1000000000000 declared") == "ok");
  std::string huge = bytes;
  const std::size_t nodes = huge.find("$Nodes\n") + 7;
  const std::uint64_t count = 1000000000000ULL;
  std::memcpy(&huge[nodes + 8], &count, 8);
  CHECK(fails(huge, "bad.msh: nodes: 1000000000000 declared") == "ok");
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(1));
}

TEST_CASE("gmsh_msh: triangles beside the tets: their physical groups and names, NaN in $ElementData, tet fields kept") {
  TetMesh m = three_tets({1, 1, 2});
  m.triangles = {{0, 1, 2}, {0, 1, 3}, {0, 2, 1}};
  m.triangle_labels = {12, 1, 12};
  m.triangle_label_names = {{12, "interface_1_2"}};
  m.tet_label_names = {{2, "two"}};
  for (bool binary : {false, true}) {
    CAPTURE(binary);
    const std::string bytes = write(m, binary);
    const TetMesh back = read_gmsh_msh(bytes, "m.msh");
    check_equal(m, back);
    CHECK(back.triangles == std::vector<std::array<int, 3>>{{0, 1, 3}, {0, 1, 2}, {0, 2, 1}});  // grouped by label
    CHECK(back.triangle_labels == std::vector<int>{1, 12, 12});
    CHECK(back.triangle_label_names == m.triangle_label_names);
    CHECK(back.tet_label_names == m.tet_label_names);
    CHECK(bytes.find("$PhysicalNames\n3\n3 1 \"region_1\"\n3 2 \"two\"\n2 12 \"interface_1_2\"\n") != std::string::npos);
    if (!binary) CHECK(bytes.find("\"quality\"\n1\n0\n3\n0\n1\n6\n1 0.5 \n2 0.14285714285714285 \n3 0.25 \n4 nan \n") != std::string::npos);
  }
}
