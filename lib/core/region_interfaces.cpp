#include "lib/core/region_interfaces.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <map>
#include <tuple>

#include "lib/core/error.h"

namespace isotet {

namespace {

struct FaceUse {
  std::array<int, 3> key;  // sorted vertices
  std::uint32_t tet;
  std::uint8_t local;
  bool operator<(const FaceUse& o) const { return std::tie(key, tet, local) < std::tie(o.key, o.tet, o.local); }
};

std::array<int, 3> face_of(const TetMesh& mesh, std::size_t tet, int local) {
  const auto& t = mesh.tets[tet];
  return {t[std::size_t(kTetFaces[local][0])], t[std::size_t(kTetFaces[local][1])], t[std::size_t(kTetFaces[local][2])]};
}

}  // namespace

int interface_marker_base(int largest) {
  if (largest < 0) throw InputError("interface markers: label " + std::to_string(largest) + " is negative");
  std::int64_t base = 10;
  while (base <= largest) base *= 10;
  if (std::int64_t(largest) * base + largest > INT_MAX)
    throw InputError("interface markers: label " + std::to_string(largest) +
                     " is too large for the markers a*" + std::to_string(base) + "+b in 32 bits (relabel or --merge)");
  return int(base);
}

std::string interface_name(const std::array<int, 2>& pair, int outside) {
  if (pair[0] == outside) return "boundary_" + std::to_string(pair[1]);
  if (pair[1] == outside) return "boundary_" + std::to_string(pair[0]);
  return "interface_" + std::to_string(pair[0]) + "_" + std::to_string(pair[1]);
}

InterfaceTriangles interface_triangles(const TetMesh& mesh, int outside) {
  if (mesh.tet_labels.size() != mesh.tets.size())
    throw InputError("interface triangles: the mesh has " + std::to_string(mesh.tet_labels.size()) + " tet labels for " +
                     std::to_string(mesh.tets.size()) + " tets");
  InterfaceTriangles out;
  int largest = std::max(outside, 0);
  for (int l : mesh.tet_labels) {
    if (l < 0) throw InputError("interface markers: label " + std::to_string(l) + " is negative");
    largest = std::max(largest, l);
  }
  if (outside < 0) throw InputError("interface markers: the outside label " + std::to_string(outside) + " is negative");
  out.base = interface_marker_base(largest);

  std::vector<FaceUse> uses;
  uses.reserve(4 * mesh.tets.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> key = face_of(mesh, t, f);
      std::sort(key.begin(), key.end());
      uses.push_back({key, std::uint32_t(t), std::uint8_t(f)});
    }
  std::sort(uses.begin(), uses.end());
  // (pair, tet, local face) of the tet the triangle is oriented out of.
  std::vector<std::tuple<std::array<int, 2>, std::uint32_t, std::uint8_t>> found;
  for (std::size_t begin = 0; begin < uses.size();) {
    std::size_t end = begin + 1;
    while (end < uses.size() && uses[end].key == uses[begin].key) ++end;
    if (end - begin > 2)
      throw InputError("interface triangles: a face is shared by " + std::to_string(end - begin) +
                       " tets (the mesh is not conforming)");
    const FaceUse& first = uses[begin];
    const int a = mesh.tet_labels[first.tet];
    const int b = end - begin == 2 ? mesh.tet_labels[uses[begin + 1].tet] : outside;
    if (a != b) {
      // Out of the side that is a region; of two regions, out of the lower label.
      const bool from_first = b == outside || (a != outside && a < b);
      const FaceUse& from = from_first ? first : uses[begin + 1];
      found.emplace_back(std::array<int, 2>{std::min(a, b), std::max(a, b)}, from.tet, from.local);
    }
    begin = end;
  }
  std::sort(found.begin(), found.end());
  out.triangles.reserve(found.size());
  out.pairs.reserve(found.size());
  for (const auto& [pair, tet, local] : found) {
    out.pairs.push_back(pair);
    out.triangles.push_back(face_of(mesh, tet, local));
  }
  return out;
}

void add_interface_triangles(TetMesh& mesh, int outside) {
  InterfaceTriangles found = interface_triangles(mesh, outside);
  mesh.triangles = std::move(found.triangles);
  mesh.triangle_labels.clear();
  mesh.triangle_label_names.clear();
  for (const auto& pair : found.pairs) {
    const int marker = pair[0] * found.base + pair[1];
    mesh.triangle_labels.push_back(marker);
    mesh.triangle_label_names.emplace(marker, interface_name(pair, outside));
  }
}

std::vector<RegionSurface> region_surfaces(const TetMesh& mesh, int outside) {
  const InterfaceTriangles found = interface_triangles(mesh, outside);
  std::map<int, std::vector<std::array<int, 3>>> faces;  // per region, oriented out of it
  for (std::size_t i = 0; i < found.triangles.size(); ++i) {
    const auto& [a, b] = found.pairs[i];
    const int out_of = a == outside ? b : a;  // the side the triangle is oriented out of
    const int other = out_of == a ? b : a;
    faces[out_of].push_back(found.triangles[i]);
    if (other != outside) {
      const auto& t = found.triangles[i];
      faces[other].push_back({t[0], t[2], t[1]});
    }
  }
  std::vector<RegionSurface> out;
  std::vector<int> index(mesh.vertices.size(), -1);
  for (auto& [label, triangles] : faces) {
    RegionSurface region;
    region.label = label;
    std::vector<int> used;  // mesh vertices of this region, in order of first use
    for (auto& t : triangles)
      for (int& v : t) {
        if (index[std::size_t(v)] < 0) {
          index[std::size_t(v)] = int(used.size());
          used.push_back(v);
        }
        v = index[std::size_t(v)];
      }
    for (int v : used) {
      region.surface.vertices.push_back(mesh.vertices[std::size_t(v)]);
      index[std::size_t(v)] = -1;
    }
    region.surface.triangles = std::move(triangles);
    out.push_back(std::move(region));
  }
  return out;
}

}  // namespace isotet
