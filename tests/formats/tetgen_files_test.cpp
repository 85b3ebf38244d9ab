#include "formats/tetgen_files.h"

#include <doctest/doctest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>

#include "lib/core/error.h"
#include "tests/test_support.h"

using isotet::FormatError;
using isotet::IoError;
using isotet::TetMesh;
using isotet::formats::read_tetgen;
using isotet::formats::tetgen_base;
using isotet::formats::write_tetgen;

namespace {

using isotet::test::file_bytes;
using isotet::test::write_bytes;

struct TempDir : isotet::test::TempDir {
  TempDir() : isotet::test::TempDir("tetgen-test") {}
};

bool exists(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0;
}

// A comment line that keeps the bytes-left check from firing first.
const std::string kPad = "# " + std::string(60, '-') + "\n";

const char* kNode1 =
    "# five points, 1-based, one attribute and markers\n"
    "5 3 1 1\n"
    "1  0 0 0   0.5  1\n"
    "2  1 0 0   0.5  1   # comment after data\n"
    "\n"
    "3  0 1 0   0.5  2\n"
    "   # a comment line\n"
    "4  0 0 1   0.5  0\n"
    "5  0.25 0.25 -1 7 3\n";

// Reading these files must fail with exactly `expected`.
std::string error_of(const TempDir& dir, const std::string& node, const std::string& ele,
                     const std::string& face = "") {
  write_bytes(dir.file("b.node"), node);
  write_bytes(dir.file("b.ele"), ele);
  if (!face.empty())
    write_bytes(dir.file("b.face"), face);
  else
    std::remove(dir.file("b.face").c_str());
  try {
    read_tetgen(dir.file("b"));
  } catch (const FormatError& e) {
    std::string message = e.what();
    if (message.rfind(dir.path + "/", 0) == 0) message = message.substr(dir.path.size() + 1);
    return message;
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("tetgen_files: tetgen_base strips .node/.ele/.face only") {
  CHECK(tetgen_base("a/b.node") == "a/b");
  CHECK(tetgen_base("a/b.1.ele") == "a/b.1");
  CHECK(tetgen_base("x.face") == "x");
  CHECK(tetgen_base("x.vtk") == "x.vtk");
  CHECK(tetgen_base("x") == "x");
}

TEST_CASE("tetgen_files: round trip writes 0-based files and reads them back exactly") {
  TempDir dir;
  TetMesh m;
  m.vertices = {{0.1, 0.2, 0.3}, {1.0 / 3.0, 0, 0}, {0, 1e-300, 0}, {0, 0, 1}, {-2.5, 7e10, -1}};
  m.tets = {{0, 1, 2, 3}, {0, 2, 1, 4}};
  m.tet_labels = {3, -7};
  m.vertex_labels = {1, 0, 2, 2, 5};
  m.triangles = {{1, 2, 3}, {0, 3, 2}};
  m.triangle_labels = {10, 11};
  write_tetgen(dir.file("m.node"), m);
  CHECK(file_bytes(dir.file("m.node"))
            .rfind("5  3  0  1\n0 0.10000000000000001 0.20000000000000001 0.29999999999999999 1\n", 0) == 0);
  CHECK(file_bytes(dir.file("m.ele")) == "2  4  1\n0 0 1 2 3 3\n1 0 2 1 4 -7\n# written by isotet\n");
  CHECK(file_bytes(dir.file("m.face")) == "2  1\n0 1 2 3 10\n1 0 3 2 11\n# written by isotet\n");
  const TetMesh back = read_tetgen(dir.file("m.ele"));
  CHECK(back.vertices == m.vertices);
  CHECK(back.tets == m.tets);
  CHECK(back.tet_labels == m.tet_labels);
  CHECK(back.vertex_labels == m.vertex_labels);
  CHECK(back.triangles == m.triangles);
  CHECK(back.triangle_labels == m.triangle_labels);

  // Without labels or triangles: no markers, no attributes, no .face written.
  TetMesh plain;
  plain.vertices = m.vertices;
  plain.tets = m.tets;
  write_tetgen(dir.file("b"), plain);
  CHECK(file_bytes(dir.file("b.ele")) == "2  4  0\n0 0 1 2 3\n1 0 2 1 4\n# written by isotet\n");
  CHECK(!exists(dir.file("b.face")));
  const TetMesh plain_back = read_tetgen(dir.file("b"));
  CHECK(plain_back.vertices == plain.vertices);
  CHECK(plain_back.tets == plain.tets);
  CHECK(plain_back.tet_labels.empty());
  CHECK(plain_back.vertex_labels.empty());
  CHECK(plain_back.triangles.empty());
  // Rewriting a base that had a .face with a mesh without triangles removes the stale .face.
  write_tetgen(dir.file("m"), plain);
  CHECK(!exists(dir.file("m.face")));
  CHECK(read_tetgen(dir.file("m")).triangles.empty());
}

TEST_CASE("tetgen_files: 1-based files with comments, attributes, markers and second-order nodes") {
  TempDir dir;
  write_bytes(dir.file("m.node"), kNode1);
  write_bytes(dir.file("m.ele"),
      "2 10 2  # ten nodes per tet, two attributes\n"
      "1  1 2 3 4  5 5 5 5 5 5  2.6  100\n"
      "2  1 3 2 5  4 4 4 4 4 4  -1.4  100\n");
  write_bytes(dir.file("m.face"), "1 1\n1  2 3 4  -5\n");
  const TetMesh m = read_tetgen(dir.file("m.node"));
  REQUIRE(m.vertices.size() == 5);
  CHECK(m.vertices[4] == Eigen::Vector3d(0.25, 0.25, -1));
  CHECK(m.vertex_labels == std::vector<int>{1, 1, 2, 0, 3});
  CHECK(m.tets == std::vector<std::array<int, 4>>{{0, 1, 2, 3}, {0, 2, 1, 4}});
  CHECK(m.tet_labels == std::vector<int>{3, -1});
  CHECK(m.triangles == std::vector<std::array<int, 3>>{{1, 2, 3}});
  CHECK(m.triangle_labels == std::vector<int>{-5});
  // `tetgen -nn` appends the two tets adjacent to each face.
  write_bytes(dir.file("m.face"), "1 1\n1  2 3 4  -5  1 -1\n");
  CHECK(read_tetgen(dir.file("m.node")).triangles == std::vector<std::array<int, 3>>{{1, 2, 3}});
}

TEST_CASE("tetgen_files: 0-based files with short headers") {
  TempDir dir;
  write_bytes(dir.file("m.node"), "4 3\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n");
  write_bytes(dir.file("m.ele"), "1\n0 3 0 1 2\n");
  const TetMesh m = read_tetgen(dir.file("m"));
  CHECK(m.vertices.size() == 4);
  CHECK(m.tets == std::vector<std::array<int, 4>>{{3, 0, 1, 2}});
  CHECK(m.vertex_labels.empty());
  CHECK(m.tet_labels.empty());
}

TEST_CASE("tetgen_files: the sample made by the tetgen binary reads with its counts and no inverted tet") {
  // samples/tetgen/cube.1.* from `tetgen -pq1.2a0.1 cube.poly` (see its README).
  const TetMesh m = read_tetgen(std::string(ISOTET_SAMPLES_DIR) + "/tetgen/cube.1");
  CHECK(m.vertices.size() == 74);
  CHECK(m.tets.size() == 172);
  CHECK(m.triangles.size() == 136);
  CHECK(m.triangle_labels.size() == 136);
  m.validate("cube.1");
  int inverted = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) inverted += isotet::signed_volume(m, int(t)) <= 0;
  CHECK(inverted == 0);
  CHECK(isotet::mesh_volume(m) == doctest::Approx(1.0).epsilon(1e-12));
  // The .face list is exactly the boundary of the tets (TetGen orients it inward).
  CHECK(isotet::boundary_faces(m).size() == 136);
  for (const int marker : m.triangle_labels) CHECK((marker >= 1 && marker <= 6));
}

TEST_CASE("tetgen_files: malformed files give FormatError with file and line") {
  TempDir dir;
  const std::string node0 = "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n";
  const std::string ele0 = "1 4 0\n0 0 1 2 3\n";
  CHECK(error_of(dir, node0, ele0) == "(no error)");
  CHECK(error_of(dir, "", ele0) == "b.node: file is empty");
  CHECK(error_of(dir, node0, "# only a comment\n\n") == "b.ele:2: no header line");
  CHECK(error_of(dir, "4 2 0 0\n", ele0) == "b.node:1: dimension 2 is not supported (3 expected)");
  CHECK(error_of(dir, "4 3 0 2\n", ele0) == "b.node:1: the number of boundary markers must be 0 or 1, not 2");
  CHECK(error_of(dir, node0, "1 8 0\n0 0 1 2 3 0 1 2 3\n") == "b.ele:1: nodes per tet must be 4 or 10, not 8");
  CHECK(error_of(dir, node0, "") == "b.ele: file is empty");
  CHECK(error_of(dir, "0 3 0 0\n", ele0) ==
        "b.node:1: the .node file has no points (points in a .poly file are not supported)");
  // Truncated files and counts that disagree with the records.
  CHECK(error_of(dir, "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n" + kPad, ele0) ==
        "b.node:5: the file ends after 3 of 4 point records");
  CHECK(error_of(dir, node0,
                 "2 4 0\n0 0 1 2 3\n"
                 "                  \n") == "b.ele:3: the file ends after 1 of 2 tetrahedron records");
  CHECK(error_of(dir, node0, "1 4 0\n0 0 1 2 3\n1 0 1 2 3\n") ==
        "b.ele:3: unexpected data after the last record the header declares");
  CHECK(error_of(dir, node0, "1 4 1\n0 0 1 2 3\n" + kPad) ==
        "b.ele:2: tetrahedron line has 5 values; the header implies 6");
  CHECK(error_of(dir, "4 3 0 0\n0 0 0 0\n1 1 0 0\n3 0 1 0\n3 0 0 1\n", ele0) ==
        "b.node:4: point index 3 is out of sequence (expected 2)");
  CHECK(error_of(dir, "4 3 0 0\n2 0 0 0\n" + kPad, ele0) ==
        "b.node:2: the first point index is 2; TetGen files start at 0 or 1");
  // Index out of range, in .ele and .face.
  CHECK(error_of(dir, node0, "1 4 0\n0 0 1 2 4\n") == "b.ele:2: tetrahedron 0 refers to node 4, outside 0..3");
  CHECK(error_of(dir, std::string(kNode1), "1 4 0\n1 0 1 2 3\n") ==
        "b.ele:2: tetrahedron 1 refers to node 0, outside 1..5");
  CHECK(error_of(dir, node0, ele0, "1 0\n0 0 1 9\n") == "b.face:2: face 0 refers to node 9, outside 0..3");
  // Non-numbers, NaN.
  CHECK(error_of(dir, "4 3 0 0\n0 0 0 0\n1 1 0 x\n" + kPad, ele0) ==
        "b.node:3: expected a coordinate (a number), found 'x'");
  CHECK(error_of(dir, "4 3 0 0\n0 0 0 0\n1 1 0 inf\n" + kPad, ele0) ==
        "b.node:3: a coordinate is inf (NaN or infinite)");
  CHECK(error_of(dir, node0, "1 4 0\n0 0 1 2 3.5\n") == "b.ele:2: expected a node index (an integer), found '3.5'");
}

TEST_CASE("tetgen_files: huge declared counts are refused before allocating, missing files are IoError") {
  TempDir dir;
  const auto start = std::chrono::steady_clock::now();
  CHECK(error_of(dir, "1000000000000 3 0 0\n0 0 0 0\n", "1 4 0\n0 0 0 0 0\n") ==
        "b.node:1: the header declares 1000000000000 points but only 8 bytes follow");
  CHECK(error_of(dir, "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n", "1000000000000 4 0\n") ==
        "b.ele:1: the header declares 1000000000000 tetrahedra but only 0 bytes follow");
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 0.5);
  CHECK_THROWS_AS(read_tetgen(dir.file("missing")), IoError);
  write_bytes(dir.file("m.node"), "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n");
  CHECK_THROWS_AS(read_tetgen(dir.file("m.node")), IoError);  // m.ele is missing
}

TEST_CASE("tetgen_files: a failed write leaves no file behind and keeps existing ones") {
  TempDir dir;
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.tets = {{0, 1, 2, 3}};
  CHECK_THROWS_AS(write_tetgen(dir.file("no-such-dir/m"), m), IoError);
  CHECK(!exists(dir.file("no-such-dir")));
  // Label sizes that disagree with the mesh: refused before any file is replaced.
  write_bytes(dir.file("m.node"), "old");
  TetMesh bad = m;
  bad.tet_labels = {1, 2};
  CHECK_THROWS_AS(write_tetgen(dir.file("m"), bad), isotet::InputError);
  CHECK(file_bytes(dir.file("m.node")) == "old");
  CHECK(!exists(dir.file("m.ele")));
}

TEST_CASE("tetgen_files: random corruption gives FormatError or a valid mesh, never a crash") {
  TempDir dir;
  const std::string node = kNode1;
  const std::string ele = "2 4 1\n1 1 2 3 4 2\n2 1 3 2 5 3\n";
  isotet::test::Corruptor corruptor(99);
  auto corrupt = [&](std::string bytes) {
    if (corruptor.next(2) != 0) corruptor.edit(bytes);
    return bytes;
  };
  isotet::test::ReadOutcomes outcomes;
  for (int trial = 0; trial < 200; ++trial) {
    write_bytes(dir.file("b.node"), corrupt(node));
    write_bytes(dir.file("b.ele"), corrupt(ele));
    outcomes.run([&] { read_tetgen(dir.file("b")).validate("b"); });
  }
  const auto [read, refused, other] = outcomes;
  CHECK(other == 0);
  CHECK(refused > 0);
  CHECK(read + refused == 200);
}
