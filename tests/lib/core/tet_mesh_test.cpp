#include "lib/core/tet_mesh.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <set>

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

// surface_topology by definition, with ordered maps: each undirected edge's uses, a union-find of
// triangles over shared edges, and per vertex the link edges' connected pieces (the peer of the
// bucketed implementation).
isotet::SurfaceTopology topology_by_maps(const std::vector<std::array<int, 3>>& triangles) {
  isotet::SurfaceTopology topo;
  topo.triangles = triangles.size();
  std::map<std::pair<int, int>, std::vector<std::pair<bool, int>>> uses;  // edge -> (forward, triangle)
  std::map<int, std::vector<std::pair<int, int>>> links;                  // vertex -> link edges
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int e = 0; e < 3; ++e) {
      const int a = triangles[t][e], b = triangles[t][(e + 1) % 3], c = triangles[t][(e + 2) % 3];
      uses[{std::min(a, b), std::max(a, b)}].push_back({a < b, int(t)});
      links[a].push_back({b, c});
    }
  std::vector<int> parent(triangles.size());
  for (std::size_t t = 0; t < parent.size(); ++t) parent[t] = int(t);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  for (const auto& [edge, list] : uses) {
    ++topo.edges;
    topo.boundary_edges += list.size() == 1;
    topo.nonmanifold_edges += list.size() > 2;
    topo.inconsistent_edges += list.size() == 2 && list[0].first == list[1].first;
    for (const auto& u : list) parent[find(u.second)] = find(list[0].second);
  }
  for (std::size_t t = 0; t < parent.size(); ++t) topo.components += find(int(t)) == int(t);
  for (const auto& [vertex, edges] : links) {
    ++topo.vertices;
    std::map<int, int> up;
    std::function<int(int)> root = [&](int x) {
      if (!up.count(x)) up[x] = x;
      return up[x] == x ? x : up[x] = root(up[x]);
    };
    for (const auto& [a, b] : edges) up[root(a)] = root(b);
    int pieces = 0;
    for (const auto& [x, parent_of_x] : up) pieces += root(x) == x;
    topo.nonmanifold_vertices += pieces != 1;
  }
  topo.euler_characteristic = int(topo.vertices) - int(topo.edges) + int(topo.triangles);
  return topo;
}

void check_same_topology(const isotet::SurfaceTopology& a, const isotet::SurfaceTopology& b) {
  CHECK(a.triangles == b.triangles);
  CHECK(a.vertices == b.vertices);
  CHECK(a.edges == b.edges);
  CHECK(a.boundary_edges == b.boundary_edges);
  CHECK(a.nonmanifold_edges == b.nonmanifold_edges);
  CHECK(a.nonmanifold_vertices == b.nonmanifold_vertices);
  CHECK(a.inconsistent_edges == b.inconsistent_edges);
  CHECK(a.euler_characteristic == b.euler_characteristic);
  CHECK(a.components == b.components);
}

}  // namespace

TEST_CASE("tet_mesh: surface_topology agrees with a map-based count on random soups, grids and large fans") {
  std::mt19937 random(7);
  for (int trial = 0; trial < 40; ++trial) {
    // Few vertices, many triangles: repeated edges, both orientations, non-manifold fans, gaps in
    // the numbering (vertices never used).
    const int n_vertices = 4 + trial, n_triangles = 1 + 3 * trial;
    std::uniform_int_distribution<int> pick(0, n_vertices - 1);
    std::vector<std::array<int, 3>> soup;
    while (int(soup.size()) < n_triangles) {
      const std::array<int, 3> t{2 * pick(random), 2 * pick(random), 2 * pick(random)};
      if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) soup.push_back(t);
    }
    CAPTURE(trial);
    check_same_topology(isotet::surface_topology(soup), topology_by_maps(soup));
  }
  // A closed torus-like grid (every fan a disc of 6), and the same with one triangle removed.
  std::vector<std::array<int, 3>> torus;
  const int n = 12;
  auto id = [&](int i, int j) { return ((i + n) % n) * n + (j + n) % n; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      torus.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      torus.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  const auto closed = isotet::surface_topology(torus);
  CHECK(closed.closed_manifold());
  CHECK(closed.euler_characteristic == 0);
  check_same_topology(closed, topology_by_maps(torus));
  torus.pop_back();
  check_same_topology(isotet::surface_topology(torus), topology_by_maps(torus));
  // Fans larger than the small-fan path: a disc of 100 triangles around vertex 0 (one piece), and
  // two such discs sharing only that vertex (two pieces: non-manifold).
  std::vector<std::array<int, 3>> fans;
  for (int k = 0; k < 100; ++k) fans.push_back({0, 1 + k, 1 + (k + 1) % 100});
  const auto one_disc = isotet::surface_topology(fans);
  CHECK(one_disc.nonmanifold_vertices == 0);
  check_same_topology(one_disc, topology_by_maps(fans));
  for (int k = 0; k < 100; ++k) fans.push_back({0, 101 + k, 101 + (k + 1) % 100});
  const auto two_discs = isotet::surface_topology(fans);
  CHECK(two_discs.nonmanifold_vertices == 1);
  check_same_topology(two_discs, topology_by_maps(fans));
  CHECK_THROWS_AS(isotet::surface_topology({{0, -1, 2}}), isotet::InputError);
}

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
