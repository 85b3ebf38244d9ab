#include "formats/surface_openmesh.h"

#include <doctest/doctest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>

#include "formats/input_file.h"
#include "lib/core/error.h"

#include "tests/test_support.h"

using isotet::TriMesh;
using isotet::formats::InputFile;
using isotet::formats::read_openmesh_surface;
using isotet::formats::write_openmesh_surface;

namespace {

namespace fs = std::filesystem;
using isotet::test::file_bytes;

// NAME in a scratch folder per process (tests/test_support.h), removed at exit.
fs::path scratch(const std::string& name) {
  static const isotet::test::TempDir dir("surface-openmesh-test");
  return fs::path(dir.path) / name;
}

InputFile from_bytes(const std::string& bytes, const std::string& name = "test.data") {
  return InputFile{name, name, bytes};
}

// Two tetrahedra's surfaces sharing one edge (0-1): a non-manifold edge with four triangles,
// which a half-edge mesh would refuse; coordinates that are not exact in float.
TriMesh two_tets_sharing_an_edge() {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0.1, 1.0 / 3.0, 0}, {0.2, 0.3, 0.7}, {0.4, -1.0 / 3.0, 0.1}, {0.5, -0.2, -0.9}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2},   // tet 0,1,2,3
                 {0, 1, 4}, {0, 5, 1}, {1, 5, 4}, {0, 4, 5}};  // tet 0,1,4,5
  return m;
}

TriMesh round_trip(const TriMesh& m, const std::string& ext) {
  const fs::path path = scratch("round_trip." + ext);
  write_openmesh_surface(path.string(), m, ext);
  const InputFile input = isotet::formats::read_input(path.string());
  return read_openmesh_surface(input, ext);
}

void check_same_vertices(const TriMesh& a, const TriMesh& b, double tolerance) {
  REQUIRE(a.vertices.size() == b.vertices.size());
  for (std::size_t v = 0; v < a.vertices.size(); ++v) CHECK((a.vertices[v] - b.vertices[v]).norm() <= tolerance);
}

// Corner coordinates of every triangle, in order (for STL, which has no shared vertices).
std::vector<std::array<Eigen::Vector3d, 3>> triangle_corners(const TriMesh& m) {
  std::vector<std::array<Eigen::Vector3d, 3>> out;
  for (const auto& t : m.triangles) out.push_back({m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]});
  return out;
}

const char* kQuadPly =
    "ply\nformat ascii 1.0\ncomment a unit square as one quad\nelement vertex 4\n"
    "property float x\nproperty float y\nproperty float z\nelement face 1\n"
    "property list uchar int vertex_indices\nend_header\n"
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";

}  // namespace

TEST_CASE("surface_openmesh: binary PLY round trip keeps positions (float) and the triangle list") {
  const TriMesh m = two_tets_sharing_an_edge();
  const TriMesh back = round_trip(m, "ply");
  check_same_vertices(m, back, 1e-7);
  CHECK(back.triangles == m.triangles);
  CHECK(file_bytes(scratch("round_trip.ply")).compare(0, 35, "ply\nformat binary_little_endian 1.0") == 0);
}

TEST_CASE("surface_openmesh: OBJ and OFF round trips keep positions (float on reading) and triangles") {
  const TriMesh m = two_tets_sharing_an_edge();
  for (const std::string ext : {"obj", "off"}) {
    CAPTURE(ext);
    const TriMesh back = round_trip(m, ext);
    check_same_vertices(m, back, 1e-7);
    CHECK(back.triangles == m.triangles);
    // The file itself carries the doubles exactly (17 significant digits).
    CHECK(file_bytes(scratch("round_trip." + ext)).find("0.33333333333333331") != std::string::npos);
  }
}

TEST_CASE("surface_openmesh: binary STL round trip keeps every triangle's corners (float)") {
  const TriMesh m = two_tets_sharing_an_edge();
  const TriMesh back = round_trip(m, "stl");
  CHECK(file_bytes(scratch("round_trip.stl")).size() == 84 + 50 * m.triangles.size());
  const auto expected = triangle_corners(m), got = triangle_corners(back);
  REQUIRE(got.size() == expected.size());
  for (std::size_t t = 0; t < got.size(); ++t)
    for (int c = 0; c < 3; ++c) CHECK((got[t][c] - expected[t][c]).norm() <= 1e-7);
  // Corners at the same position are welded by the reader: six distinct positions.
  CHECK(back.vertices.size() == 6);
}

TEST_CASE("surface_openmesh: ASCII STL input is read") {
  const std::string stl =
      "solid one\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n"
      "  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n   vertex 1 0 0\n   vertex 1 1 0\n"
      "   vertex 0 1 0\n  endloop\n endfacet\nendsolid one\n";
  const TriMesh m = read_openmesh_surface(from_bytes(stl, "two.stl"), "stl");
  CHECK(m.triangles.size() == 2);
  CHECK(m.vertices.size() == 4);
}

TEST_CASE("surface_openmesh: ASCII PLY quad is fan-triangulated") {
  const TriMesh m = read_openmesh_surface(from_bytes(kQuadPly, "quad.ply"), "ply");
  REQUIRE(m.vertices.size() == 4);
  CHECK(m.vertices[2] == Eigen::Vector3d(1, 1, 0));
  CHECK(m.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}});
}

TEST_CASE("surface_openmesh: OBJ and OFF quads and a pentagon are fan-triangulated") {
  const std::string obj = "# square and pentagon\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 2 0\nf 1 2 3 4\nf 1/1 2/2 3/3 5/4 4/5\n";
  const TriMesh a = read_openmesh_surface(from_bytes(obj, "quad.obj"), "obj");
  CHECK(a.vertices.size() == 5);
  CHECK(a.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}, {0, 1, 2}, {0, 2, 4}, {0, 4, 3}});
  const std::string off = "OFF\n# a square\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
  const TriMesh b = read_openmesh_surface(from_bytes(off, "quad.off"), "off");
  CHECK(b.vertices.size() == 4);
  CHECK(b.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}});
}

TEST_CASE("surface_openmesh: big-endian binary PLY is read") {
  auto be32 = [](std::uint32_t v) {
    std::string s(4, '\0');
    for (int i = 0; i < 4; ++i) s[i] = char((v >> (24 - 8 * i)) & 0xff);
    return s;
  };
  auto bef = [&](float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    return be32(u);
  };
  std::string ply =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const float xyz[9] = {0, 0, 0, 2, 0, 0, 0, 3, 0.5f};
  for (float f : xyz) ply += bef(f);
  ply += '\3' + be32(0) + be32(1) + be32(2);
  const TriMesh m = read_openmesh_surface(from_bytes(ply, "be.ply"), "ply");
  REQUIRE(m.vertices.size() == 3);
  CHECK(m.vertices[2] == Eigen::Vector3d(0, 3, 0.5));
  CHECK(m.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}});
}

TEST_CASE("surface_openmesh: stdin input (path '-') reads binary PLY from memory") {
  const TriMesh m = two_tets_sharing_an_edge();
  round_trip(m, "ply");
  const InputFile input{"-", "<stdin>", file_bytes(scratch("round_trip.ply"))};
  const TriMesh back = read_openmesh_surface(input, "ply");
  check_same_vertices(m, back, 1e-7);
  CHECK(back.triangles == m.triangles);
}

TEST_CASE("surface_openmesh: writing to a path whose folder is missing throws IoError and leaves nothing") {
  const fs::path path = scratch("no-such-folder") / "x.ply";
  CHECK_THROWS_AS(write_openmesh_surface(path.string(), two_tets_sharing_an_edge(), "ply"), isotet::IoError);
  CHECK_FALSE(fs::exists(path));
}

TEST_CASE("surface_openmesh: truncated binary PLY is refused with a FormatError naming the file") {
  round_trip(two_tets_sharing_an_edge(), "ply");
  const std::string whole = file_bytes(scratch("round_trip.ply"));
  for (std::size_t cut : {std::size_t(1), std::size_t(13), whole.size() / 2}) {
    CAPTURE(cut);
    const std::string bytes = whole.substr(0, whole.size() - cut);
    try {
      read_openmesh_surface(from_bytes(bytes, "cut.ply"), "ply");
      FAIL("truncated PLY was accepted");
    } catch (const isotet::FormatError& e) {
      CHECK(std::string(e.what()).rfind("cut.ply: cannot read as PLY (malformed or truncated)", 0) == 0);
    }
  }
}

TEST_CASE("surface_openmesh: truncated ASCII PLY and OFF are refused") {
  const std::string ply = kQuadPly;
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes(ply.substr(0, ply.size() - 4), "cut.ply"), "ply"),
                  isotet::FormatError);
  const std::string off = "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes(off.substr(0, off.size() - 10), "cut.off"), "off"),
                  isotet::FormatError);
}

TEST_CASE("surface_openmesh: garbage and empty inputs are refused") {
  const std::string garbage = "\x01\x02garbage that is not a mesh \xff\xfe\n";
  for (const std::string ext : {"ply", "off", "stl"}) {
    CAPTURE(ext);
    CHECK_THROWS_AS(read_openmesh_surface(from_bytes(garbage, "junk." + ext), ext), isotet::FormatError);
    CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes("", "empty." + ext), ext),
                         ("empty." + ext + ": file is empty").c_str(), isotet::FormatError);
  }
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes(garbage, "junk.obj"), "obj"), isotet::FormatError);
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes("ply\nformat ascii 1.0\nelement vertex 3\n", "nohdr.ply"), "ply"),
                  isotet::FormatError);
}

TEST_CASE("surface_openmesh: a PLY header declaring 10^12 vertices is refused at once") {
  const std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n" + std::string(64, '\0');
  const auto start = std::chrono::steady_clock::now();
  try {
    read_openmesh_surface(from_bytes(ply, "huge.ply"), "ply");
    FAIL("huge PLY was accepted");
  } catch (const isotet::FormatError& e) {
    CHECK(std::string(e.what()).find("huge.ply: cannot read as PLY (malformed or truncated): the header declares "
                                     "1000000000000 vertex elements") == 0);
  }
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(1));
  std::string ascii = ply;
  ascii.replace(ascii.find("binary_little_endian"), 20, "ascii");
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes(ascii, "huge.ply"), "ply"), isotet::FormatError);
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes("OFF\n1000000000000 1 0\n0 0 0\n", "huge.off"), "off"),
                  isotet::FormatError);
  std::string stl(84, '\0');
  stl[83] = '\x7f';  // 2^31 triangles declared
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes(stl, "huge.stl"), "stl"), isotet::FormatError);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(1));
}

TEST_CASE("surface_openmesh: header and line oddities that hung OpenMesh's readers are refused quickly") {
  // Found by fuzzing: OpenMesh loops forever on these unless they are refused before it reads.
  const auto start = std::chrono::steady_clock::now();
  std::string version = kQuadPly;
  version.replace(version.find("1.0"), 3, "\x96.0");
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes(version, "v.ply"), "ply"), isotet::FormatError);
  std::string count = kQuadPly;
  count.replace(count.find("face 1"), 6, std::string("face \0\0\0?1", 10));
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes(count, "c.ply"), "ply"), isotet::FormatError);
  // A property without a name (the fuzzer's input: "property float " in a 136-byte PLY), and one
  // with two names, are refused with the line.
  for (const std::string& odd : {std::string("property float \n"), std::string("property float x extra\n")}) {
    std::string nameless = kQuadPly;
    nameless.replace(nameless.find("property float z\n"), 17, odd);
    CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes(nameless, "n.ply"), "ply"),
                         doctest::Contains("a property needs exactly one name"), isotet::FormatError);
  }
  // OFF with extra (colour) values on a vertex line is accepted and read right; a face with
  // fewer than 3 vertices is refused.
  const std::string colours = "OFF\n4 1 0\n0 0 0 1 0 0\n1 0 0\n1 1 0 0.5\n0 1 0\n4 0 1 2 3 255 0 0\n";
  const TriMesh m = read_openmesh_surface(from_bytes(colours, "colours.off"), "off");
  CHECK(m.vertices[2] == Eigen::Vector3d(1, 1, 0));
  CHECK(m.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}});
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n0 1 0\n3 0 1 2\n", "z.off"), "off"),
                  isotet::FormatError);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(1));
}

TEST_CASE("surface_openmesh: a face referring to a missing vertex is an error, not a dropped face") {
  std::string ply = kQuadPly;
  ply.replace(ply.find("4 0 1 2 3"), 9, "4 0 1 2 9");
  CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes(ply, "bad.ply"), "ply"),
                       "bad.ply: face 0 refers to vertex 9, outside 0..3", isotet::FormatError);
  CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "bad.off"), "off"),
                       "bad.off:6: face 0 refers to vertex 3, outside 0..2", isotet::FormatError);
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n";
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes(obj, "bad.obj"), "obj"), isotet::FormatError);
}

TEST_CASE("surface_openmesh: OBJ is checked before OpenMesh sees it (its reader aborts on a face without a vertex)") {
  // Accepted: comments, inline comments, a continued line, negative (relative) references,
  // texture/normal references, groups, materials and normals, which are skipped.
  const std::string good =
      "# a quad\nmtllib m.mtl\no quad\nv 0 0 0 # origin\nv 1 0 0\nvn 0 0 1\nvt 0 0\nv 1 1 0\nv 0 1 0 1.0\n"
      "g side\nusemtl red\ns off\nf -4/1/1 -3//1 \\\n -2/1 -1\n";
  const TriMesh m = read_openmesh_surface(from_bytes(good, "good.obj"), "obj");
  CHECK(m.vertices.size() == 4);
  CHECK(m.vertices[3] == Eigen::Vector3d(0, 1, 0));
  CHECK(m.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}});
  // Refused with the line: the fuzz_surface finding (a face line whose references do not parse),
  // a zero or too negative reference, too few vertices, a bad number, an unknown statement.
  const std::string v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes(v3 + "f 1# x\n", "a.obj"), "obj"),
                       "a.obj:4: a face needs at least 3 vertices", isotet::FormatError);
  CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes(v3 + "f /2 3 4\n", "b.obj"), "obj"),
                       "b.obj:4: '/2' is not a vertex reference (i, i/t, i/t/n or i//n with i nonzero)",
                       isotet::FormatError);
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes(v3 + "f 0 1 2\n", "c.obj"), "obj"), isotet::FormatError);
  CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes(v3 + "f 1 2 -4\n", "d.obj"), "obj"),
                       "d.obj:4: '-4' refers to a vertex before the first", isotet::FormatError);
  CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes(v3 + "f 1 2 4\n", "e.obj"), "obj"),
                       "e.obj:4: face refers to vertex 4, the file has 3", isotet::FormatError);
  CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes("v 0 0`0\n", "f.obj"), "obj"),
                       "f.obj:1: a vertex needs 3 coordinates", isotet::FormatError);
  CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes("v 0 0 0x\n", "g.obj"), "obj"),
                       "g.obj:1: '0x' is not a number", isotet::FormatError);
  CHECK_THROWS_WITH_AS(read_openmesh_surface(from_bytes(v3 + "4 3\n", "h.obj"), "obj"),
                       "h.obj:4: '4' is not an OBJ statement", isotet::FormatError);
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes("v 0 0 nan\n", "i.obj"), "obj"), isotet::FormatError);
}

TEST_CASE("surface_openmesh: NaN coordinates are refused") {
  std::string ply = kQuadPly;
  ply.replace(ply.find("1 1 0\n"), 6, "1 nan 0\n");
  CHECK_THROWS_AS(read_openmesh_surface(from_bytes(ply, "nan.ply"), "ply"), isotet::FormatError);
}

TEST_CASE("surface_openmesh: the Stanford dragon res4 keeps all 5205 vertices and 11102 triangles") {
  // The bundled copy (samples/dragon, byte for byte the one in ../shared/data/dragon).
  const fs::path path = fs::path(ISOTET_SAMPLES_DIR) / "dragon" / "dragon_vrip_res4.ply";
  const TriMesh m = read_openmesh_surface(isotet::formats::read_input(path.string()), "ply");
  CHECK(m.triangles.size() == 11102);
  CHECK(m.vertices.size() == 5205);
  Eigen::Vector3d lo = m.vertices[0], hi = m.vertices[0];
  for (const auto& v : m.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  // SOURCES.md: x -0.108..0.097, y 0.053..0.197, z -0.050..0.041 (rounded to 1 mm).
  CHECK(lo.x() == doctest::Approx(-0.108).epsilon(0.01));
  CHECK(hi.x() == doctest::Approx(0.097).epsilon(0.01));
  CHECK(lo.y() == doctest::Approx(0.053).epsilon(0.01));
  CHECK(hi.y() == doctest::Approx(0.197).epsilon(0.01));
  CHECK(lo.z() == doctest::Approx(-0.050).epsilon(0.01));
  CHECK(hi.z() == doctest::Approx(0.041).epsilon(0.02));
  CHECK(m.vertices[0] == Eigen::Vector3d(double(0.0317083f), double(0.0557939f), double(-0.049836f)));
  // Written as binary PLY and read back: the same triangles, positions exact in float.
  const fs::path out = scratch("dragon.ply");
  write_openmesh_surface(out.string(), m, "ply");
  const TriMesh back = read_openmesh_surface(isotet::formats::read_input(out.string()), "ply");
  CHECK(back.triangles == m.triangles);
  check_same_vertices(m, back, 0.0);
}
