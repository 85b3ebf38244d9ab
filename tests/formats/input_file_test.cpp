#include "formats/input_file.h"

#include <doctest/doctest.h>

#include <string>

#include "lib/core/error.h"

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
