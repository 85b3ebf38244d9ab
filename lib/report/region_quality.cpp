#include "lib/report/region_quality.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <map>
#include <utility>

#include "lib/numerics/tet_measures.h"

namespace isotet {

std::vector<RegionQuality> region_quality(const TetMesh& mesh) {
  const bool labelled = mesh.tet_labels.size() == mesh.tets.size();
  auto label_of = [&](std::size_t t) { return labelled ? mesh.tet_labels[t] : 0; };
  std::map<int, RegionQuality> rows;
  // Faces keyed by their sorted vertices: (tet, local face) of each use.
  std::vector<std::pair<std::array<int, 3>, std::pair<int, int>>> faces;
  faces.reserve(4 * mesh.tets.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tet = mesh.tets[t];
    RegionQuality& row = rows[label_of(t)];
    row.label = label_of(t);
    const TetShape s = tet_shape(mesh.vertices[std::size_t(tet[0])], mesh.vertices[std::size_t(tet[1])],
                                 mesh.vertices[std::size_t(tet[2])], mesh.vertices[std::size_t(tet[3])]);
    if (row.tets == 0) row.MiDA = 180, row.MaDA = 0;
    ++row.tets;
    row.MiDA = std::min(row.MiDA, s.min_dihedral_deg);
    row.MaDA = std::max(row.MaDA, s.max_dihedral_deg);
    row.volume += s.six_signed_volume / 6.0;
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> key{tet[std::size_t(kTetFaces[f][0])], tet[std::size_t(kTetFaces[f][1])], tet[std::size_t(kTetFaces[f][2])]};
      std::sort(key.begin(), key.end());
      faces.push_back({key, {int(t), f}});
    }
  }
  std::sort(faces.begin(), faces.end());
  std::map<int, std::vector<std::array<int, 3>>> boundary;
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].first == faces[i].first) ++j;
    for (std::size_t k = i; k < j; ++k) {
      const auto [t, f] = faces[k].second;
      bool other = j - i == 1;
      for (std::size_t m = i; m < j; ++m) other = other || (m != k && label_of(std::size_t(faces[m].second.first)) != label_of(std::size_t(t)));
      if (!other) continue;
      const auto& tet = mesh.tets[std::size_t(t)];
      boundary[label_of(std::size_t(t))].push_back(
          {tet[std::size_t(kTetFaces[f][0])], tet[std::size_t(kTetFaces[f][1])], tet[std::size_t(kTetFaces[f][2])]});
    }
    i = j;
  }
  std::vector<RegionQuality> out;
  for (auto& [label, row] : rows) {
    const SurfaceTopology topo = surface_topology(boundary[label]);
    row.closed_manifold = topo.closed_manifold();
    row.euler_characteristic = topo.euler_characteristic;
    out.push_back(row);
  }
  return out;
}

std::string format_region_quality_table(const std::string& name, const std::vector<RegionQuality>& rows) {
  std::string text = name + ": by region\n";
  char line[200];
  std::snprintf(line, sizeof line, "%8s %10s %8s %8s %14s %7s %6s\n", "label", "tets", "MiDA", "MaDA", "volume", "closed",
                "Euler");
  text += line;
  for (const RegionQuality& r : rows) {
    std::snprintf(line, sizeof line, "%8d %10zu %8.2f %8.2f %14.6g %7s %6d\n", r.label, r.tets, r.MiDA, r.MaDA, r.volume,
                  r.closed_manifold ? "yes" : "NO", r.euler_characteristic);
    text += line;
  }
  return text;
}

}  // namespace isotet
