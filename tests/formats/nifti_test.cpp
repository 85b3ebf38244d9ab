#include "formats/nifti.h"

#include <doctest/doctest.h>
#include <nifti/nifti1.h>
#include <nifti/nifti2.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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
using isotet::formats::read_nifti;
using isotet::formats::write_nifti;

namespace {

using isotet::test::capture_stdout;
using isotet::test::file_bytes;
using isotet::test::first_message;
using isotet::test::stdin_input;
using isotet::test::write_bytes;

struct TempDir : isotet::test::TempDir {
  TempDir() : isotet::test::TempDir("nifti-test") {}
};


// A hand-built NIfTI-1 single file: fields placed at their offsets, in either byte order.
class Nifti1Bytes {
 public:
  explicit Nifti1Bytes(bool big_endian) : big_(big_endian), header_(352, '\0') {
    put<std::int32_t>(offsetof(nifti_1_header, sizeof_hdr), 348);
    put<float>(offsetof(nifti_1_header, vox_offset), 352);
    std::memcpy(&header_[offsetof(nifti_1_header, magic)], "n+1", 4);
    put<std::int8_t>(offsetof(nifti_1_header, xyzt_units), NIFTI_UNITS_MM);
  }
  template <typename T>
  void put(std::size_t offset, T value) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    if (big_) std::reverse(bytes, bytes + sizeof(T));
    std::memcpy(&header_[offset], bytes, sizeof(T));
  }
  void dims(std::vector<int> sizes) {
    put<std::int16_t>(offsetof(nifti_1_header, dim), std::int16_t(sizes.size()));
    for (std::size_t d = 0; d < 7; ++d)
      put<std::int16_t>(offsetof(nifti_1_header, dim) + 2 * (d + 1), std::int16_t(d < sizes.size() ? sizes[d] : 1));
  }
  void datatype(int code, int bits) {
    put<std::int16_t>(offsetof(nifti_1_header, datatype), std::int16_t(code));
    put<std::int16_t>(offsetof(nifti_1_header, bitpix), std::int16_t(bits));
  }
  void pixdim(float qfac, float dx, float dy, float dz) {
    const float values[4] = {qfac, dx, dy, dz};
    for (int d = 0; d < 4; ++d) put<float>(offsetof(nifti_1_header, pixdim) + 4 * std::size_t(d), values[d]);
  }
  void sform(int code, const float rows[3][4]) {
    put<std::int16_t>(offsetof(nifti_1_header, sform_code), std::int16_t(code));
    for (int c = 0; c < 4; ++c) {
      put<float>(offsetof(nifti_1_header, srow_x) + 4 * std::size_t(c), rows[0][c]);
      put<float>(offsetof(nifti_1_header, srow_y) + 4 * std::size_t(c), rows[1][c]);
      put<float>(offsetof(nifti_1_header, srow_z) + 4 * std::size_t(c), rows[2][c]);
    }
  }
  void qform(int code, float b, float c, float d, float x, float y, float z) {
    put<std::int16_t>(offsetof(nifti_1_header, qform_code), std::int16_t(code));
    put<float>(offsetof(nifti_1_header, quatern_b), b);
    put<float>(offsetof(nifti_1_header, quatern_c), c);
    put<float>(offsetof(nifti_1_header, quatern_d), d);
    put<float>(offsetof(nifti_1_header, qoffset_x), x);
    put<float>(offsetof(nifti_1_header, qoffset_y), y);
    put<float>(offsetof(nifti_1_header, qoffset_z), z);
  }
  void scaling(float slope, float inter) {
    put<float>(offsetof(nifti_1_header, scl_slope), slope);
    put<float>(offsetof(nifti_1_header, scl_inter), inter);
  }
  template <typename T>
  void samples(const std::vector<double>& values) {
    data_.clear();
    for (const double v : values) {
      char bytes[sizeof(T)];
      const T t = T(v);
      std::memcpy(bytes, &t, sizeof(T));
      if (big_) std::reverse(bytes, bytes + sizeof(T));
      data_.append(bytes, sizeof(T));
    }
  }
  std::string bytes() const { return header_ + data_; }

 private:
  bool big_;
  std::string header_;
  std::string data_;
};

// A 2x2x2 uint8 image with sform = diag(2,3,4) and origin (-1,-2,-3).
Nifti1Bytes small_uint8(bool big_endian = false) {
  Nifti1Bytes nii(big_endian);
  nii.dims({2, 2, 2});
  nii.datatype(DT_UINT8, 8);
  nii.pixdim(1, 2, 3, 4);
  const float rows[3][4] = {{2, 0, 0, -1}, {0, 3, 0, -2}, {0, 0, 4, -3}};
  nii.sform(NIFTI_XFORM_SCANNER_ANAT, rows);
  nii.samples<std::uint8_t>({0, 1, 2, 3, 4, 5, 6, 7});
  return nii;
}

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

}  // namespace

TEST_CASE("nifti: every sample type survives a .nii and a .nii.gz round trip exactly") {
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
  for (const char* extension : {".nii", ".nii.gz"}) {
    for (const Case& c : cases) {
      CAPTURE(extension);
      CAPTURE(isotet::scalar_type_name(c.type));
      const Volume original = sample_volume(c.type, c.lo, c.hi);
      const std::string path = dir.file(std::string(isotet::scalar_type_name(c.type)) + extension);
      write_nifti(path, original);
      const Volume back = read_nifti(read_input(path));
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
  const std::string gz = file_bytes(dir.file("int16.nii.gz"));
  CHECK((gz.size() > 2 && std::uint8_t(gz[0]) == 0x1f && std::uint8_t(gz[1]) == 0x8b));
  const std::string plain = file_bytes(dir.file("int16.nii"));
  REQUIRE(plain.size() == 352 + 60 * 2);
  CHECK(plain.compare(344, 4, std::string("n+1\0", 4)) == 0);
}

TEST_CASE("nifti: the writer sets sform and qform code 1, pixdim and mm units") {
  TempDir dir;
  const Volume v = sample_volume(ScalarType::Int16, 0, 1);
  write_nifti(dir.file("h.nii"), v);
  const std::string bytes = file_bytes(dir.file("h.nii"));
  auto get_short = [&](std::size_t offset) {
    std::int16_t s;
    std::memcpy(&s, &bytes[offset], 2);
    return s;
  };
  auto get_float = [&](std::size_t offset) {
    float f;
    std::memcpy(&f, &bytes[offset], 4);
    return f;
  };
  CHECK(get_short(offsetof(nifti_1_header, sform_code)) == 1);
  CHECK(get_short(offsetof(nifti_1_header, qform_code)) == 1);
  CHECK(get_short(offsetof(nifti_1_header, datatype)) == DT_INT16);
  CHECK(get_float(offsetof(nifti_1_header, pixdim) + 4) == 0.5f);
  CHECK(get_float(offsetof(nifti_1_header, pixdim) + 8) == 1.25f);
  CHECK(get_float(offsetof(nifti_1_header, pixdim) + 12) == 2.0f);
  CHECK(get_float(offsetof(nifti_1_header, srow_x) + 12) == 10.5f);
  CHECK(get_float(offsetof(nifti_1_header, qoffset_y)) == -20.25f);
  CHECK((bytes[offsetof(nifti_1_header, xyzt_units)] & 7) == NIFTI_UNITS_MM);
}

TEST_CASE("nifti: oblique directions survive a round trip through sform and qform") {
  TempDir dir;
  Volume v = sample_volume(ScalarType::Float32, 0, 1);
  const double c = std::cos(0.4), s = std::sin(0.4);
  v.grid.directions << c, 0, s, 0, 1, 0, -s, 0, c;
  v.grid.spacing = Eigen::Vector3d(0.75, 1.5, 2.25);
  write_nifti(dir.file("o.nii.gz"), v);
  const Volume back = read_nifti(read_input(dir.file("o.nii.gz")));
  CHECK((back.grid.directions - v.grid.directions).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((back.grid.spacing - v.grid.spacing).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((back.grid.origin - v.grid.origin).cwiseAbs().maxCoeff() < 1e-5);
  CHECK((back.grid.world(2, 3, 4) - v.grid.world(2, 3, 4)).norm() < 1e-5);
  // Zero the sform code: the qform alone gives the same grid.
  std::string bytes = file_bytes(dir.file("o.nii.gz"));
  write_nifti(dir.file("o.nii"), v);
  bytes = file_bytes(dir.file("o.nii"));
  const std::int16_t zero = 0;
  std::memcpy(&bytes[offsetof(nifti_1_header, sform_code)], &zero, 2);
  const Volume q = read_nifti(stdin_input(bytes));
  CHECK((q.grid.directions - v.grid.directions).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((q.grid.spacing - v.grid.spacing).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((q.grid.origin - v.grid.origin).cwiseAbs().maxCoeff() < 1e-5);
}

TEST_CASE("nifti: sform wins over qform, qform over pixdim, world of a voxel") {
  // sform only.
  Nifti1Bytes nii = small_uint8();
  Volume v = read_nifti(stdin_input(nii.bytes()));
  CHECK(v.type == ScalarType::UInt8);
  CHECK(v.values == std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7});
  CHECK(v.grid.spacing == Eigen::Vector3d(2, 3, 4));
  CHECK(v.grid.origin == Eigen::Vector3d(-1, -2, -3));
  CHECK(v.grid.directions == Eigen::Matrix3d::Identity());
  CHECK(v.grid.world(1, 1, 1) == Eigen::Vector3d(1, 1, 1));
  // A qform rotating 90 degrees about z (b = c = 0, d = sin 45): sform still wins.
  const float d = float(std::sqrt(0.5));
  nii.qform(NIFTI_XFORM_SCANNER_ANAT, 0, 0, d, 7, 8, 9);
  v = read_nifti(stdin_input(nii.bytes()));
  CHECK(v.grid.origin == Eigen::Vector3d(-1, -2, -3));
  // Without the sform the qform counts: i -> +y, j -> -x.
  const float none[3][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}};
  nii.sform(0, none);
  v = read_nifti(stdin_input(nii.bytes()));
  CHECK(v.grid.origin == Eigen::Vector3d(7, 8, 9));
  CHECK((v.grid.spacing - Eigen::Vector3d(2, 3, 4)).cwiseAbs().maxCoeff() < 1e-6);
  Eigen::Matrix3d rotation;
  rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  CHECK((v.grid.directions - rotation).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((v.grid.world(1, 1, 1) - Eigen::Vector3d(4, 10, 13)).norm() < 1e-5);
  // Neither: diag(pixdim), origin 0.
  nii.qform(0, 0, 0, 0, 0, 0, 0);
  v = read_nifti(stdin_input(nii.bytes()));
  CHECK(v.grid.origin == Eigen::Vector3d::Zero());
  CHECK(v.grid.spacing == Eigen::Vector3d(2, 3, 4));
  CHECK(v.grid.directions == Eigen::Matrix3d::Identity());
}

TEST_CASE("nifti: a big-endian file written by hand reads correctly") {
  Nifti1Bytes nii(true);
  nii.dims({3, 2, 1});
  nii.datatype(DT_INT16, 16);
  nii.pixdim(1, 0.5f, 1, 2);
  nii.samples<std::int16_t>({1, -2, 300, -32768, 32767, 256});
  const std::string bytes = nii.bytes();
  CHECK(bytes.compare(0, 4, std::string("\0\0\x01\x5c", 4)) == 0);  // 348 big-endian
  const Volume v = read_nifti(stdin_input(bytes));
  CHECK(v.grid.size == std::array<int, 3>{3, 2, 1});
  CHECK(v.values == std::vector<double>{1, -2, 300, -32768, 32767, 256});
  CHECK(v.grid.spacing == Eigen::Vector3d(0.5, 1, 2));
  // Float64 big-endian too.
  Nifti1Bytes f(true);
  f.dims({2, 1, 1});
  f.datatype(DT_FLOAT64, 64);
  f.pixdim(1, 1, 1, 1);
  f.samples<double>({0.1, -1e300});
  CHECK(read_nifti(stdin_input(f.bytes())).values == std::vector<double>{0.1, -1e300});
}

TEST_CASE("nifti: scl_slope and scl_inter are applied unless slope is 0 or (1, 0)") {
  Nifti1Bytes nii = small_uint8();
  nii.scaling(0.5f, 10.0f);
  Volume v = read_nifti(stdin_input(nii.bytes()));
  CHECK(v.values == std::vector<double>{10, 10.5, 11, 11.5, 12, 12.5, 13, 13.5});
  CHECK(v.type == ScalarType::Float32);
  nii.scaling(0.0f, 10.0f);
  v = read_nifti(stdin_input(nii.bytes()));
  CHECK(v.values == std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7});
  CHECK(v.type == ScalarType::UInt8);
  nii.scaling(1.0f, 0.0f);
  CHECK(read_nifti(stdin_input(nii.bytes())).type == ScalarType::UInt8);
}

TEST_CASE("nifti: 4-D and 5-D with trailing size 1 are read, real 4-D and 2-D images are rejected") {
  Nifti1Bytes nii = small_uint8();
  nii.dims({2, 2, 2, 1, 1});
  CHECK(read_nifti(stdin_input(nii.bytes())).values.size() == 8);
  nii.dims({2, 2, 2, 1});
  CHECK(read_nifti(stdin_input(nii.bytes())).grid.size == std::array<int, 3>{2, 2, 2});
  nii.dims({2, 2, 1, 2});
  nii.samples<std::uint8_t>({0, 1, 2, 3, 4, 5, 6, 7});
  std::string message = first_message([&] { read_nifti(stdin_input(nii.bytes())); });
  CHECK(message == "<stdin>: is a 4-D image (sizes 2x2x1x2); only single 3-D volumes are read");
  nii.dims({4, 2});
  message = first_message([&] { read_nifti(stdin_input(nii.bytes())); });
  CHECK(message == "<stdin>: is a 2-D image (sizes 4x2), not a 3-D volume");
  nii.dims({2, 2, 2, 1, 2});
  CHECK_THROWS_AS(read_nifti(stdin_input(nii.bytes())), isotet::FormatError);
}

TEST_CASE("nifti: malformed files are rejected with the file name") {
  TempDir dir;
  auto expect_error = [&](const std::string& name, const std::string& bytes, const std::string& part) {
    CAPTURE(name);
    write_bytes(dir.file(name), bytes);
    const std::string message = first_message([&] { read_nifti(read_input(dir.file(name))); });
    CAPTURE(message);
    CHECK(message.find(dir.file(name) + ": ") == 0);
    CHECK(message.find(part) != std::string::npos);
    CHECK_THROWS_AS(read_nifti(read_input(dir.file(name))), isotet::FormatError);
  };
  std::string full = small_uint8().bytes();
  expect_error("trunc.nii", full.substr(0, full.size() - 1), "truncated");
  expect_error("header-only.nii", full.substr(0, 348), "");
  expect_error("empty.nii", "", "empty");
  expect_error("short.nii", "not a nifti file", "too short");
  std::string garbage(2000, '\0');
  for (std::size_t n = 0; n < garbage.size(); ++n) garbage[n] = char((n * 7919 + 13) % 251);
  expect_error("garbage.nii", garbage, "not a readable NIfTI file");
  Nifti1Bytes rgb = small_uint8();
  rgb.datatype(DT_RGB24, 24);
  rgb.samples<std::uint8_t>(std::vector<double>(24, 1));
  expect_error("rgb.nii", rgb.bytes(), "unsupported datatype 128 (RGB24)");
  Nifti1Bytes complex = small_uint8();
  complex.datatype(DT_COMPLEX64, 64);
  complex.samples<double>(std::vector<double>(8, 1));
  expect_error("complex.nii", complex.bytes(), "unsupported datatype 32 (COMPLEX64)");
  // Stdin and names niftilib would not accept (copied to a temp file) report the same way.
  CHECK(first_message([&] { read_nifti(stdin_input(full.substr(0, full.size() - 3))); }).find("<stdin>: truncated") == 0);
  write_bytes(dir.file("odd-name.data"), full.substr(0, full.size() - 2));
  CHECK(first_message([&] { read_nifti(read_input(dir.file("odd-name.data"))); })
            .find(dir.file("odd-name.data") + ": truncated") == 0);
}

TEST_CASE("nifti: truncated gzip data is rejected with the file name") {
  TempDir dir;
  Volume v = sample_volume(ScalarType::Float64, 0, 1);
  for (std::size_t n = 0; n < v.values.size(); ++n) v.values[n] = std::sin(double(n) * 1.7);
  write_nifti(dir.file("full.nii.gz"), v);
  std::string bytes = file_bytes(dir.file("full.nii.gz"));
  for (const std::size_t cut : {std::size_t(100), bytes.size() - 200}) {
    CAPTURE(cut);
    write_bytes(dir.file("cut.nii.gz"), bytes.substr(0, bytes.size() - cut));
    const std::string message = first_message([&] { read_nifti(read_input(dir.file("cut.nii.gz"))); });
    CAPTURE(message);
    CHECK(message.find(dir.file("cut.nii.gz") + ": ") == 0);
    CHECK_THROWS_AS(read_nifti(read_input(dir.file("cut.nii.gz"))), isotet::FormatError);
  }
}

TEST_CASE("nifti: huge declared sizes are refused before allocation (NIfTI-2 header)") {
  // A NIfTI-2 header for 100000^3 int16 followed by a few bytes.
  std::string header(544, '\0');
  auto put = [&](std::size_t offset, auto value) { std::memcpy(&header[offset], &value, sizeof value); };
  put(offsetof(nifti_2_header, sizeof_hdr), std::int32_t(540));
  std::memcpy(&header[offsetof(nifti_2_header, magic)], "n+2\0\r\n\032\n", 8);
  put(offsetof(nifti_2_header, datatype), std::int16_t(DT_INT16));
  put(offsetof(nifti_2_header, bitpix), std::int16_t(16));
  const std::int64_t dims[8] = {3, 100000, 100000, 100000, 1, 1, 1, 1};
  std::memcpy(&header[offsetof(nifti_2_header, dim)], dims, sizeof dims);
  const double pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  std::memcpy(&header[offsetof(nifti_2_header, pixdim)], pixdim, sizeof pixdim);
  put(offsetof(nifti_2_header, vox_offset), std::int64_t(544));
  put(offsetof(nifti_2_header, scl_slope), double(1));
  const auto start = std::chrono::steady_clock::now();
  const std::string message = first_message([&] { read_nifti(stdin_input(header + "0123456789")); });
  CHECK(message.find("<stdin>: a 100000x100000x100000 int16 volume would need") == 0);
  CHECK_THROWS_AS(read_nifti(stdin_input(header + "0123456789")), isotet::ResourceError);
  // Within memory but beyond the bytes present: truncated, before allocating.
  const std::int64_t medium[8] = {3, 1000, 1000, 500, 1, 1, 1, 1};
  std::memcpy(&header[offsetof(nifti_2_header, dim)], medium, sizeof medium);
  CHECK(first_message([&] { read_nifti(stdin_input(header + "0123456789")); }).find("<stdin>: truncated") == 0);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(2));
  // And a small valid NIfTI-2 file reads.
  const std::int64_t small[8] = {3, 2, 1, 1, 1, 1, 1, 1};
  std::memcpy(&header[offsetof(nifti_2_header, dim)], small, sizeof small);
  const std::int16_t samples[2] = {-5, 6};
  const Volume v = read_nifti(stdin_input(header + std::string(reinterpret_cast<const char*>(samples), 4)));
  CHECK(v.values == std::vector<double>{-5, 6});
  CHECK(v.type == ScalarType::Int16);
}

TEST_CASE("nifti: NaN in a float volume reads, and Volume::validate rejects it") {
  Nifti1Bytes nii = small_uint8();
  nii.datatype(DT_FLOAT32, 32);
  nii.samples<float>({0, 1, std::numeric_limits<float>::quiet_NaN(), 3, INFINITY, 5, 6, 7});
  const Volume v = read_nifti(stdin_input(nii.bytes()));
  CHECK(std::isnan(v.values[2]));
  CHECK(v.values[4] == INFINITY);
  CHECK(v.values[7] == 7);
  CHECK_THROWS_AS(v.validate("nan.nii"), isotet::InputError);
}

TEST_CASE("nifti: stdin bytes, plain and gzip, read like the file") {
  TempDir dir;
  const Volume v = sample_volume(ScalarType::UInt16, 0, 65535);
  write_nifti(dir.file("s.nii"), v);
  write_nifti(dir.file("s.nii.gz"), v);
  CHECK(read_nifti(stdin_input(file_bytes(dir.file("s.nii")))).values == v.values);
  CHECK(read_nifti(stdin_input(file_bytes(dir.file("s.nii.gz")))).values == v.values);
}

TEST_CASE("nifti: the registry reads and writes .nii and .nii.gz by extension") {
  TempDir dir;
  const Volume v = sample_volume(ScalarType::Int32, -100, 100);
  for (const char* name : {"r.nii", "r.nii.gz"}) {
    CAPTURE(name);
    isotet::formats::write_volume(dir.file(name), v);
    const Volume back = isotet::formats::read_volume(dir.file(name));
    CHECK(back.values == v.values);
    CHECK(back.type == ScalarType::Int32);
    CHECK(back.grid.origin == v.grid.origin);
  }
  const std::string gz = file_bytes(dir.file("r.nii.gz"));
  CHECK(std::uint8_t(gz[0]) == 0x1f);
  CHECK(file_bytes(dir.file("r.nii")).size() == 352 + 60 * 4);
}

TEST_CASE("nifti: a failed write leaves no file behind") {
  TempDir dir;
  const Volume v = sample_volume(ScalarType::UInt8, 0, 255);
  CHECK_THROWS_AS(write_nifti(dir.file("missing-folder/x.nii"), v), isotet::IoError);
  Volume bad = v;
  bad.values.pop_back();
  CHECK_THROWS_AS(write_nifti(dir.file("bad.nii.gz"), bad), isotet::InputError);
  CHECK(std::system(("test -z \"$(ls -A '" + dir.path + "')\"").c_str()) == 0);
}

TEST_CASE("nifti: the MNI152 brain mask reads as 182x218x182 int16 with 1950961 ones") {
  const std::string path = isotet::test::shared_data_or_skip("brain/fsl_mni152/MNI152_T1_1mm_brain_mask.nii.gz");
  if (path.empty()) return;
  const Volume v = isotet::formats::read_volume(path);
  CHECK(v.grid.size == std::array<int, 3>{182, 218, 182});
  CHECK(v.type == ScalarType::Int16);
  std::size_t ones = 0, others = 0;
  for (const double value : v.values) {
    ones += value == 1.0;
    others += value != 1.0 && value != 0.0;
  }
  CHECK(ones == 1950961);
  CHECK(others == 0);
  CHECK(v.grid.world(0, 0, 0) == Eigen::Vector3d(90, -126, -72));
  CHECK(v.grid.directions.col(0) == Eigen::Vector3d(-1, 0, 0));
  CHECK(v.grid.directions.col(1) == Eigen::Vector3d(0, 1, 0));
  CHECK(v.grid.directions.col(2) == Eigen::Vector3d(0, 0, 1));
  CHECK(v.grid.spacing == Eigen::Vector3d(1, 1, 1));
  CHECK(v.grid.world(181, 217, 181) == Eigen::Vector3d(-91, 91, 109));
  CHECK_NOTHROW(v.validate(path));
}

TEST_CASE("nifti: nii2mesh pve_1 applies scl_slope 1/255 and has an oblique orthonormal grid") {
  const std::string path = isotet::test::shared_data_or_skip("brain/nii2mesh_fast/pve_1.nii.gz");
  if (path.empty()) return;
  const Volume v = read_nifti(read_input(path));
  double lo = INFINITY, hi = -INFINITY;
  for (const double value : v.values) {
    lo = std::min(lo, value);
    hi = std::max(hi, value);
  }
  CHECK(lo >= 0);
  CHECK(hi == doctest::Approx(1.0).epsilon(1e-6));
  CHECK(hi <= 1.0 + 1e-6);
  CHECK(v.type == ScalarType::Float32);
  CHECK_FALSE(v.grid.axis_aligned());
  const Eigen::Matrix3d gram = v.grid.directions.transpose() * v.grid.directions;
  CHECK((gram - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-5);
  CHECK((v.grid.directions - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3);
  CHECK_NOTHROW(v.validate(path));
}

TEST_CASE("nifti: writing to - sends an uncompressed .nii to stdout") {
  TempDir dir;
  const Volume v = sample_volume(ScalarType::Int16, -300, 300);
  const std::string bytes = capture_stdout(dir.file("stdout.bin"), [&] { write_nifti("-", v); });
  REQUIRE(bytes.size() == 352 + 60 * 2);
  CHECK(bytes.compare(344, 4, std::string("n+1\0", 4)) == 0);
  const Volume back = read_nifti(stdin_input(bytes));
  CHECK(back.values == v.values);
  CHECK(back.grid.origin == v.grid.origin);
}

TEST_CASE("nifti: grids wider than NIfTI-1's 32767 samples are refused without output") {
  TempDir dir;
  Volume v;
  v.type = ScalarType::UInt8;
  v.grid.size = {40000, 1, 1};
  v.values.assign(40000, 0);
  const std::string message = first_message([&] { write_nifti(dir.file("wide.nii"), v); });
  CHECK(message == dir.file("wide.nii") +
                       ": a 40000x1x1 grid does not fit NIfTI-1 (at most 32767 samples per axis); write NRRD instead");
  CHECK_THROWS_AS(write_nifti(dir.file("wide.nii"), v), isotet::InputError);
  CHECK(std::system(("test -z \"$(ls -A '" + dir.path + "')\"").c_str()) == 0);
}
