#include "formats/vtk.h"

#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>

#include "lib/core/error.h"
#include "tests/test_support.h"

using isotet::FormatError;
using isotet::TetMesh;
using isotet::TriMesh;
using isotet::formats::read_vtk_surface;
using isotet::formats::read_vtk_tet_mesh;
using isotet::formats::write_vtk_surface;
using isotet::formats::write_vtk_tet_mesh;

namespace {

// Two positive tets sharing face (0,1,2), with labels and fields whose values need all 17 digits.
TetMesh labelled_mesh() {
  TetMesh m;
  m.vertices = {{0.1, 0.2, 0.3}, {1.0 / 3.0, 0, 0}, {0, 1e-300, 0}, {0, 0, 1}, {-2.5, 7e10, -1}};
  m.tets = {{0, 1, 2, 3}, {0, 2, 1, 4}};
  m.tet_labels = {3, -7};
  m.vertex_labels = {1, 0, 2, 2, 5};
  m.cell_data = {{"quality", {0.5, 2.0 / 3.0}}, {"min dihedral", {12.25, 0.1}}};
  m.point_data = {{"distance", {0, -0.125, 1.0 / 7.0, 3, 4}}};
  return m;
}

std::string write(const TetMesh& m, bool binary) {
  std::ostringstream out;
  write_vtk_tet_mesh(out, m, binary);
  return out.str();
}

void check_equal(const TetMesh& a, const TetMesh& b) {
  REQUIRE(a.vertices.size() == b.vertices.size());
  for (std::size_t v = 0; v < a.vertices.size(); ++v) CHECK(a.vertices[v] == b.vertices[v]);
  CHECK(a.tets == b.tets);
  CHECK(a.tet_labels == b.tet_labels);
  CHECK(a.vertex_labels == b.vertex_labels);
  CHECK(a.triangles == b.triangles);
  CHECK(a.triangle_labels == b.triangle_labels);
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

// Big-endian encoders for hand-made binary files.
void be32(std::string& s, std::int32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) s += char((std::uint32_t(v) >> shift) & 0xff);
}
void be64(std::string& s, std::int64_t v) {
  for (int shift = 56; shift >= 0; shift -= 8) s += char((std::uint64_t(v) >> shift) & 0xff);
}
void be_double(std::string& s, double d) {
  std::int64_t bits;
  std::memcpy(&bits, &d, 8);
  be64(s, bits);
}
void be_float(std::string& s, float f) {
  std::int32_t bits;
  std::memcpy(&bits, &f, 4);
  be32(s, bits);
}

const char* kUnitTetHeader =
    "# vtk DataFile Version 3.0\n"
    "unit tet\n"
    "ASCII\n"
    "DATASET UNSTRUCTURED_GRID\n"
    "POINTS 4 float\n"
    "0 0 0  1 0 0  0 1 0  0 0 1\n";

std::string error_of(const std::string& bytes) {
  try {
    read_vtk_tet_mesh(bytes, "m.vtk");
  } catch (const FormatError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string surface_error_of(const std::string& bytes) {
  try {
    read_vtk_surface(bytes, "s.vtk");
  } catch (const FormatError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("vtk: ASCII round trip keeps vertices, tets, labels and fields exactly") {
  const TetMesh m = labelled_mesh();
  const std::string text = write(m, false);
  CHECK(text.rfind(
            "# vtk DataFile Version 3.0\nisotet tetrahedral mesh\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 5 double\n",
            0) == 0);
  CHECK(text.find("CELLS 2 10\n4 0 1 2 3\n4 0 2 1 4\n") != std::string::npos);
  CHECK(text.find("CELL_TYPES 2\n10 10\n") != std::string::npos);
  CHECK(text.find("CELL_DATA 2\nSCALARS region int 1\nLOOKUP_TABLE default\n3 -7\n") != std::string::npos);
  CHECK(text.find("SCALARS min%20dihedral double 1\n") != std::string::npos);
  CHECK(text.find("POINT_DATA 5\nSCALARS vertex_label int 1\n") != std::string::npos);
  check_equal(read_vtk_tet_mesh(text, "m.vtk"), m);
}

TEST_CASE("vtk: binary round trip keeps vertices, tets, labels and fields exactly") {
  const TetMesh m = labelled_mesh();
  const std::string bytes = write(m, true);
  check_equal(read_vtk_tet_mesh(bytes, "m.vtk"), m);
  // Without labels and fields no CELL_DATA / POINT_DATA section is written.
  TetMesh plain;
  plain.vertices = m.vertices;
  plain.tets = m.tets;
  const std::string plain_bytes = write(plain, true);
  CHECK(plain_bytes.find("CELL_DATA") == std::string::npos);
  CHECK(plain_bytes.find("POINT_DATA") == std::string::npos);
  check_equal(read_vtk_tet_mesh(plain_bytes, "m.vtk"), plain);
}

TEST_CASE("vtk: binary payloads are big-endian") {
  TetMesh m;
  m.vertices = {{1.0, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0}};
  m.tets = {{3, 0, 1, 2}};
  const std::string bytes = write(m, true);
  const std::string points_header = "POINTS 4 double\n";
  const std::size_t at = bytes.find(points_header);
  REQUIRE(at != std::string::npos);
  std::string expected;
  be_double(expected, 1.0);
  CHECK(bytes.substr(at + points_header.size(), 8) == expected);
  const std::string cells_header = "CELLS 1 5\n";
  const std::size_t cells_at = bytes.find(cells_header);
  REQUIRE(cells_at != std::string::npos);
  std::string cell;
  for (int v : {4, 3, 0, 1, 2}) be32(cell, v);
  CHECK(bytes.substr(cells_at + cells_header.size(), 20) == cell);
}

TEST_CASE("vtk: reads the VTK 5.1 OFFSETS/CONNECTIVITY layout in ASCII") {
  const std::string text =
      "# vtk DataFile Version 5.1\n"
      "vtk output\n"
      "ASCII\n"
      "DATASET UNSTRUCTURED_GRID\n"
      "POINTS 5 float\n"
      "0 0 0 1 0 0 0 1 0\n0 0 1 0 0 -1\n"
      "CELLS 3 7\n"
      "OFFSETS vtktypeint64\n"
      "0 4 7\n"
      "CONNECTIVITY vtktypeint64\n"
      "0 1 2 3\n0 1 2\n"
      "CELL_TYPES 2\n"
      "10\n5\n"
      "CELL_DATA 2\n"
      "FIELD FieldData 2\n"
      "region 1 2 int\n"
      "4 9\n"
      "METADATA\n"
      "INFORMATION 0\n"
      "\n"
      "speed 1 2 double\n"
      "0.25 0.5\n";
  const TetMesh m = read_vtk_tet_mesh(text, "m.vtk");
  REQUIRE(m.vertices.size() == 5);
  CHECK(m.vertices[4] == Eigen::Vector3d(0, 0, -1));
  CHECK(m.tets == std::vector<std::array<int, 4>>{{0, 1, 2, 3}});
  CHECK(m.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}});
  CHECK(m.tet_labels == std::vector<int>{4});
  CHECK(m.triangle_labels == std::vector<int>{9});
  REQUIRE(m.cell_data.size() == 1);
  CHECK(m.cell_data[0].name == "speed");
  CHECK(m.cell_data[0].values == std::vector<double>{0.25});
}

TEST_CASE("vtk: reads the VTK 5.1 layout in binary as ParaView writes it") {
  std::string b = "# vtk DataFile Version 5.1\nvtk output\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n";
  for (float f : {0.f, 0.f, 0.f, 2.f, 0.f, 0.f, 0.f, 2.f, 0.f, 0.f, 0.f, 2.f}) be_float(b, f);
  b += "\nCELLS 2 4\nOFFSETS vtktypeint64\n";
  be64(b, 0);
  be64(b, 4);
  b += "\nCONNECTIVITY vtktypeint64\n";
  for (int v : {0, 1, 2, 3}) be64(b, v);
  b += "\nCELL_TYPES 1\n";
  be32(b, 10);
  b += "\nCELL_DATA 1\nSCALARS tet_labels int 1\nLOOKUP_TABLE default\n";
  be32(b, 42);
  b += "\nPOINT_DATA 4\nSCALARS temp double\nLOOKUP_TABLE default\n";
  for (double d : {1.5, -2.0, 0.0, 1e100}) be_double(b, d);
  b += "\n";
  const TetMesh m = read_vtk_tet_mesh(b, "m.vtk");
  REQUIRE(m.vertices.size() == 4);
  CHECK(m.vertices[1] == Eigen::Vector3d(2, 0, 0));
  CHECK(m.tets == std::vector<std::array<int, 4>>{{0, 1, 2, 3}});
  CHECK(m.tet_labels == std::vector<int>{42});
  REQUIRE(m.point_data.size() == 1);
  CHECK(m.point_data[0].name == "temp");
  CHECK(m.point_data[0].values == std::vector<double>{1.5, -2.0, 0.0, 1e100});
}

TEST_CASE("vtk: FIELD arrays with one component are kept, others and other attributes skipped") {
  std::string text = kUnitTetHeader;
  text +=
      "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n"
      "POINT_DATA 4\n"
      "VECTORS velocity float\n1 2 3 4 5 6 7 8 9 10 11 12\n"
      "FIELD FieldData 3\n"
      "rgb 3 4 unsigned_char\n1 2 3 4 5 6 7 8 9 10 11 12\n"
      "short_array 1 2 int\n1 2\n"
      "weight 1 4 float\n0.5 1.5 2.5 3.5\n"
      "NORMALS n double\n0 0 1 0 0 1 0 0 1 0 0 1\n"
      "SCALARS vertex_label int\nLOOKUP_TABLE default\n7 8 9 10\n"
      "SCALARS color float 3\nLOOKUP_TABLE default\n1 2 3 4 5 6 7 8 9 10 11 12\n"
      "SCALARS last double 1\nLOOKUP_TABLE my_table\n-1 -2 -3 -4\n"
      "LOOKUP_TABLE my_table 2\n0 0 0 1 1 1 1 1\n";
  const TetMesh m = read_vtk_tet_mesh(text, "m.vtk");
  CHECK(m.vertex_labels == std::vector<int>{7, 8, 9, 10});
  REQUIRE(m.point_data.size() == 2);
  CHECK(m.point_data[0].name == "weight");
  CHECK(m.point_data[0].values == std::vector<double>{0.5, 1.5, 2.5, 3.5});
  CHECK(m.point_data[1].name == "last");
  CHECK(m.point_data[1].values == std::vector<double>{-1, -2, -3, -4});
  CHECK(m.cell_data.empty());
}

TEST_CASE("vtk: dataset-level FIELD data and METADATA are read past") {
  const std::string text =
      "# vtk DataFile Version 4.2\nwith time\nASCII\nDATASET UNSTRUCTURED_GRID\n"
      "FIELD FieldData 1\nTIME 1 1 double\n3.5\n"
      "POINTS 4 double\n0 0 0 1 0 0 0 1 0 0 0 1\n"
      "METADATA\nINFORMATION 1\nNAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA 2 0 1.73205\n\n"
      "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n";
  const TetMesh m = read_vtk_tet_mesh(text, "m.vtk");
  CHECK(m.vertices.size() == 4);
  CHECK(m.tets.size() == 1);
}

TEST_CASE("vtk: POLYDATA polygons are fan-triangulated, strips split") {
  const std::string text =
      "# vtk DataFile Version 3.0\nsquare\nASCII\nDATASET POLYDATA\n"
      "POINTS 6 double\n0 0 0 1 0 0 1 1 0 0 1 0 2 0 0 2 1 0\n"
      "VERTICES 1 2\n1 0\n"
      "LINES 1 3\n2 0 1\n"
      "POLYGONS 2 9\n4 0 1 2 3\n3 1 4 5\n"
      "TRIANGLE_STRIPS 1 5\n4 0 1 3 2\n"
      "CELL_DATA 5\nSCALARS id int 1\nLOOKUP_TABLE default\n1 2 3 4 5\n";
  const TriMesh s = read_vtk_surface(text, "s.vtk");
  CHECK(s.vertices.size() == 6);
  CHECK(s.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {0, 1, 3}, {3, 1, 2}});
  // A surface is not a tet mesh.
  CHECK(error_of(text) == "m.vtk: is POLYDATA (a surface), not an UNSTRUCTURED_GRID of tetrahedra");
}

TEST_CASE("vtk: surface round trip in ASCII and binary, and an UNSTRUCTURED_GRID of triangles") {
  TriMesh s;
  s.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.1, 0.2, 1.0 / 3.0}};
  s.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  for (bool binary : {false, true}) {
    std::ostringstream out;
    write_vtk_surface(out, s, binary);
    const TriMesh back = read_vtk_surface(out.str(), "s.vtk");
    CHECK(back.vertices == s.vertices);
    CHECK(back.triangles == s.triangles);
  }
  const std::string grid =
      "# vtk DataFile Version 3.0\ntris\nASCII\nDATASET UNSTRUCTURED_GRID\n"
      "POINTS 4 float\n0 0 0 1 0 0 0 1 0 1 1 0\n"
      "CELLS 3 10\n3 0 1 2\n3 1 3 2\n1 3\nCELL_TYPES 3\n5 5 1\n";
  const TriMesh t = read_vtk_surface(grid, "s.vtk");
  CHECK(t.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}, {1, 3, 2}});
  // Cells of 4, 3 and 5 points (15 = 5 x 3 values, the size a tet grid would have).
  const std::string polygons =
      "# vtk DataFile Version 3.0\npolys\nASCII\nDATASET UNSTRUCTURED_GRID\n"
      "POINTS 5 float\n0 0 0 1 0 0 1 1 0 0 1 0 2 0 0\n"
      "CELLS 3 15\n4 0 1 2 3\n3 1 4 2\n5 0 1 4 2 3\nCELL_TYPES 3\n7 5 7\n";
  CHECK(read_vtk_surface(polygons, "s.vtk").triangles ==
        std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}, {1, 4, 2}, {0, 1, 4}, {0, 4, 2}, {0, 2, 3}});
  std::string hexes = grid;
  hexes.replace(hexes.find("5 5 1"), 5, "5 12 1");
  CHECK(surface_error_of(hexes) ==
        "s.vtk:12: cell 1 is a hexahedron (VTK cell type 12) with 3 points; a surface needs triangles (5) or polygons "
        "(7)");
}

TEST_CASE("vtk: a cell that is neither a tet nor a triangle is refused, naming cell and type") {
  std::string text = kUnitTetHeader;
  text += "CELLS 2 9\n4 0 1 2 3\n3 0 1 2\nCELL_TYPES 2\n10\n9\n";
  CHECK(error_of(text) ==
        "m.vtk:12: cell 1 is a quad (VTK cell type 9); only tetrahedra (10) and triangles (5) are read");
  std::string wrong_size = kUnitTetHeader;
  wrong_size += "CELLS 1 4\n3 0 1 2\nCELL_TYPES 1\n10\n";
  CHECK(error_of(wrong_size) == "m.vtk:8: cell 0 is a tetrahedron with 3 points");
}

TEST_CASE("vtk: malformed ASCII files give FormatError with name and line") {
  const std::string ok_cells = "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n";
  CHECK(error_of("") == "m.vtk: file is empty");
  CHECK(error_of("hello\n") == "m.vtk:1: not a VTK legacy file (the first line must be '# vtk DataFile Version x.y')");
  CHECK(error_of("# vtk DataFile Version 3.0\nt\nTEXT\n") == "m.vtk:3: expected ASCII or BINARY, found 'TEXT'");
  CHECK(error_of("# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\n") ==
        "m.vtk:4: dataset type STRUCTURED_POINTS is not supported (expected UNSTRUCTURED_GRID or POLYDATA)");
  // Truncated: the file ends inside POINTS.
  CHECK(
      error_of("# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1\n") ==
      "m.vtk:5: POINTS declares 12 values but only 16 bytes follow");
  CHECK(error_of("# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 2 float\n0 0 0 1 0 0\n"
                 "0 1 0 0 0 1\n" +
                 ok_cells) == "m.vtk:7: unknown keyword '0' in a UNSTRUCTURED_GRID file");
  CHECK(error_of("# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 "
                 "0    \n") == "m.vtk:7: POINTS: the file ends after 11 of 12 values");
  // Counts that disagree with the data.
  CHECK(error_of(std::string(kUnitTetHeader) + "CELLS 1 6\n4 0 1 2 3\n") ==
        "m.vtk:7: CELLS declares 6 values but only 10 bytes follow");
  CHECK(error_of(std::string(kUnitTetHeader) + "CELLS 1 6\n4 0 1 2 3 4\nCELL_TYPES 1\n10\n") ==
        "m.vtk:7: CELLS: size 6 disagrees with the 1 cells, which use 5 values");
  CHECK(error_of(std::string(kUnitTetHeader) + "CELLS 2 8\n4 0 1 2 3\n5 0 1\nCELL_TYPES 2\n10 10\n") ==
        "m.vtk:9: CELLS: cell 1 declares 5 points, more than the 2 values left of the declared size 8");
  CHECK(error_of(std::string(kUnitTetHeader) + "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 2\n10 10\n") ==
        "m.vtk:9: CELL_TYPES has 2 entries for 1 cells");
  CHECK(error_of(std::string(kUnitTetHeader) + "CELLS 1 5\n4 0 1 2 3\n") == "m.vtk:7: CELLS without CELL_TYPES");
  CHECK(
      error_of(std::string(kUnitTetHeader) + ok_cells + "CELL_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n1 2\n") ==
      "m.vtk:11: CELL_DATA 2 disagrees with the 1 cells");
  CHECK(error_of(std::string(kUnitTetHeader) + ok_cells + "POINT_DATA 3\n") ==
        "m.vtk:11: POINT_DATA 3 disagrees with the 4 points");
  CHECK(error_of(std::string(kUnitTetHeader)) == "m.vtk: the file has no CELLS section");
  // Index out of range, on the line of the bad index.
  CHECK(error_of(std::string(kUnitTetHeader) + "CELLS 2 10\n4 0 1 2 3\n4 0 1\n 2 4\nCELL_TYPES 2\n10 10\n") ==
        "m.vtk:10: CELLS: cell 1 refers to point 4, outside 0..4-1");
  CHECK(error_of(std::string(kUnitTetHeader) + "CELLS 1 5\n4 0 -1 2 3\nCELL_TYPES 1\n10\n") ==
        "m.vtk:8: CELLS: cell 0 refers to point -1, outside 0..4-1");
  // Unknown type and keyword, non-numbers, NaN.
  CHECK(error_of("# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 quaternion\n") ==
        "m.vtk:5: unknown POINTS data type 'quaternion'");
  CHECK(error_of(std::string(kUnitTetHeader) + ok_cells + "CELL_DATA 1\nSCALARS q complex\n") ==
        "m.vtk:12: unknown SCALARS data type 'complex'");
  CHECK(error_of(std::string(kUnitTetHeader) + "POLYGONS 1 4\n3 0 1 2\n") ==
        "m.vtk:7: unknown keyword 'POLYGONS' in a UNSTRUCTURED_GRID file");
  CHECK(error_of(std::string(kUnitTetHeader) + "CELLS 1 5\n4 0 1 x 3\n") ==
        "m.vtk:8: CELLS: expected an integer (int), found 'x'");
  CHECK(error_of("# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 double\n0 nan 0\n" +
                 ok_cells) == "m.vtk:6: point 0 has a NaN or infinite coordinate");
  CHECK(error_of(std::string(kUnitTetHeader) + ok_cells +
                 "CELL_DATA 1\nSCALARS region double\nLOOKUP_TABLE default\n1.5\n") ==
        "m.vtk:14: 'region' value 1.500000 of item 0 is not an integer label");
  CHECK(error_of(std::string(kUnitTetHeader) +
                 "CELLS 3 7\nOFFSETS vtktypeint64\n0 4 3\nCONNECTIVITY vtktypeint64\n0 1 2 3 0 1 2\n") ==
        "m.vtk:9: CELLS: offset 2 (3) is outside 4..7");
}

TEST_CASE("vtk: huge declared counts are refused before allocating") {
  const auto start = std::chrono::steady_clock::now();
  CHECK(error_of("# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 1000000000000 double\n") ==
        "m.vtk:5: POINTS 1000000000000 is more than 32-bit indices allow");
  CHECK(error_of("# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 1000000000 double\nabc") ==
        "m.vtk:5: POINTS declares 3000000000 values but only 3 bytes follow");
  CHECK(error_of("# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 float\n0 0 0\n"
                 "CELLS 1 1000000000000\n") == "m.vtk:7: CELLS declares 1000000000000 values but only 0 bytes follow");
  CHECK(error_of(std::string(kUnitTetHeader) + "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\nCELL_DATA 1\n"
                                               "FIELD f 1\nbig 1000000 1000000000 double\n") ==
        "m.vtk:13: field array big declares 1000000000000000 values but only 0 bytes follow");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(seconds < 0.5);
}

TEST_CASE("vtk: malformed binary files give FormatError") {
  std::string b = "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n";
  for (double d : {0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.}) be_double(b, d);
  b += "\nCELLS 1 5\n";
  std::string truncated = b;
  for (int v : {4, 0, 1}) be32(truncated, v);
  CHECK(error_of(truncated) == "m.vtk:7: CELLS declares 5 values but only 12 bytes follow");
  std::string out_of_range = b;
  for (int v : {4, 0, 1, 2, 7}) be32(out_of_range, v);
  out_of_range += "\nCELL_TYPES 1\n";
  be32(out_of_range, 10);
  CHECK(error_of(out_of_range) == "m.vtk: CELLS: cell 0 refers to point 7, outside 0..4-1");
  std::string bad_type = b;
  for (int v : {4, 0, 1, 2, 3}) be32(bad_type, v);
  bad_type += "\nCELL_TYPES 1\n";
  be32(bad_type, 42);
  CHECK(error_of(bad_type) ==
        "m.vtk: cell 0 is a polyhedron (VTK cell type 42); only tetrahedra (10) and triangles (5) are read");
  std::string bad_count = b;
  for (int v : {9, 0, 1, 2, 3}) be32(bad_count, v);
  CHECK(error_of(bad_count) ==
        "m.vtk: CELLS: cell 0 declares 9 points, more than the 4 values left of the declared size 5");
  std::string nan = "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 double\n";
  for (double d : {0.0, std::numeric_limits<double>::infinity(), 0.0}) be_double(nan, d);
  CHECK(error_of(nan) == "m.vtk: point 0 has a NaN or infinite coordinate");
  // Binary data must start right after the header line's newline.
  CHECK(error_of("# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 double extra\n") ==
        "m.vtk:5: unexpected 'extra' at the end of the line");
}

TEST_CASE("vtk: a 60k-tet binary file round-trips and every truncation is refused") {
  // A 20^3 block of cubes, 6 tets each (Kuhn subdivision), all positively oriented.
  TetMesh m;
  const int n = 20;
  auto id = [&](int i, int j, int k) { return (k * (n + 1) + j) * (n + 1) + i; };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.vertices.emplace_back(i * 0.1, j * 0.1, k * 0.1);
  const int paths[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& p : paths) {
          int c[3] = {i, j, k};
          std::array<int, 4> t{};
          t[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[p[s]];
            t[s + 1] = id(c[0], c[1], c[2]);
          }
          if (isotet::six_signed_volume(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], m.vertices[t[3]]) < 0)
            std::swap(t[2], t[3]);
          m.tets.push_back(t);
          m.tet_labels.push_back(int(m.tets.size() % 5));
        }
  const std::string bytes = write(m, true);
  check_equal(read_vtk_tet_mesh(bytes, "m.vtk"), m);
  // Cutting the file anywhere inside a payload must give a FormatError, never a crash.
  for (std::size_t cut : {bytes.size() - 2, bytes.size() / 2, bytes.size() / 3, std::size_t(200)})
    CHECK_THROWS_AS(read_vtk_tet_mesh(bytes.substr(0, cut), "m.vtk"), FormatError);
}

TEST_CASE("vtk: random corruption gives FormatError or a valid mesh, never a crash") {
  TetMesh m = labelled_mesh();
  m.triangles.clear();
  isotet::test::Corruptor corrupt(12345, "0123456789 -\n");
  isotet::test::ReadOutcomes outcomes;
  for (bool binary : {false, true}) {
    const std::string original = write(m, binary);
    for (int trial = 0; trial < 400; ++trial) {
      std::string bytes = original;
      const int edits = 1 + int(corrupt.next(3));
      for (int e = 0; e < edits; ++e) corrupt.edit(bytes);
      outcomes.run([&] { read_vtk_tet_mesh(bytes, "m.vtk").validate("m.vtk"); });
    }
  }
  const auto [read, refused, other] = outcomes;
  CHECK(other == 0);
  CHECK(refused > 0);
  CHECK(read + refused == 800);
}

TEST_CASE("vtk: polylines are written as VERTICES and LINES, closed ones repeating their first point") {
  using V = Eigen::Vector3d;
  std::ostringstream out;
  isotet::formats::write_vtk_polylines(out, {{V(0, 0, 0), V(1, 0, 0), V(1, 1, 0)}, {V(0, 0, 2), V(1, 0, 2), V(0, 1, 2)}},
                                       {false, true}, {V(0, 0, 0), V(1, 1, 0)});
  const std::string expected =
      "# vtk DataFile Version 3.0\nisotet feature curves\nASCII\nDATASET POLYDATA\nPOINTS 8 double\n";
  REQUIRE(out.str().substr(0, expected.size()) == expected);
  const std::string body = out.str().substr(out.str().find("VERTICES"));
  CHECK(body == "VERTICES 2 4\n1 6\n1 7\nLINES 2 9\n3 0 1 2\n4 3 4 5 3\nCELL_DATA 4\nSCALARS kind int 1\n"
                "LOOKUP_TABLE default\n2 2 0 1\n");
  // The file reads back as a surface-less POLYDATA (the reader skips VERTICES and LINES).
  CHECK(isotet::formats::read_vtk_surface(out.str(), "curves.vtk").triangles.empty());
  std::ostringstream bad;
  CHECK_THROWS_AS(isotet::formats::write_vtk_polylines(bad, {{V(0, 0, 0)}}, {false}, {}), isotet::InputError);
  CHECK_THROWS_AS(isotet::formats::write_vtk_polylines(bad, {{V(0, 0, 0), V(1, 0, 0)}}, {}, {}), isotet::InputError);
}
