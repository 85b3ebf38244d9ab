#include "formats/nrrd.h"

#include <doctest/doctest.h>
#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "formats/input_file.h"
#include "formats/registry.h"
#include "lib/core/error.h"
#include "tests/test_support.h"

using isotet::ScalarType;
using isotet::Volume;
using isotet::formats::InputFile;
using isotet::formats::read_input;
using isotet::formats::read_nrrd;
using isotet::formats::write_nrrd;

namespace {

using isotet::test::capture_stdout;
using isotet::test::file_bytes;
using isotet::test::first_message;
using isotet::test::stdin_input;
using isotet::test::write_bytes;

struct TempDir : isotet::test::TempDir {
  TempDir() : isotet::test::TempDir("nrrd-test") {}
};

// A 3x4x5 volume with distinct values spanning the type's range.
Volume sample_volume(ScalarType type, double lo, double hi) {
  Volume v;
  v.type = type;
  v.grid.size = {3, 4, 5};
  v.grid.origin = Eigen::Vector3d(10.5, -20.25, 3.0);
  v.grid.spacing = Eigen::Vector3d(0.5, 1.25, 2.0);
  v.values.resize(v.grid.sample_count());
  for (std::size_t n = 0; n < v.values.size(); ++n) v.values[n] = double(n);
  v.values[0] = lo;
  v.values[1] = hi;
  return v;
}

// A little-endian byte string of `values` as T.
template <typename T>
std::string raw_bytes(const std::vector<double>& values) {
  std::string bytes;
  for (const double v : values) {
    const T t = T(v);
    bytes.append(reinterpret_cast<const char*>(&t), sizeof t);
  }
  return bytes;
}

}  // namespace

TEST_CASE("nrrd: every sample type survives a gzip round trip exactly") {
  TempDir dir;
  struct Case {
    ScalarType type;
    double lo, hi;
  };
  const Case cases[] = {
      {ScalarType::UInt8, 0, 255},
      {ScalarType::Int8, -128, 127},
      {ScalarType::UInt16, 0, 65535},
      {ScalarType::Int16, -32768, 32767},
      {ScalarType::UInt32, 0, 4294967295.0},
      {ScalarType::Int32, -2147483648.0, 2147483647.0},
      {ScalarType::Float32, -3.5e38, 1.5e-38},
      {ScalarType::Float64, -1.7976931348623157e308, 4.9e-324},
  };
  for (const Case& c : cases) {
    CAPTURE(isotet::scalar_type_name(c.type));
    const Volume original = sample_volume(c.type, c.lo, c.hi);
    const std::string path = dir.file(std::string(isotet::scalar_type_name(c.type)) + ".nrrd");
    write_nrrd(path, original, true);
    const Volume back = read_nrrd(read_input(path));
    CHECK(back.type == c.type);
    CHECK(back.grid.size == original.grid.size);
    REQUIRE(back.values.size() == original.values.size());
    if (c.type == ScalarType::Float32) {
      CHECK(back.values[0] == double(float(c.lo)));
      CHECK(back.values[1] == double(float(c.hi)));
      for (std::size_t n = 2; n < back.values.size(); ++n) CHECK(back.values[n] == original.values[n]);
    } else {
      CHECK(back.values == original.values);
    }
    CHECK(back.grid.origin == original.grid.origin);
    CHECK(back.grid.spacing == original.grid.spacing);
    CHECK(back.grid.directions == Eigen::Matrix3d::Identity());
  }
}

TEST_CASE("nrrd: raw encoding writes a header plus exactly the sample bytes") {
  TempDir dir;
  Volume v = sample_volume(ScalarType::Int16, -7, 9);
  const std::string path = dir.file("raw.nrrd");
  write_nrrd(path, v, false);
  const std::string bytes = file_bytes(path);
  CHECK(bytes.compare(0, 7, "NRRD000") == 0);
  CHECK(bytes.find("encoding: raw") != std::string::npos);
  const std::size_t data_start = bytes.find("\n\n") + 2;
  CHECK(bytes.size() - data_start == v.values.size() * 2);
  const Volume back = read_nrrd(read_input(path));
  CHECK(back.values == v.values);
  CHECK(back.type == ScalarType::Int16);
}

TEST_CASE("nrrd: gzip output is smaller than raw for a constant volume and reads back from stdin") {
  TempDir dir;
  Volume v = sample_volume(ScalarType::Float32, 0, 0);
  std::fill(v.values.begin(), v.values.end(), 2.5);
  write_nrrd(dir.file("a.nrrd"), v, true);
  write_nrrd(dir.file("b.nrrd"), v, false);
  const std::string gz = file_bytes(dir.file("a.nrrd"));
  CHECK(gz.find("encoding: gzip") != std::string::npos);
  CHECK(gz.size() < file_bytes(dir.file("b.nrrd")).size());
  const Volume back = read_nrrd(stdin_input(gz));
  CHECK(back.values == v.values);
  CHECK(back.grid.origin == v.grid.origin);
}

TEST_CASE("nrrd: integer writes round to nearest and clamp to the type's range") {
  TempDir dir;
  Volume v;
  v.type = ScalarType::UInt8;
  v.grid.size = {5, 1, 1};
  v.values = {3.6, -5.0, 300.0, 2.4, 254.5};
  write_nrrd(dir.file("c.nrrd"), v, false);
  const Volume back = read_nrrd(read_input(dir.file("c.nrrd")));
  CHECK(back.values == std::vector<double>{4, 0, 255, 2, 255});
  v.type = ScalarType::Int8;
  write_nrrd(dir.file("d.nrrd"), v, false);
  CHECK(read_nrrd(read_input(dir.file("d.nrrd"))).values == std::vector<double>{4, -5, 127, 2, 127});
}

TEST_CASE("nrrd: oblique origin, directions and spacing are preserved") {
  TempDir dir;
  Volume v = sample_volume(ScalarType::Float64, 1, 2);
  const double c = std::cos(0.3), s = std::sin(0.3);
  v.grid.directions << c, -s, 0, s, c, 0, 0, 0, 1;
  v.grid.spacing = Eigen::Vector3d(0.7, 0.9, 3.0);
  v.grid.origin = Eigen::Vector3d(-1.0, 2.0, -3.5);
  write_nrrd(dir.file("o.nrrd"), v, true);
  const Volume back = read_nrrd(read_input(dir.file("o.nrrd")));
  CHECK((back.grid.directions - v.grid.directions).cwiseAbs().maxCoeff() < 1e-15);
  CHECK((back.grid.spacing - v.grid.spacing).cwiseAbs().maxCoeff() < 1e-15);
  CHECK(back.grid.origin == v.grid.origin);
  CHECK((back.grid.world(2, 3, 4) - v.grid.world(2, 3, 4)).norm() < 1e-12);
  CHECK(file_bytes(dir.file("o.nrrd")).find("space: 3D-right-handed") != std::string::npos);
}

TEST_CASE("nrrd: a detached .nhdr with a .raw data file written by hand") {
  TempDir dir;
  const std::vector<double> values = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  write_bytes(dir.file("data.raw"), raw_bytes<std::uint16_t>(values));
  write_bytes(dir.file("vol.nhdr"),
              "NRRD0004\n"
              "# hand written\n"
              "type: ushort\n"
              "dimension: 3\n"
              "space: left-posterior-superior\n"
              "sizes: 3 2 2\n"
              "space directions: (0,2,0) (-1,0,0) (0,0,0.5)\n"
              "space origin: (1,2,3)\n"
              "endian: little\n"
              "encoding: raw\n"
              "data file: data.raw\n");
  const Volume v = read_nrrd(read_input(dir.file("vol.nhdr")));
  CHECK(v.type == ScalarType::UInt16);
  CHECK(v.grid.size == std::array<int, 3>{3, 2, 2});
  CHECK(v.values == values);
  CHECK(v.at(2, 1, 1) == 11);
  CHECK(v.grid.spacing == Eigen::Vector3d(2, 1, 0.5));
  Eigen::Matrix3d expected;
  expected << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  CHECK(v.grid.directions == expected);
  CHECK(v.grid.origin == Eigen::Vector3d(1, 2, 3));
  // world(i,j,k) = origin + i*(0,2,0) + j*(-1,0,0) + k*(0,0,0.5)
  CHECK(v.grid.world(2, 1, 1) == Eigen::Vector3d(0, 6, 3.5));
}

TEST_CASE("nrrd: a detached .nhdr with gzip data in a subfolder") {
  TempDir dir;
  REQUIRE(std::system(("mkdir '" + dir.file("sub") + "'").c_str()) == 0);
  const std::vector<double> values = {-1.5, 2.25, 1e30, -7, 0, 8, 9.5, -10};
  const std::string raw = raw_bytes<double>(values);
  gzFile gz = gzopen(dir.file("sub/data.raw.gz").c_str(), "wb");
  REQUIRE(gz != nullptr);
  REQUIRE(gzwrite(gz, raw.data(), unsigned(raw.size())) == int(raw.size()));
  REQUIRE(gzclose(gz) == Z_OK);
  write_bytes(dir.file("gz.nhdr"),
              "NRRD0004\ntype: double\ndimension: 3\nsizes: 2 2 2\nspacings: 1 1 3\nendian: little\n"
              "encoding: gzip\ndata file: sub/data.raw.gz\n");
  const Volume v = read_nrrd(read_input(dir.file("gz.nhdr")));
  CHECK(v.values == values);
  CHECK(v.type == ScalarType::Float64);
  CHECK(v.grid.spacing == Eigen::Vector3d(1, 1, 3));
}

TEST_CASE("nrrd: a detached header whose data file is too short is rejected before reading") {
  TempDir dir;
  write_bytes(dir.file("short.raw"), std::string(10, '\0'));
  write_bytes(dir.file("short.nhdr"),
              "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4 4\nendian: little\nencoding: raw\ndata file: short.raw\n");
  const std::string message = first_message([&] { read_nrrd(read_input(dir.file("short.nhdr"))); });
  CHECK(message.find(dir.file("short.nhdr")) == 0);
  CHECK(message.find("truncated") != std::string::npos);
  CHECK(message.find("short.raw") != std::string::npos);
  write_bytes(dir.file("missing.nhdr"),
              "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4 4\nendian: little\nencoding: raw\ndata file: nowhere.raw\n");
  CHECK_THROWS_AS(read_nrrd(read_input(dir.file("missing.nhdr"))), isotet::FormatError);
}

TEST_CASE("nrrd: big-endian int16 written by hand reads correctly") {
  TempDir dir;
  std::string bytes =
      "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 2\nspacings: 0.5 1 2\nendian: big\nencoding: raw\n\n";
  const std::int16_t values[8] = {1, -2, 300, -32768, 32767, 256, 0, -1};
  for (const std::int16_t v : values) {
    const std::uint16_t u = std::uint16_t(v);
    bytes.push_back(char(u >> 8));
    bytes.push_back(char(u & 0xff));
  }
  write_bytes(dir.file("big.nrrd"), bytes);
  const Volume v = read_nrrd(read_input(dir.file("big.nrrd")));
  CHECK(v.values == std::vector<double>{1, -2, 300, -32768, 32767, 256, 0, -1});
  CHECK(v.grid.spacing == Eigen::Vector3d(0.5, 1, 2));
  CHECK(v.grid.directions == Eigen::Matrix3d::Identity());
  CHECK(v.grid.origin == Eigen::Vector3d::Zero());
  CHECK(v.grid.world(1, 1, 1) == Eigen::Vector3d(0.5, 1, 2));
  // The same bytes from stdin.
  CHECK(read_nrrd(stdin_input(bytes)).values == v.values);
}

TEST_CASE("nrrd: ascii encoding and 4-D with a size-1 axis are read") {
  const std::string ascii =
      "NRRD0004\ntype: double\ndimension: 3\nsizes: 2 1 2\nencoding: ascii\n\n1.5 -2\n3e2 4\n";
  const Volume a = read_nrrd(stdin_input(ascii));
  CHECK(a.values == std::vector<double>{1.5, -2, 300, 4});
  CHECK(a.grid.size == std::array<int, 3>{2, 1, 2});
  const std::string four =
      "NRRD0004\ntype: uchar\ndimension: 4\nsizes: 1 2 2 2\nkinds: scalar space space space\n"
      "space dimension: 3\nspace directions: none (2,0,0) (0,3,0) (0,0,4)\nspace origin: (5,6,7)\n"
      "encoding: ascii\n\n1 2 3 4 5 6 7 8\n";
  const Volume f = read_nrrd(stdin_input(four));
  CHECK(f.grid.size == std::array<int, 3>{2, 2, 2});
  CHECK(f.grid.spacing == Eigen::Vector3d(2, 3, 4));
  CHECK(f.values == std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8});
  CHECK(f.grid.world(1, 1, 1) == Eigen::Vector3d(7, 9, 11));
}

TEST_CASE("nrrd: truncated raw data is rejected with the file name") {
  TempDir dir;
  const std::string header = "NRRD0004\ntype: int\ndimension: 3\nsizes: 3 3 3\nendian: little\nencoding: raw\n\n";
  write_bytes(dir.file("trunc.nrrd"), header + std::string(27 * 4 - 1, '\1'));
  const std::string message = first_message([&] { read_nrrd(read_input(dir.file("trunc.nrrd"))); });
  CHECK(message.find(dir.file("trunc.nrrd") + ": truncated") == 0);
  CHECK_THROWS_AS(read_nrrd(read_input(dir.file("trunc.nrrd"))), isotet::FormatError);
  // One byte more is complete.
  write_bytes(dir.file("full.nrrd"), header + std::string(27 * 4, '\1'));
  CHECK(read_nrrd(read_input(dir.file("full.nrrd"))).values.size() == 27);
}

TEST_CASE("nrrd: truncated gzip data is rejected with the file name") {
  TempDir dir;
  Volume v = sample_volume(ScalarType::Float64, 0, 1);
  for (std::size_t n = 0; n < v.values.size(); ++n) v.values[n] = std::sin(double(n) * 1.7);
  write_nrrd(dir.file("full.nrrd"), v, true);
  std::string bytes = file_bytes(dir.file("full.nrrd"));
  bytes.resize(bytes.size() - 100);
  write_bytes(dir.file("cut.nrrd"), bytes);
  const std::string message = first_message([&] { read_nrrd(read_input(dir.file("cut.nrrd"))); });
  CHECK(message.find(dir.file("cut.nrrd") + ": ") == 0);
  CHECK_THROWS_AS(read_nrrd(read_input(dir.file("cut.nrrd"))), isotet::FormatError);
}

TEST_CASE("nrrd: huge declared sizes are refused before allocation") {
  const auto start = std::chrono::steady_clock::now();
  for (const char* encoding : {"raw", "gzip", "ascii"}) {
    CAPTURE(encoding);
    const std::string bytes = std::string("NRRD0004\ntype: short\ndimension: 3\nsizes: 100000 100000 100000\nendian: big\nencoding: ") +
                              encoding + "\n\n0123456789";
    const std::string message = first_message([&] { read_nrrd(stdin_input(bytes)); });
    CHECK(message.find("<stdin>: ") == 0);
    CHECK(message.find("100000x100000x100000") != std::string::npos);
    CHECK_THROWS_AS(read_nrrd(stdin_input(bytes)), isotet::ResourceError);
  }
  // Within memory, but far more than the bytes present: truncated, still before allocating.
  for (const char* encoding : {"raw", "gzip", "ascii"}) {
    CAPTURE(encoding);
    const std::string bytes = std::string("NRRD0004\ntype: short\ndimension: 3\nsizes: 1000 1000 500\nendian: big\nencoding: ") +
                              encoding + "\n\n0123456789";
    const std::string message = first_message([&] { read_nrrd(stdin_input(bytes)); });
    CHECK(message.find("<stdin>: truncated") == 0);
  }
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(2));
}

TEST_CASE("nrrd: unknown types, 2-D images, vector volumes, garbage and empty files are rejected") {
  TempDir dir;
  auto expect_error = [&](const std::string& name, const std::string& bytes, const std::string& part) {
    CAPTURE(name);
    write_bytes(dir.file(name), bytes);
    const std::string message = first_message([&] { read_nrrd(read_input(dir.file(name))); });
    CAPTURE(message);
    CHECK(message.find(dir.file(name) + ": ") == 0);
    CHECK(message.find(part) != std::string::npos);
    CHECK_THROWS_AS(read_nrrd(read_input(dir.file(name))), isotet::FormatError);
  };
  expect_error("type.nrrd", "NRRD0004\ntype: quaternion\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n12345678",
               "quaternion");
  expect_error("int64.nrrd",
               "NRRD0004\ntype: int64\ndimension: 3\nsizes: 1 1 1\nendian: little\nencoding: raw\n\n" + std::string(8, '\0'),
               "unsupported sample type 'int64'");
  expect_error("block.nrrd",
               "NRRD0004\ntype: block\nblock size: 4\ndimension: 3\nsizes: 1 1 1\nendian: little\nencoding: raw\n\nabcd",
               "unsupported sample type 'block'");
  expect_error("flat.nrrd", "NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 2\nencoding: raw\n\nabcd",
               "is a 2-D image");
  expect_error("rgb.nrrd",
               "NRRD0004\ntype: uchar\ndimension: 4\nsizes: 3 2 2 1\nkinds: RGB-color space space space\n"
               "encoding: raw\n\n" + std::string(12, 'x'),
               "not a scalar volume");
  expect_error("vector.nrrd",
               "NRRD0004\ntype: float\ndimension: 4\nsizes: 3 2 2 2\nkinds: vector space space space\n"
               "endian: little\nencoding: raw\n\n" + std::string(96, '\0'),
               "not a scalar volume");
  expect_error("time.nrrd",
               "NRRD0004\ntype: uchar\ndimension: 4\nsizes: 2 2 2 2\nencoding: raw\n\n" + std::string(16, 'x'),
               "is a 4-D image");
  expect_error("garbage.nrrd", std::string("\x89PNG\r\n\x1a\n garbage bytes \x01\x02\x03", 23), "not a NRRD file");
  expect_error("garbage2.nrrd", "NRRD0004\n\x01\x02\xff\xfe\n\n", "");
  expect_error("empty.nrrd", "", "empty");
  expect_error("nosizes.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nencoding: raw\n\nabcd", "sizes");
  CHECK_THROWS_AS(read_nrrd(stdin_input("")), isotet::FormatError);
  CHECK_THROWS_AS(read_nrrd(stdin_input("NRRD0004\ngarbage\n\n")), isotet::FormatError);
}

TEST_CASE("nrrd: NaN in a float volume reads, and Volume::validate rejects it") {
  const float values[8] = {0, 1, std::numeric_limits<float>::quiet_NaN(), 3, 4, 5, 6, 7};
  const std::string bytes = "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nendian: little\nencoding: raw\n\n" +
                            std::string(reinterpret_cast<const char*>(values), sizeof values);
  const Volume v = read_nrrd(stdin_input(bytes));
  CHECK(std::isnan(v.values[2]));
  CHECK(v.values[7] == 7);
  CHECK_THROWS_AS(v.validate("nan.nrrd"), isotet::InputError);
}

TEST_CASE("nrrd: the registry reads and writes .nrrd and .nhdr by extension") {
  TempDir dir;
  const Volume v = sample_volume(ScalarType::UInt16, 0, 65535);
  isotet::formats::write_volume(dir.file("r.nrrd"), v);
  const Volume back = isotet::formats::read_volume(dir.file("r.nrrd"));
  CHECK(back.values == v.values);
  CHECK(back.type == ScalarType::UInt16);
  CHECK(file_bytes(dir.file("r.nrrd")).find("encoding: gzip") != std::string::npos);
  write_bytes(dir.file("d.raw"), raw_bytes<float>({1, 2, 3, 4, 5, 6, 7, 8}));
  write_bytes(dir.file("d.nhdr"),
              "NRRD0005\ntype: float\ndimension: 3\nsizes: 2 2 2\nendian: little\nencoding: raw\ndata file: d.raw\n");
  const Volume d = isotet::formats::read_volume(dir.file("d.nhdr"));
  CHECK(d.values == std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8});
  CHECK(d.type == ScalarType::Float32);
}

TEST_CASE("nrrd: a failed write leaves no file behind") {
  TempDir dir;
  const Volume v = sample_volume(ScalarType::UInt8, 0, 255);
  CHECK_THROWS_AS(write_nrrd(dir.file("missing-folder/x.nrrd"), v, true), isotet::IoError);
  Volume bad = v;
  bad.values.pop_back();
  CHECK_THROWS_AS(write_nrrd(dir.file("bad.nrrd"), bad, true), isotet::InputError);
  CHECK(access(dir.file("bad.nrrd").c_str(), F_OK) != 0);
  CHECK(std::system(("test -z \"$(ls -A '" + dir.path + "')\"").c_str()) == 0);
}

TEST_CASE("nrrd: writing to - sends the file to stdout") {
  TempDir dir;
  const Volume v = sample_volume(ScalarType::Int16, -300, 300);
  const std::string bytes = capture_stdout(dir.file("stdout.bin"), [&] { write_nrrd("-", v, true); });
  CHECK(bytes.compare(0, 7, "NRRD000") == 0);
  const Volume back = read_nrrd(stdin_input(bytes));
  CHECK(back.values == v.values);
  CHECK(back.grid.origin == v.grid.origin);
}
