#include "formats/medit.h"

#include <doctest/doctest.h>

#include <chrono>
#include <sstream>

#include "lib/core/error.h"
#include "tests/test_support.h"

using isotet::FormatError;
using isotet::TetMesh;
using isotet::formats::read_medit;
using isotet::formats::write_medit;

namespace {

TetMesh labelled_mesh() {
  TetMesh m;
  m.vertices = {{0.1, 0.2, 0.3}, {1.0 / 3.0, 0, 0}, {0, 1e-300, 0}, {0, 0, 1}, {-2.5, 7e10, -1}};
  m.tets = {{0, 1, 2, 3}, {0, 2, 1, 4}};
  m.tet_labels = {3, -7};
  m.vertex_labels = {1, 0, 2, 2, 5};
  m.triangles = {{1, 2, 3}, {0, 3, 2}};
  m.triangle_labels = {10, 11};
  return m;
}

std::string write(const TetMesh& m) {
  std::ostringstream out;
  write_medit(out, m);
  return out.str();
}

std::string error_of(const std::string& bytes) {
  try {
    read_medit(bytes, "m.mesh");
  } catch (const FormatError& e) {
    return e.what();
  }
  return "(no error)";
}

const char* kHeader = "MeshVersionFormatted 2\nDimension 3\n";

}  // namespace

TEST_CASE("medit: round trip keeps vertices, tets, triangles and refs exactly") {
  const TetMesh m = labelled_mesh();
  const std::string text = write(m);
  CHECK(text.rfind("MeshVersionFormatted 2\n\nDimension 3\n\nVertices\n5\n0.10000000000000001 0.20000000000000001 "
                   "0.29999999999999999 1\n",
                   0) == 0);
  CHECK(text.find("\nTriangles\n2\n2 3 4 10\n1 4 3 11\n") != std::string::npos);
  CHECK(text.find("\nTetrahedra\n2\n1 2 3 4 3\n1 3 2 5 -7\n") != std::string::npos);
  CHECK(text.size() >= 5);
  CHECK(text.substr(text.size() - 5) == "\nEnd\n");
  const TetMesh back = read_medit(text, "m.mesh");
  CHECK(back.vertices == m.vertices);
  CHECK(back.tets == m.tets);
  CHECK(back.tet_labels == m.tet_labels);
  CHECK(back.vertex_labels == m.vertex_labels);
  CHECK(back.triangles == m.triangles);
  CHECK(back.triangle_labels == m.triangle_labels);
}

TEST_CASE("medit: a mesh without labels writes refs 0 and reads back without labels") {
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.tets = {{0, 1, 2, 3}};
  const std::string text = write(m);
  CHECK(text ==
        "MeshVersionFormatted 2\n\nDimension 3\n\nVertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n\n"
        "Tetrahedra\n1\n1 2 3 4 0\n\nEnd\n");
  const TetMesh back = read_medit(text, "m.mesh");
  CHECK(back.vertices == m.vertices);
  CHECK(back.tets == m.tets);
  CHECK(back.tet_labels.empty());
  CHECK(back.vertex_labels.empty());
  CHECK(back.triangles.empty());
}

TEST_CASE("medit: version 1 with comments, free layout, lower-case keywords and skipped sections") {
  const std::string text =
      "# written by hand\n"
      "MeshVersionFormatted 1 Dimension\n3\n"
      "vertices 5   # five\n"
      "0 0 0 1  1 0 0 1\n0 1 0 2\n0 0 1 2 0.25 0.25 -1 0\n"
      "Edges 2\n1 2 0\n2 3 0\n"
      "Corners 1 1\n"
      "Ridges 2 1 2\n"
      "RequiredVertices 2\n1\n4\n"
      "Normals 1\n0 0 1\n"
      "NormalAtVertices 1\n1 1\n"
      "Tangents 1 1 0 0\n"
      "Quadrilaterals 1\n1 2 3 4 7\n"
      "HEXAHEDRA 1\n1 2 3 4 5 1 2 3 9\n"
      "Prisms 1\n1 2 3 4 5 1 0\n"
      "triangles 1\n1 2 3 8\n"
      "Tetrahedra 2\n1 2 3 4 6\n"
      "1 3 2 5 6\n"
      "End\n"
      "anything after End is ignored\n";
  const TetMesh m = read_medit(text, "m.mesh");
  REQUIRE(m.vertices.size() == 5);
  CHECK(m.vertices[4] == Eigen::Vector3d(0.25, 0.25, -1));
  CHECK(m.vertex_labels == std::vector<int>{1, 1, 2, 2, 0});
  CHECK(m.tets == std::vector<std::array<int, 4>>{{0, 1, 2, 3}, {0, 2, 1, 4}});
  CHECK(m.tet_labels == std::vector<int>{6, 6});
  CHECK(m.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}});
  CHECK(m.triangle_labels == std::vector<int>{8});
  // Without End the file ends the mesh.
  const TetMesh no_end = read_medit(std::string(kHeader) + "Vertices 1\n1.5 2 3 0\n", "m.mesh");
  CHECK(no_end.vertices == std::vector<Eigen::Vector3d>{{1.5, 2, 3}});
}

TEST_CASE("medit: malformed files give FormatError with name and line") {
  CHECK(error_of("") == "m.mesh: file is empty");
  CHECK(error_of("MeshVersionFormatted 2\nDimension 2\n") ==
        "m.mesh:2: Dimension 2 is not supported (isotet reads 3D meshes)");
  CHECK(error_of("MeshVersionFormatted 3\n") == "m.mesh:1: MeshVersionFormatted 3 is not supported (1 or 2)");
  CHECK(error_of("Dimension 3\n") == "m.mesh:1: expected 'MeshVersionFormatted 1|2' before 'Dimension'");
  CHECK(error_of("MeshVersionFormatted 2\nVertices 0\n") == "m.mesh:2: expected 'Dimension 3' before 'Vertices'");
  CHECK(error_of(std::string(kHeader) + "End\n") == "m.mesh: the file has no Vertices section");
  // Truncated, and counts that disagree with the data.
  CHECK(error_of(std::string(kHeader) + "Vertices 2\n0 0 0 0\n1 0 0\n") ==
        "m.mesh:6: the file ends where a vertex reference was expected");
  CHECK(error_of(std::string(kHeader) + "Vertices 2\n0 0 0 0\n1 0 0 0\nTetrahedra 1\n1 2 1\n") ==
        "m.mesh:6: Tetrahedra declares 1 entries but only 7 bytes follow");
  CHECK(error_of(std::string(kHeader) + "Vertices 4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\nTetrahedra 2\n1 2 3 4 0\nEnd\n"
                                        "                              \n") ==
        "m.mesh:10: expected a vertex index (an integer), found 'End'");
  CHECK(error_of(std::string(kHeader) + "Vertices 4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\nEdges 3\n1 2 0\n     \n") ==
        "m.mesh:8: Edges declares 3 entries but only 13 bytes follow");
  // Index out of range: the line of the offending tet.
  CHECK(error_of(std::string(kHeader) + "Vertices 4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\nTetrahedra 2\n1 2 3 4 0\n"
                                        "1 2 3 5 0\nEnd\n") ==
        "m.mesh:10: tetrahedron 2 refers to vertex 5, outside 1..4");
  CHECK(
      error_of(std::string(kHeader) + "Vertices 4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\nTriangles 1\n0 1 2 0\nEnd\n") ==
      "m.mesh:9: triangle 1 refers to vertex 0 (indices start at 1)");
  // Unknown keyword, non-numbers, NaN.
  CHECK(error_of(std::string(kHeader) + "Vertices 1\n0 0 0 0\nPolyhedra 1\n") ==
        "m.mesh:5: unknown keyword 'Polyhedra'");
  CHECK(error_of(std::string(kHeader) + "Vertices 1\n0 zero 0 0\n") ==
        "m.mesh:4: expected a coordinate (a number), found 'zero'");
  CHECK(error_of(std::string(kHeader) + "Vertices 1\n0 nan 0 0\n") ==
        "m.mesh:4: a coordinate is nan (NaN or infinite)");
  CHECK(error_of(std::string(kHeader) + "Vertices -1\n") == "m.mesh:3: Vertices count -1 is negative");
}

TEST_CASE("medit: a header declaring 10^12 vertices is refused before allocating") {
  const auto start = std::chrono::steady_clock::now();
  CHECK(error_of(std::string(kHeader) + "Vertices 1000000000000\n0 0 0 0\n") ==
        "m.mesh:3: Vertices declares 1000000000000 entries but only 9 bytes follow");
  CHECK(error_of(std::string(kHeader) + "Vertices 1\n0 0 0 0\nTetrahedra 1000000000000\n") ==
        "m.mesh:5: Tetrahedra declares 1000000000000 entries but only 1 bytes follow");
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 0.5);
}

TEST_CASE("medit: random corruption gives FormatError or a valid mesh, never a crash") {
  const std::string original = write(labelled_mesh());
  isotet::test::Corruptor corrupt(777);
  isotet::test::ReadOutcomes outcomes;
  for (int trial = 0; trial < 500; ++trial) {
    std::string bytes = original;
    const int edits = 1 + int(corrupt.next(3));
    for (int e = 0; e < edits; ++e) corrupt.edit(bytes);
    outcomes.run([&] { read_medit(bytes, "m.mesh").validate("m.mesh"); });
  }
  const auto [read, refused, other] = outcomes;
  CHECK(other == 0);
  CHECK(refused > 0);
  CHECK(read + refused == 500);
}
