#include "formats/input_file.h"

#include <doctest/doctest.h>
#include <zlib.h>

#include <string>

#include "formats/registry.h"
#include "lib/core/error.h"
#include "tests/test_support.h"

using namespace isotet::formats;

TEST_CASE("input_file: extensions are lower-case and keep .gz") {
  CHECK(file_extension("a/b/brain.nii.gz") == "nii.gz");
  CHECK(file_extension("MESH.VTK") == "vtk");
  CHECK(file_extension("dir.d/noext") == "");
  CHECK(file_extension("x.node") == "node");
}

TEST_CASE("input_file: formats are sniffed from their magic bytes") {
  CHECK(sniff_format("NRRD0004\n") == "nrrd");
  CHECK(sniff_format("# vtk DataFile Version 3.0\n") == "vtk");
  CHECK(sniff_format("# comment\n\nMeshVersionFormatted 2\n") == "medit");
  CHECK(sniff_format("ply\nformat ascii 1.0\n") == "ply");
  CHECK(sniff_format(std::string("glTF\x02\0\0\0", 8)) == "glb");
  CHECK(sniff_format("  {\"asset\": {\"version\": \"2.0\"}}") == "gltf");
  CHECK(sniff_format("\x1f\x8b\x08") == "gzip");
  CHECK(sniff_format("OFF\n3 1 0\n") == "off");
  CHECK(sniff_format("hello") == "");
  std::string nifti(352, '\0');
  nifti.replace(344, 4, std::string("n+1\0", 4));
  CHECK(sniff_format(nifti) == "nifti");
}

TEST_CASE("input_file: a missing file is an IoError naming it") {
  CHECK_THROWS_WITH_AS(read_input("/nonexistent/isotet.vtk"), doctest::Contains("/nonexistent/isotet.vtk: cannot open"),
                       isotet::IoError);
}

TEST_CASE("input_file: line reader counts lines and strips CR") {
  const std::string bytes = "a\r\nb\n\nc";
  const std::string name = "f.mesh";
  LineReader reader(bytes, name);
  std::string line;
  REQUIRE(reader.next(line));
  CHECK(line == "a");
  REQUIRE(reader.next(line));
  CHECK(line == "b");
  REQUIRE(reader.next(line));
  CHECK(line.empty());
  REQUIRE(reader.next(line));
  CHECK(line == "c");
  CHECK(reader.line_number() == 4);
  CHECK(reader.where("bad") == "f.mesh:4: bad");
  CHECK_FALSE(reader.next(line));
}

namespace {

// gzip by zlib's deflate (the writer side, independent of the gunzip under test).
std::string gzip(const std::string& bytes, int level = 6) {
  z_stream z{};
  REQUIRE(deflateInit2(&z, level, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  std::string out(deflateBound(&z, uLong(bytes.size())) + 32, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.avail_in = uInt(bytes.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = uInt(out.size());
  REQUIRE(deflate(&z, Z_FINISH) == Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

std::string pseudo_random_text(std::size_t n) {
  isotet::test::Corruptor random(7);
  std::string text(n, ' ');
  for (auto& c : text) c = char('a' + random.next(20));
  return text;
}

}  // namespace

TEST_CASE("input_file: gunzip inflates one or several gzip members exactly") {
  const std::string text = pseudo_random_text(300000);
  CHECK(is_gzip(gzip(text)));
  CHECK_FALSE(is_gzip(text));
  CHECK(gunzip(gzip(text), "t.gz") == text);
  CHECK(gunzip(gzip(""), "empty.gz").empty());
  // Concatenated members are one stream, as for gzip -d.
  CHECK(gunzip(gzip(text.substr(0, 1000)) + gzip(text.substr(1000)), "two.gz") == text);
  // A limit returns the first bytes only, without error.
  CHECK(gunzip(gzip(text), "t.gz", 4096) == text.substr(0, 4096));
}

TEST_CASE("input_file: truncated or corrupt gzip data is a FormatError naming the input") {
  const std::string text = pseudo_random_text(100000);
  const std::string z = gzip(text);
  const std::string cut = isotet::test::first_message([&] { gunzip(z.substr(0, z.size() / 2), "cut.ply.gz"); });
  CHECK(cut.rfind("cut.ply.gz: truncated gzip data", 0) == 0);
  CHECK_THROWS_AS(gunzip(z.substr(0, z.size() - 4), "x.gz"), isotet::FormatError);  // no length trailer
  std::string bad = z;
  for (std::size_t i = 20; i < 80; ++i) bad[i] = 0;
  CHECK_THROWS_AS(gunzip(bad, "bad.gz"), isotet::FormatError);
  CHECK(isotet::test::first_message([&] { gunzip(bad, "bad.gz"); }).rfind("bad.gz: ", 0) == 0);
}

TEST_CASE("input_file: binary STL is recognised by its size, 84 + 50 n") {
  std::string stl(84 + 50 * 2, '\0');
  stl[80] = 2;
  CHECK(is_binary_stl(stl, stl.size()));
  CHECK(sniff_format(stl) == "stl");
  CHECK_FALSE(is_binary_stl(stl, stl.size() + 1));
  stl[80] = 0;
  CHECK_FALSE(is_binary_stl(stl, 84));  // zero triangles: not taken for STL
}

TEST_CASE("input_file: .ply.gz and a gzip PLY on stdin read as the same mesh as the .ply") {
  isotet::test::TempDir dir("gz-surface");
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  isotet::test::write_bytes(dir.file("t.ply"), ply);
  isotet::test::write_bytes(dir.file("t.ply.gz"), gzip(ply));
  const isotet::TriMesh plain = read_surface(dir.file("t.ply"));
  const isotet::TriMesh gz = read_surface(dir.file("t.ply.gz"));
  const isotet::TriMesh piped = read_surface(isotet::test::stdin_input(gzip(ply)));
  REQUIRE(plain.triangles.size() == 4);
  CHECK(gz.vertices == plain.vertices);
  CHECK(gz.triangles == plain.triangles);
  CHECK(piped.vertices == plain.vertices);
  CHECK(piped.triangles == plain.triangles);
  // The same checks as the plain file: a face index out of range is refused in the .gz too.
  std::string broken = ply;
  broken.replace(broken.find("3 1 2 3"), 7, "3 1 2 9");
  isotet::test::write_bytes(dir.file("broken.ply.gz"), gzip(broken));
  CHECK_THROWS_AS(read_surface(dir.file("broken.ply.gz")), isotet::FormatError);
  // What an input holds, through gzip: a surface or a NIfTI volume.
  CHECK(input_kind(isotet::test::stdin_input(gzip(ply))) == "surface");
  std::string nifti(352, '\0');
  nifti.replace(344, 4, std::string("n+1\0", 4));
  CHECK(input_kind(isotet::test::stdin_input(gzip(nifti))) == "volume");
  CHECK(input_kind(isotet::test::stdin_input("hello")) == "");
  CHECK(input_kind(InputFile{"x.stl.gz", "x.stl.gz", ""}) == "surface");
  CHECK(input_kind(InputFile{"x.nii.gz", "x.nii.gz", ""}) == "volume");
}
