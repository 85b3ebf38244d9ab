#include "lib/core/tet_mesh.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "lib/core/error.h"

using isotet::TetMesh;

namespace {

// Two positively oriented tets sharing the face (0,1,2).
TetMesh two_tets_sharing_a_face() {
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}};
  m.tets = {{0, 1, 2, 3}, {0, 2, 1, 4}};
  return m;
}

}  // namespace

TEST_CASE("tet_mesh: face table points outward for a positively oriented tet") {
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.tets = {{0, 1, 2, 3}};
  REQUIRE(isotet::signed_volume(m, 0) == doctest::Approx(1.0 / 6.0));
  const Eigen::Vector3d centroid(0.25, 0.25, 0.25);
  for (const auto& f : isotet::boundary_faces(m)) {
    const Eigen::Vector3d a = m.vertices[f[0]], b = m.vertices[f[1]], c = m.vertices[f[2]];
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    CHECK(normal.dot((a + b + c) / 3.0 - centroid) > 0);
  }
}

TEST_CASE("tet_mesh: two tets sharing a face have six boundary faces and a closed manifold boundary") {
  const TetMesh m = two_tets_sharing_a_face();
  const auto faces = isotet::boundary_faces(m);
  CHECK(faces.size() == 6);
  const auto topo = isotet::surface_topology(faces);
  CHECK(topo.closed_manifold());
  CHECK(topo.euler_characteristic == 2);
  CHECK(topo.components == 1);
  CHECK(isotet::boundary_vertices(faces).size() == 5);
  CHECK(isotet::mesh_volume(m) == doctest::Approx(2.0 / 6.0));
}

TEST_CASE("tet_mesh: two tets sharing only an edge have a non-manifold boundary") {
  TetMesh m;
  // Tets (0,1,2,3) and (0,1,4,5) share edge 0-1 only.
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}, {0, 0, -1}};
  m.tets = {{0, 1, 2, 3}, {0, 1, 4, 5}};
  REQUIRE(isotet::signed_volume(m, 0) > 0);
  REQUIRE(isotet::signed_volume(m, 1) > 0);
  const auto topo = isotet::surface_topology(isotet::boundary_faces(m));
  CHECK(topo.triangles == 8);
  CHECK(topo.nonmanifold_edges == 1);
  CHECK_FALSE(topo.closed_manifold());
}

TEST_CASE("tet_mesh: validate rejects indices out of range and NaN coordinates") {
  TetMesh m = two_tets_sharing_a_face();
  m.tets[1][3] = 7;
  CHECK_THROWS_AS(m.validate("x.vtk"), isotet::FormatError);
  m = two_tets_sharing_a_face();
  m.vertices[2].x() = std::nan("");
  CHECK_THROWS_WITH_AS(m.validate("x.vtk"), doctest::Contains("x.vtk: vertex 2"), isotet::FormatError);
  m = two_tets_sharing_a_face();
  m.tets[0] = {0, 1, 1, 3};
  CHECK_THROWS_AS(m.validate("x.vtk"), isotet::FormatError);
}

namespace {

// Reference: count every face by its sorted vertex triple; boundary faces are those seen once,
// listed in (tet, local face) order with the kTetFaces orientation.
std::vector<std::array<int, 3>> boundary_faces_by_counting(const TetMesh& m) {
  std::map<std::array<int, 3>, int> uses;
  auto key = [](std::array<int, 3> f) {
    std::sort(f.begin(), f.end());
    return f;
  };
  auto face = [&](std::size_t t, int f) {
    return std::array<int, 3>{m.tets[t][isotet::kTetFaces[f][0]], m.tets[t][isotet::kTetFaces[f][1]],
                              m.tets[t][isotet::kTetFaces[f][2]]};
  };
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int f = 0; f < 4; ++f) ++uses[key(face(t, f))];
  std::vector<std::array<int, 3>> result;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int f = 0; f < 4; ++f)
      if (uses[key(face(t, f))] == 1) result.push_back(face(t, f));
  return result;
}

// nx*ny*nz unit cubes, each split into 6 tets around its main diagonal, vertices jittered.
TetMesh cube_block(int nx, int ny, int nz, double jitter) {
  TetMesh m;
  auto id = [&](int i, int j, int k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.vertices.push_back({i + jitter * std::sin(1.0 + i * 7 + j * 3 + k), j + jitter * std::cos(2.0 + i + j * 5),
                              k + jitter * std::sin(3.0 + k * 11 + i)});
  const int paths[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (const auto& path : paths) {
          int c[3] = {i, j, k};
          std::array<int, 4> tet{};
          tet[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[path[s]];
            tet[s + 1] = id(c[0], c[1], c[2]);
          }
          m.tets.push_back(tet);
        }
  return m;
}

}  // namespace

TEST_CASE("tet_mesh: boundary_faces equals a face-counting reference, also with non-manifold and hub vertices") {
  std::vector<TetMesh> meshes = {cube_block(1, 1, 1, 0), cube_block(5, 4, 3, 0.2)};
  // Two tets sharing an edge, and a face shared by three tets (not a boundary face).
  TetMesh odd;
  odd.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}, {0, 0, -1}, {0.1, 0.1, 2}};
  odd.tets = {{0, 1, 2, 3}, {0, 1, 4, 5}, {0, 2, 1, 5}, {0, 1, 2, 6}};
  meshes.push_back(odd);
  // A fan of 200 tets around vertex 0 (a bucket larger than the quadratic-scan limit).
  TetMesh fan;
  fan.vertices.push_back({0, 0, 0});
  fan.vertices.push_back({0, 0, 1});
  fan.vertices.push_back({0, 0, -1});
  for (int k = 0; k < 100; ++k) fan.vertices.push_back({std::cos(2 * M_PI * k / 100), std::sin(2 * M_PI * k / 100), 0});
  for (int k = 0; k < 100; ++k) {
    fan.tets.push_back({0, 3 + k, 3 + (k + 1) % 100, 1});
    fan.tets.push_back({0, 3 + (k + 1) % 100, 3 + k, 2});
  }
  meshes.push_back(fan);
  for (const TetMesh& m : meshes) CHECK(isotet::boundary_faces(m) == boundary_faces_by_counting(m));
  CHECK(isotet::boundary_faces(fan).size() == 200);
  CHECK(isotet::boundary_faces(cube_block(1, 1, 1, 0)).size() == 12);
}
