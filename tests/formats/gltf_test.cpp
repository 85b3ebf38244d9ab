#include "formats/gltf.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>

#include "formats/input_file.h"
#include "lib/core/error.h"

#include "tests/test_support.h"

using isotet::TriMesh;
using isotet::formats::InputFile;
using isotet::formats::read_gltf;
using isotet::formats::write_gltf;
using nlohmann::json;

namespace {

namespace fs = std::filesystem;
using isotet::test::file_bytes;

// NAME in a scratch folder per process (tests/test_support.h), removed at exit.
fs::path scratch(const std::string& name) {
  static const isotet::test::TempDir dir("gltf-test");
  return fs::path(dir.path) / name;
}

InputFile from_bytes(const std::string& bytes, const std::string& name) { return InputFile{name, name, bytes}; }

std::string base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t n = std::uint32_t(static_cast<unsigned char>(bytes[i])) << 16;
    if (i + 1 < bytes.size()) n |= std::uint32_t(static_cast<unsigned char>(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) n |= std::uint32_t(static_cast<unsigned char>(bytes[i + 2]));
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? k[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? k[n & 63] : '=';
  }
  return out;
}

template <typename T>
void append(std::string& buffer, const std::vector<T>& values) {
  buffer.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

// A glTF with one triangle (1,0,0),(0,1,0),(0,0,1) as mesh 0: positions, then uint16 indices.
json one_triangle_gltf(const std::vector<std::uint16_t>& indices = {0, 1, 2}) {
  std::string buffer;
  append(buffer, std::vector<float>{1, 0, 0, 0, 1, 0, 0, 0, 1});
  append(buffer, indices);
  json j;
  j["asset"] = {{"version", "2.0"}};
  j["scene"] = 0;
  j["scenes"] = json::array({{{"nodes", {0}}}});
  j["nodes"] = json::array({{{"mesh", 0}}});
  j["meshes"] = json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}})}}});
  j["buffers"] = json::array(
      {{{"uri", "data:application/octet-stream;base64," + base64(buffer)}, {"byteLength", buffer.size()}}});
  j["bufferViews"] = json::array({{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
                                  {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 2 * indices.size()}}});
  j["accessors"] = json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
                                {{"bufferView", 1}, {"componentType", 5123}, {"count", indices.size()}, {"type", "SCALAR"}}});
  return j;
}

// A closed tetrahedron with coordinates that are not exact in float.
TriMesh tetrahedron() {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0.1, 1.0 / 3.0, 0}, {0.2, 0.3, 0.7}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  return m;
}

void check_same(const TriMesh& a, const TriMesh& b) {
  REQUIRE(a.vertices.size() == b.vertices.size());
  for (std::size_t v = 0; v < a.vertices.size(); ++v) CHECK((a.vertices[v] - b.vertices[v]).norm() <= 1e-7);
  CHECK(a.triangles == b.triangles);
}

}  // namespace

TEST_CASE("gltf: .gltf round trip keeps positions (float) and triangles, JSON has the required fields") {
  const TriMesh m = tetrahedron();
  const fs::path path = scratch("tet.gltf");
  write_gltf(path.string(), m, false);
  check_same(m, read_gltf(isotet::formats::read_input(path.string())));
  const json j = json::parse(file_bytes(path));
  CHECK(j["asset"]["version"] == "2.0");
  CHECK(j["asset"]["generator"] == "isotet");
  CHECK(j["buffers"][0]["uri"].get<std::string>().rfind("data:application/octet-stream;base64,", 0) == 0);
  const json& primitive = j["meshes"][0]["primitives"][0];
  CHECK(primitive["mode"] == 4);
  const json& position = j["accessors"][primitive["attributes"]["POSITION"].get<int>()];
  CHECK(position["count"] == 4);
  CHECK(position["min"] == json::array({0.0, 0.0, 0.0}));
  CHECK(position["max"][0].get<double>() == double(1.0f));
  CHECK(position["max"][1].get<double>() == double(float(1.0 / 3.0)));
  CHECK(position["max"][2].get<double>() == double(0.7f));
  CHECK(j["accessors"][primitive["indices"].get<int>()]["componentType"] == 5125);
  CHECK(j["accessors"][primitive["attributes"]["NORMAL"].get<int>()]["type"] == "VEC3");
}

TEST_CASE("gltf: .glb round trip, the GLB header length matches the file and the normals are unit") {
  const TriMesh m = tetrahedron();
  const fs::path path = scratch("tet.glb");
  write_gltf(path.string(), m, true);
  const std::string bytes = file_bytes(path);
  REQUIRE(bytes.size() >= 20);
  CHECK(bytes.compare(0, 4, "glTF") == 0);
  std::uint32_t version, length, json_length;
  std::memcpy(&version, bytes.data() + 4, 4);
  std::memcpy(&length, bytes.data() + 8, 4);
  std::memcpy(&json_length, bytes.data() + 12, 4);
  CHECK(version == 2);
  CHECK(length == bytes.size());
  CHECK(bytes.size() % 4 == 0);
  check_same(m, read_gltf(from_bytes(bytes, "tet.glb")));
  // NORMAL: vertex 0 of the tetrahedron touches faces with normals -z, -y and the slanted
  // face (0,3,2); check the stored normals are unit vectors pointing away from the centroid.
  const json j = json::parse(bytes.substr(20, json_length));
  const json& normal = j["accessors"][j["meshes"][0]["primitives"][0]["attributes"]["NORMAL"].get<int>()];
  const json& view = j["bufferViews"][normal["bufferView"].get<int>()];
  const std::size_t bin = 20 + json_length + 8;
  const Eigen::Vector3d centroid = (m.vertices[0] + m.vertices[1] + m.vertices[2] + m.vertices[3]) / 4;
  for (int v = 0; v < 4; ++v) {
    float n[3];
    std::memcpy(n, bytes.data() + bin + view.value("byteOffset", 0) + normal.value("byteOffset", 0) + 12 * v, 12);
    const Eigen::Vector3d nd(n[0], n[1], n[2]);
    CHECK(nd.norm() == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(nd.dot(m.vertices[v] - centroid) > 0);
  }
}

TEST_CASE("gltf: node transforms (TRS, matrix, hierarchy) of the default scene are applied") {
  json j = one_triangle_gltf();
  // Scene 1 is the default: node 0 (translate 10 x, scale 2) has child node 1 (90 degrees about
  // z) with the mesh; node 2 (matrix: translate 5 z) instances the mesh again. Node 3 and scene 0
  // are not part of the default scene.
  j["scene"] = 1;
  j["scenes"] = json::array({{{"nodes", {3}}}, {{"nodes", {0, 2}}}});
  j["nodes"] = json::array({{{"translation", {10, 0, 0}}, {"scale", {2, 2, 2}}, {"children", {1}}},
                            {{"rotation", {0, 0, std::sqrt(0.5), std::sqrt(0.5)}}, {"mesh", 0}},
                            {{"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1}}, {"mesh", 0}},
                            {{"translation", {100, 100, 100}}, {"mesh", 0}}});
  const TriMesh m = read_gltf(from_bytes(j.dump(), "nodes.gltf"));
  REQUIRE(m.vertices.size() == 6);
  const Eigen::Vector3d expected[6] = {{10, 2, 0}, {8, 0, 0}, {10, 0, 2}, {1, 0, 5}, {0, 1, 5}, {0, 0, 6}};
  for (int v = 0; v < 6; ++v) {
    CAPTURE(v);
    CHECK((m.vertices[v] - expected[v]).norm() < 1e-6);
  }
  CHECK(m.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}, {3, 4, 5}});
}

TEST_CASE("gltf: unindexed, uint8-indexed and non-triangle primitives") {
  json j = one_triangle_gltf();
  json& primitives = j["meshes"][0]["primitives"];
  primitives[0].erase("indices");                                                            // sequential
  primitives.push_back({{"attributes", {{"POSITION", 0}}}, {"indices", 2}, {"mode", 4}});    // uint8 indices
  primitives.push_back({{"attributes", {{"POSITION", 0}}}, {"indices", 1}, {"mode", 1}});    // lines: skipped
  std::string buffer;
  append(buffer, std::vector<float>{1, 0, 0, 0, 1, 0, 0, 0, 1});
  append(buffer, std::vector<std::uint16_t>{0, 1, 2});
  append(buffer, std::vector<std::uint8_t>{2, 1, 0});
  j["buffers"][0] = {{"uri", "data:application/octet-stream;base64," + base64(buffer)}, {"byteLength", buffer.size()}};
  j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 42}, {"byteLength", 3}});
  j["accessors"].push_back({{"bufferView", 2}, {"componentType", 5121}, {"count", 3}, {"type", "SCALAR"}});
  const TriMesh m = read_gltf(from_bytes(j.dump(), "prims.gltf"));
  CHECK(m.vertices.size() == 6);
  CHECK(m.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}, {5, 4, 3}});
}

TEST_CASE("gltf: an index outside the primitive's vertices is a FormatError") {
  const json j = one_triangle_gltf({0, 1, 5});
  CHECK_THROWS_WITH_AS(read_gltf(from_bytes(j.dump(), "bad.gltf")),
                       "bad.gltf: mesh 0 primitive 0: index 2 refers to vertex 5, outside 0..3-1", isotet::FormatError);
}

TEST_CASE("gltf: an accessor reaching past its buffer and a node cycle are FormatErrors") {
  json j = one_triangle_gltf();
  j["accessors"][0]["count"] = 1000;
  CHECK_THROWS_AS(read_gltf(from_bytes(j.dump(), "long.gltf")), isotet::FormatError);
  json k = one_triangle_gltf();
  k["nodes"] = json::array({{{"mesh", 0}, {"children", {1}}}, {{"children", {0}}}});
  CHECK_THROWS_AS(read_gltf(from_bytes(k.dump(), "cycle.gltf")), isotet::FormatError);
}

TEST_CASE("gltf: garbage, truncated and empty inputs are FormatErrors naming the file") {
  for (const std::string& bytes : {std::string("{ this is not json"), std::string("glTF\x02\0\0\0garbage", 15),
                                  std::string("\x01\x02\x03 junk")}) {
    try {
      read_gltf(from_bytes(bytes, "junk.gltf"));
      FAIL("garbage accepted");
    } catch (const isotet::FormatError& e) {
      CHECK(std::string(e.what()).rfind("junk.gltf: ", 0) == 0);
    }
  }
  const fs::path path = scratch("cut.glb");
  write_gltf(path.string(), tetrahedron(), true);
  const std::string whole = file_bytes(path);
  CHECK_THROWS_AS(read_gltf(from_bytes(whole.substr(0, whole.size() - 8), "cut.glb")), isotet::FormatError);
  CHECK_THROWS_WITH_AS(read_gltf(from_bytes("", "empty.glb")), "empty.glb: file is empty", isotet::FormatError);
}

TEST_CASE("gltf: writing an empty surface is refused and leaves no file") {
  const fs::path path = scratch("empty.glb");
  CHECK_THROWS_AS(write_gltf(path.string(), TriMesh{}, true), isotet::InputError);
  CHECK_FALSE(fs::exists(path));
}

TEST_CASE("gltf: several named parts: one mesh and one node each, read back as their union") {
  TriMesh moved = tetrahedron();
  for (auto& v : moved.vertices) v.x() += 5;
  const fs::path path = scratch("parts.gltf");
  write_gltf(path.string(), {{"liver", tetrahedron()}, {"region_7", moved}}, false);
  const json j = json::parse(file_bytes(path));
  REQUIRE(j["nodes"].size() == 2);
  CHECK(j["nodes"][0]["name"] == "liver");
  CHECK(j["nodes"][1]["name"] == "region_7");
  CHECK(j["nodes"][1]["mesh"] == 1);
  CHECK(j["meshes"][1]["name"] == "region_7");
  CHECK(j["scenes"][0]["nodes"] == json::array({0, 1}));
  const TriMesh back = read_gltf(isotet::formats::read_input(path.string()));
  REQUIRE(back.triangles.size() == 2 * tetrahedron().triangles.size());
  REQUIRE(back.vertices.size() == 2 * tetrahedron().vertices.size());
  CHECK(back.vertices[4].x() == doctest::Approx(moved.vertices[0].x()));
  CHECK(back.triangles[4][0] == tetrahedron().triangles[0][0] + 4);
  CHECK_THROWS_AS(write_gltf(scratch("none.glb").string(), std::vector<isotet::formats::NamedSurface>{}, true), isotet::InputError);
}
