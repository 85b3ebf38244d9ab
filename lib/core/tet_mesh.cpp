#include "lib/core/tet_mesh.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

#include "lib/core/bucket_sort.h"
#include "lib/core/error.h"

namespace isotet {

namespace {

void check_field_sizes(const std::vector<NamedField>& fields, std::size_t count, const char* kind,
                       const std::string& what) {
  for (const NamedField& field : fields)
    if (field.values.size() != count)
      throw FormatError(what + ": " + kind + " field '" + field.name + "' has " +
                        std::to_string(field.values.size()) + " values for " + std::to_string(count) +
                        " items");
}

void check_vertices_finite(const std::vector<Eigen::Vector3d>& vertices, const std::string& what) {
  for (std::size_t v = 0; v < vertices.size(); ++v)
    if (!vertices[v].allFinite())
      throw FormatError(what + ": vertex " + std::to_string(v) + " has a NaN or infinite coordinate");
}

template <std::size_t N>
void check_indices(const std::vector<std::array<int, N>>& cells, std::size_t vertex_count, const char* kind,
                   const std::string& what) {
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (std::size_t a = 0; a < N; ++a) {
      const int v = cells[c][a];
      if (v < 0 || std::size_t(v) >= vertex_count)
        throw FormatError(what + ": " + kind + " " + std::to_string(c) + " refers to vertex " +
                          std::to_string(v) + ", outside 0.." + std::to_string(vertex_count) + "-1");
      for (std::size_t b = 0; b < a; ++b)
        if (cells[c][b] == v)
          throw FormatError(what + ": " + kind + " " + std::to_string(c) + " repeats vertex " + std::to_string(v));
    }
}

// A face key independent of vertex order, plus where it came from.
struct FaceRecord {
  std::array<int, 3> key;
  std::uint32_t tet;
  std::uint8_t local;
  bool operator<(const FaceRecord& other) const {
    if (key != other.key) return key < other.key;
    if (tet != other.tet) return tet < other.tet;
    return local < other.local;
  }
};

std::array<int, 3> sorted3(int a, int b, int c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
  return {a, b, c};
}

}  // namespace

void TriMesh::validate(const std::string& what) const {
  check_vertices_finite(vertices, what);
  check_indices(triangles, vertices.size(), "triangle", what);
}

void TetMesh::validate(const std::string& what) const {
  check_vertices_finite(vertices, what);
  check_indices(tets, vertices.size(), "tet", what);
  check_indices(triangles, vertices.size(), "triangle", what);
  if (!tet_labels.empty() && tet_labels.size() != tets.size())
    throw FormatError(what + ": " + std::to_string(tet_labels.size()) + " tet labels for " +
                      std::to_string(tets.size()) + " tets");
  if (!vertex_labels.empty() && vertex_labels.size() != vertices.size())
    throw FormatError(what + ": " + std::to_string(vertex_labels.size()) + " vertex labels for " +
                      std::to_string(vertices.size()) + " vertices");
  if (!triangle_labels.empty() && triangle_labels.size() != triangles.size())
    throw FormatError(what + ": " + std::to_string(triangle_labels.size()) + " triangle labels for " +
                      std::to_string(triangles.size()) + " triangles");
  check_field_sizes(cell_data, tets.size(), "cell", what);
  check_field_sizes(point_data, vertices.size(), "point", what);
}

const NamedField* TetMesh::find_cell_field(const std::string& name) const {
  for (const NamedField& field : cell_data)
    if (field.name == name) return &field;
  return nullptr;
}

double signed_volume(const TetMesh& mesh, int tet) {
  const auto& t = mesh.tets[tet];
  return six_signed_volume(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]], mesh.vertices[t[3]]) /
         6.0;
}

namespace {

// Reference method: one global sort of all faces. Used only beyond 2^32 faces, where the
// bucketed method's 32-bit face ids would overflow.
std::vector<std::array<int, 3>> boundary_faces_by_sorting(const TetMesh& mesh) {
  std::vector<FaceRecord> faces(mesh.tets.size() * 4);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int f = 0; f < 4; ++f) {
      const auto& tet = mesh.tets[t];
      faces[4 * t + f] = {sorted3(tet[kTetFaces[f][0]], tet[kTetFaces[f][1]], tet[kTetFaces[f][2]]),
                          std::uint32_t(t), std::uint8_t(f)};
    }
  std::sort(faces.begin(), faces.end());
  std::vector<std::pair<std::uint32_t, std::uint8_t>> singles;
  for (std::size_t begin = 0; begin < faces.size();) {
    std::size_t end = begin + 1;
    while (end < faces.size() && faces[end].key == faces[begin].key) ++end;
    if (end - begin == 1) singles.emplace_back(faces[begin].tet, faces[begin].local);
    begin = end;
  }
  std::sort(singles.begin(), singles.end());
  std::vector<std::array<int, 3>> result;
  result.reserve(singles.size());
  for (const auto& [t, f] : singles) {
    const auto& tet = mesh.tets[t];
    result.push_back({tet[kTetFaces[f][0]], tet[kTetFaces[f][1]], tet[kTetFaces[f][2]]});
  }
  return result;
}

}  // namespace

// Faces are bucketed on their smallest vertex and matched within buckets in parallel:
// O(#T) instead of a global sort, 15-20x faster on 1M tets (measured in bench_quality_report).
std::vector<std::array<int, 3>> boundary_faces(const TetMesh& mesh) {
  const std::size_t n_faces = 4 * mesh.tets.size();
  if (n_faces >= (std::size_t(1) << 32)) return boundary_faces_by_sorting(mesh);  // 32-bit face ids below
  const std::size_t n_vertices = mesh.vertices.size();
  auto face_vertices = [&](std::size_t face) {
    const auto& tet = mesh.tets[face / 4];
    const int* local = kTetFaces[face % 4];
    return std::array<int, 3>{tet[local[0]], tet[local[1]], tet[local[2]]};
  };
  // Counting sort of the faces by their smallest vertex (bucket order = face order within).
  std::vector<std::uint32_t> start(n_vertices + 1, 0);
  for (std::size_t face = 0; face < n_faces; ++face) {
    const auto v = face_vertices(face);
    ++start[std::min({v[0], v[1], v[2]}) + 1];
  }
  for (std::size_t v = 0; v < n_vertices; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> bucket(n_faces);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t face = 0; face < n_faces; ++face) {
      const auto v = face_vertices(face);
      bucket[fill[std::min({v[0], v[1], v[2]})]++] = std::uint32_t(face);
    }
  }
  // Within each bucket, a face is a boundary face when no other face has the same other two
  // vertices. Buckets are small (about 4·#T/#V faces): a quadratic scan, or a sort when large.
  std::vector<std::uint8_t> single(n_faces, 0);
#pragma omp parallel
  {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keys;
#pragma omp for schedule(dynamic, 1024)
    for (std::ptrdiff_t v = 0; v < std::ptrdiff_t(n_vertices); ++v) {
      const std::uint32_t begin = start[v], size = start[v + 1] - begin;
      keys.resize(size);
      for (std::uint32_t i = 0; i < size; ++i) {
        const auto f = face_vertices(bucket[begin + i]);
        const int hi = std::max({f[0], f[1], f[2]});
        const int mid = std::max(std::min(f[0], f[1]), std::min(std::max(f[0], f[1]), f[2]));
        keys[i] = {(std::uint64_t(std::uint32_t(mid)) << 32) | std::uint32_t(hi), bucket[begin + i]};
      }
      if (size <= 32) {
        for (std::uint32_t i = 0; i < size; ++i) {
          bool alone = true;
          for (std::uint32_t j = 0; j < size && alone; ++j) alone = j == i || keys[j].first != keys[i].first;
          single[keys[i].second] = alone;
        }
      } else {
        std::sort(keys.begin(), keys.end());
        for (std::uint32_t i = 0; i < size;) {
          std::uint32_t j = i + 1;
          while (j < size && keys[j].first == keys[i].first) ++j;
          if (j - i == 1) single[keys[i].second] = 1;
          i = j;
        }
      }
    }
  }
  std::vector<std::array<int, 3>> faces;
  for (std::size_t face = 0; face < n_faces; ++face)
    if (single[face]) faces.push_back(face_vertices(face));
  return faces;
}

std::vector<int> boundary_vertices(const std::vector<std::array<int, 3>>& faces) {
  std::vector<int> vertices;
  vertices.reserve(faces.size() * 3);
  for (const auto& f : faces) vertices.insert(vertices.end(), f.begin(), f.end());
  std::sort(vertices.begin(), vertices.end());
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  return vertices;
}

SurfaceTopology surface_topology(const std::vector<std::array<int, 3>>& triangles) {
  SurfaceTopology topo;
  topo.triangles = triangles.size();
  if (triangles.empty()) return topo;
  std::size_t n_vertices = 0;
  for (const auto& t : triangles)
    for (int v : t) {
      if (v < 0) throw InputError("surface topology: negative vertex index " + std::to_string(v));
      n_vertices = std::max(n_vertices, std::size_t(v) + 1);
    }

  // Half-edges bucketed by their smaller vertex, then by the larger one within the (small) bucket:
  // the uses of each undirected edge come together (boundary / non-manifold / orientation).
  struct HalfEdge {
    int hi;
    bool forward;  // traversed lo -> hi
    int triangle;
  };
  std::vector<std::size_t> edge_start;
  std::vector<HalfEdge> half_edges;
  bucket_sort(
      3 * triangles.size(), n_vertices,
      [&](std::size_t i) {
        const auto& t = triangles[i / 3];
        return std::size_t(std::min(t[i % 3], t[(i + 1) % 3]));
      },
      [&](std::size_t i) {
        const auto& t = triangles[i / 3];
        const int a = t[i % 3], b = t[(i + 1) % 3];
        return HalfEdge{std::max(a, b), a < b, int(i / 3)};
      },
      edge_start, half_edges);

  // Union-find over triangles for edge-connected components.
  std::vector<int> parent(triangles.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (std::size_t lo = 0; lo < n_vertices; ++lo) {
    const auto first = half_edges.begin() + std::ptrdiff_t(edge_start[lo]),
               last = half_edges.begin() + std::ptrdiff_t(edge_start[lo + 1]);
    std::stable_sort(first, last, [](const HalfEdge& a, const HalfEdge& b) { return a.hi < b.hi; });
    for (auto begin = first; begin != last;) {
      auto end = begin + 1;
      while (end != last && end->hi == begin->hi) ++end;
      ++topo.edges;
      const std::ptrdiff_t uses = end - begin;
      if (uses == 1) ++topo.boundary_edges;
      if (uses > 2) ++topo.nonmanifold_edges;
      if (uses == 2 && begin->forward == (begin + 1)->forward) ++topo.inconsistent_edges;
      for (auto k = begin + 1; k != end; ++k) parent[find(k->triangle)] = find(begin->triangle);
      begin = end;
    }
  }
  for (std::size_t t = 0; t < triangles.size(); ++t)
    if (find(int(t)) == int(t)) ++topo.components;

  // Vertex fans: around vertex v each triangle (v, a, b) contributes link edge a-b; the fan is
  // one disc (or one cycle for a closed surface) when the link edges form a single connected path.
  std::vector<std::size_t> corner_start;
  std::vector<int> corner;  // triangle*3+corner, bucketed by the corner's vertex
  bucket_sort(
      3 * triangles.size(), n_vertices, [&](std::size_t i) { return std::size_t(triangles[i / 3][i % 3]); },
      [](std::size_t i) { return int(i); }, corner_start, corner);
  std::vector<std::pair<int, int>> link;  // (link vertex, parent), a small union-find per fan
  auto link_find = [&](int x) {
    std::size_t i = 0;
    while (i < link.size() && link[i].first != x) ++i;
    if (i == link.size()) {
      link.emplace_back(x, x);
      return i;
    }
    while (link[i].second != link[i].first) {
      std::size_t j = 0;
      while (link[j].first != link[i].second) ++j;
      i = j;
    }
    return i;
  };
  std::unordered_map<int, int> large_link;  // fans of more than kSmallFan triangles
  constexpr std::size_t kSmallFan = 32;
  for (std::size_t v = 0; v < n_vertices; ++v) {
    const std::size_t begin = corner_start[v], end = corner_start[v + 1];
    if (begin == end) continue;
    ++topo.vertices;
    int roots = 0;
    if (end - begin <= kSmallFan) {
      link.clear();
      for (std::size_t k = begin; k < end; ++k) {
        const int t = corner[k] / 3, c = corner[k] % 3;
        const std::size_t a = link_find(triangles[t][(c + 1) % 3]), b = link_find(triangles[t][(c + 2) % 3]);
        link[a].second = link[b].first;
      }
      for (const auto& [vertex, up] : link)
        if (up == vertex) ++roots;
    } else {
      large_link.clear();
      auto large_find = [&](int x) {
        auto it = large_link.find(x);
        if (it == large_link.end()) {
          large_link.emplace(x, x);
          return x;
        }
        while (large_link[x] != x) x = large_link[x] = large_link[large_link[x]];
        return x;
      };
      for (std::size_t k = begin; k < end; ++k) {
        const int t = corner[k] / 3, c = corner[k] % 3;
        large_link[large_find(triangles[t][(c + 1) % 3])] = large_find(triangles[t][(c + 2) % 3]);
      }
      for (auto& entry : large_link)
        if (large_find(entry.first) == entry.first) ++roots;
    }
    if (roots != 1) ++topo.nonmanifold_vertices;
  }
  topo.euler_characteristic = int(topo.vertices) - int(topo.edges) + int(topo.triangles);
  return topo;
}

double mesh_volume(const TetMesh& mesh) {
  double total = 0.0;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) total += signed_volume(mesh, int(t));
  return total;
}

TriMesh boundary_surface(const TetMesh& mesh) {
  const auto faces = boundary_faces(mesh);
  const auto used = boundary_vertices(faces);
  std::vector<int> renumber(mesh.vertices.size(), -1);
  TriMesh surface;
  surface.vertices.reserve(used.size());
  for (int v : used) {
    renumber[v] = int(surface.vertices.size());
    surface.vertices.push_back(mesh.vertices[v]);
  }
  surface.triangles.reserve(faces.size());
  for (const auto& f : faces) surface.triangles.push_back({renumber[f[0]], renumber[f[1]], renumber[f[2]]});
  return surface;
}

}  // namespace isotet
