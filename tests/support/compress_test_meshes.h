// Test meshes for compress (tests and bench): a BCC lattice block cut to an analytic shape, the
// simplest form of candidate-bcc's clean-up, and analytic SDMs.
#pragma once
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <utility>
#include <vector>

#include "lib/core/tet_mesh.h"
#include "lib/core/volume.h"

namespace isotet::test {

// BCC lattice of spacing h with n cubes per axis from `lo`: corner nodes and cube centres; each
// pair of face-adjacent cubes gives 4 tets (the two centres plus one edge of the shared face).
inline isotet::TetMesh bcc_block(const Eigen::Vector3d& lo, int n, double h) {
  isotet::TetMesh m;
  auto corner = [&](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
  const int corners = (n + 1) * (n + 1) * (n + 1);
  auto centre = [&](int i, int j, int k) { return corners + i + n * (j + n * k); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.vertices.push_back(lo + h * Eigen::Vector3d(i, j, k));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) m.vertices.push_back(lo + h * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5));
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          int cell[3] = {i, j, k};
          if (cell[a] + 1 >= n) continue;
          int next[3] = {i, j, k};
          ++next[a];
          const int c1 = centre(cell[0], cell[1], cell[2]), c2 = centre(next[0], next[1], next[2]);
          int quad[4];
          const int db[4] = {0, 1, 1, 0}, dc[4] = {0, 0, 1, 1};
          for (int q = 0; q < 4; ++q) {
            int p[3];
            p[a] = cell[a] + 1;
            p[b] = cell[b] + db[q];
            p[c] = cell[c] + dc[q];
            quad[q] = corner(p[0], p[1], p[2]);
          }
          for (int q = 0; q < 4; ++q) {
            std::array<int, 4> t = {c1, c2, quad[q], quad[(q + 1) % 4]};
            if (isotet::six_signed_volume(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], m.vertices[t[3]]) < 0)
              std::swap(t[2], t[3]);
            m.tets.push_back(t);
          }
        }
  }
  return m;
}

// Keep the tets whose centroid satisfies keep(centroid); drop unused vertices.
template <typename Keep>
isotet::TetMesh select_tets(const isotet::TetMesh& block, const Keep& keep) {
  isotet::TetMesh m;
  std::vector<int> renumber(block.vertices.size(), -1);
  for (const auto& t : block.tets) {
    const Eigen::Vector3d centroid =
        0.25 * (block.vertices[t[0]] + block.vertices[t[1]] + block.vertices[t[2]] + block.vertices[t[3]]);
    if (!keep(centroid)) continue;
    std::array<int, 4> nt;
    for (int c = 0; c < 4; ++c) {
      int& r = renumber[std::size_t(t[c])];
      if (r < 0) {
        r = int(m.vertices.size());
        m.vertices.push_back(block.vertices[std::size_t(t[c])]);
      }
      nt[c] = r;
    }
    m.tets.push_back(nt);
  }
  return m;
}

// The candidate clean-up candidate-bcc does, in a simple form, until nothing changes: drop tets
// whose four nodes are all on the boundary (they would be flattened onto the surface), and for an
// interior face whose three nodes are all on the boundary (its tets would be squashed when the
// nodes reach the surface), drop the more outside of its two tets (larger f at the centroid).
template <typename Distance>
isotet::TetMesh clean_candidate(isotet::TetMesh m, const Distance& f) {
  for (int pass = 0; pass < 20; ++pass) {
    const std::vector<int> boundary = isotet::boundary_vertices(isotet::boundary_faces(m));
    std::vector<char> on(m.vertices.size(), 0);
    for (int v : boundary) on[std::size_t(v)] = 1;
    std::vector<char> drop(m.tets.size(), 0);
    std::map<std::array<int, 3>, std::vector<int>> faces;
    for (std::size_t t = 0; t < m.tets.size(); ++t) {
      const auto& tet = m.tets[t];
      if (on[tet[0]] && on[tet[1]] && on[tet[2]] && on[tet[3]]) drop[t] = 1;
      for (const auto& face : isotet::kTetFaces) {
        std::array<int, 3> key = {tet[face[0]], tet[face[1]], tet[face[2]]};
        if (!(on[key[0]] && on[key[1]] && on[key[2]])) continue;
        std::sort(key.begin(), key.end());
        faces[key].push_back(int(t));
      }
    }
    auto outside = [&](int t) {
      const auto& tet = m.tets[std::size_t(t)];
      return f(0.25 * (m.vertices[tet[0]] + m.vertices[tet[1]] + m.vertices[tet[2]] + m.vertices[tet[3]]));
    };
    for (const auto& [key, tets] : faces)
      if (tets.size() == 2) drop[std::size_t(outside(tets[0]) > outside(tets[1]) ? tets[0] : tets[1])] = 1;
    isotet::TetMesh kept;
    kept.vertices = m.vertices;
    for (std::size_t t = 0; t < m.tets.size(); ++t)
      if (!drop[t]) kept.tets.push_back(m.tets[t]);
    if (kept.tets.size() == m.tets.size()) break;
    m = select_tets(kept, [](const Eigen::Vector3d&) { return true; });
  }
  return m;
}

// An SDM sampled from an analytic signed distance f (world units, negative inside).
template <typename Distance>
isotet::Sdm sampled_sdm(const isotet::Grid& grid, const Distance& f) {
  isotet::Sdm sdm;
  sdm.grid = grid;
  sdm.values.resize(grid.sample_count());
  for (int k = 0; k < grid.size[2]; ++k)
    for (int j = 0; j < grid.size[1]; ++j)
      for (int i = 0; i < grid.size[0]; ++i) sdm.at(i, j, k) = f(grid.world(i, j, k));
  return sdm;
}

// Candidate for the SDM f: a BCC block of spacing h over [lo, lo + n h]³, tets kept when
// f(centroid) < h (so the boundary lies outside the surface), then clean_candidate.
template <typename Distance>
isotet::TetMesh bcc_candidate(const Eigen::Vector3d& lo, int n, double h, const Distance& f) {
  return clean_candidate(select_tets(bcc_block(lo, n, h), [&](const Eigen::Vector3d& c) { return f(c) < h; }), f);
}

}  // namespace isotet::test
