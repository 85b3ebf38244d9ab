#include "lib/candidate/boundary_cleanup.h"

#include <algorithm>
#include <cmath>
#include <array>
#include <cstdint>
#include <numeric>
#include <string>
#include <utility>

#include "lib/core/error.h"
#include "lib/core/huge_pages.h"

namespace isotet {

namespace {

std::uint64_t edge_key(int u, int v) {
  if (u > v) std::swap(u, v);
  return (std::uint64_t(std::uint32_t(u)) << 32) | std::uint32_t(v);
}

// Vertex -> tets incidence and face neighbours of the pool.
struct Pool {
  const TetMesh& mesh;
  std::vector<std::size_t> star_begin;  // #V + 1
  std::vector<int> star;                // tets around each vertex, ascending
  std::vector<std::array<int, 4>> neighbour;  // tet across face f (opposite vertex f), or -1

  explicit Pool(const TetMesh& m) : mesh(m) {
    const std::size_t nv = m.vertices.size(), nt = m.tets.size();
    star_begin.assign(nv + 1, 0);
    for (const auto& t : m.tets)
      for (int v : t) ++star_begin[std::size_t(v) + 1];
    std::partial_sum(star_begin.begin(), star_begin.end(), star_begin.begin());
    reserve_huge(star, star_begin[nv]);
    star.resize(star_begin[nv]);
    std::vector<std::size_t> fill(star_begin.begin(), star_begin.end() - 1);
    for (std::size_t t = 0; t < nt; ++t)
      for (int v : m.tets[t]) star[fill[std::size_t(v)]++] = int(t);
    // Face neighbours, each face matched at its smallest vertex: the faces of that vertex's star
    // for which it is the smallest, sorted, pair up (a face is in at most two tets).
    fill_huge(neighbour, nt, {-1, -1, -1, -1});
#pragma omp parallel
    {
      struct StarFace {
        std::array<int, 3> sorted;
        int tet, face;
        bool operator<(const StarFace& o) const { return sorted < o.sorted; }
      };
      std::vector<StarFace> faces;
#pragma omp for schedule(dynamic, 1024)
      for (std::size_t v = 0; v < nv; ++v) {
        faces.clear();
        for (std::size_t s = star_begin[v]; s < star_begin[v + 1]; ++s) {
          const auto& tet = m.tets[std::size_t(star[s])];
          for (int f = 0; f < 4; ++f) {  // the three faces holding v, when v is their smallest vertex
            if (tet[f] == int(v)) continue;
            const int a = tet[kTetFaces[f][0]], b = tet[kTetFaces[f][1]], c = tet[kTetFaces[f][2]];
            if (a < int(v) || b < int(v) || c < int(v)) continue;
            // v is one of a, b, c; the other two in order.
            const int p = a == int(v) ? b : a, q = c == int(v) ? b : c;
            faces.push_back({{int(v), std::min(p, q), std::max(p, q)}, star[s], f});
          }
        }
        std::sort(faces.begin(), faces.end());
        for (std::size_t i = 0; i + 1 < faces.size(); ++i)
          if (faces[i].sorted == faces[i + 1].sorted) {
            neighbour[std::size_t(faces[i].tet)][faces[i].face] = faces[i + 1].tet;
            neighbour[std::size_t(faces[i + 1].tet)][faces[i + 1].face] = faces[i].tet;
            ++i;
          }
      }
    }
  }
};

struct Violations {
  std::vector<std::pair<int, int>> nonmanifold_edges;
  std::vector<int> nonmanifold_vertices;
  std::vector<int> four_boundary_node_tets;
  std::vector<std::pair<int, int>> interior_boundary_edges;
  std::size_t total() const {
    return nonmanifold_edges.size() + nonmanifold_vertices.size() + four_boundary_node_tets.size() +
           interior_boundary_edges.size();
  }
  /// Every vertex a violation names (with repeats).
  std::vector<int> vertices(const TetMesh& m) const {
    std::vector<int> out(nonmanifold_vertices);
    for (const auto& [u, v] : nonmanifold_edges) out.insert(out.end(), {u, v});
    for (int t : four_boundary_node_tets) out.insert(out.end(), m.tets[std::size_t(t)].begin(), m.tets[std::size_t(t)].end());
    for (const auto& [u, v] : interior_boundary_edges) out.insert(out.end(), {u, v});
    return out;
  }
};

template <class T>
void sort_unique(std::vector<T>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

// Finds the violations of (i)-(iii): on the first call everywhere, on later calls only around
// the vertices whose stars changed since (the region). That is complete: whether a face is on the
// boundary changes only where one of its two tets was added, so the boundary status of a vertex,
// the boundary faces at an edge, the link of a vertex and the status of a kept tet or of its
// edges change only at vertices of added tets; a violation elsewhere was found before and its fix
// added tets around it, or (when the fix found nothing to add) its vertices are put in the
// region again. Lists come out sorted, as the fixes are applied in list order.
class ViolationSearch {
 public:
  explicit ViolationSearch(const Pool& pool)
      : pool_(pool), on_boundary_(pool.mesh.vertices.size(), 0), in_region_(pool.mesh.vertices.size(), 0),
        tet_seen_(pool.mesh.tets.size(), 0) {}

  Violations everywhere(const std::vector<char>& keep) {
    std::vector<int> tets;
    for (std::size_t t = 0; t < keep.size(); ++t)
      if (keep[t]) tets.push_back(int(t));
    std::fill(on_boundary_.begin(), on_boundary_.end(), 0);
    return search(tets, keep, /*local=*/false);
  }

  /// Per vertex, whether it is on a boundary face of the kept set of the last search.
  const std::vector<char>& on_boundary() const { return on_boundary_; }

  /// `region`: vertices whose stars changed (repeats allowed).
  Violations around(const std::vector<int>& region, const std::vector<char>& keep) {
    std::vector<int> tets;
    for (int v : region) {
      if (in_region_[std::size_t(v)]) continue;
      in_region_[std::size_t(v)] = 1;
      on_boundary_[std::size_t(v)] = 0;
      for (std::size_t s = pool_.star_begin[std::size_t(v)]; s < pool_.star_begin[std::size_t(v) + 1]; ++s) {
        const int t = pool_.star[s];
        if (keep[std::size_t(t)] && !tet_seen_[std::size_t(t)]) {
          tet_seen_[std::size_t(t)] = 1;
          tets.push_back(t);
        }
      }
    }
    std::sort(tets.begin(), tets.end());
    Violations out = search(tets, keep, /*local=*/true);
    for (int v : region) in_region_[std::size_t(v)] = 0;
    for (int t : tets) tet_seen_[std::size_t(t)] = 0;
    return out;
  }

 private:
  // local: only what touches a region vertex is examined (see the class comment).
  Violations search(const std::vector<int>& tets, const std::vector<char>& keep, bool local) {
    const TetMesh& m = pool_.mesh;
    auto counts = [&](int v) { return !local || in_region_[std::size_t(v)]; };
    Violations out;
    // Boundary faces of the kept set, oriented outward.
    std::vector<std::array<int, 3>> faces;
    for (int t : tets)
      for (int f = 0; f < 4; ++f) {
        const int n = pool_.neighbour[std::size_t(t)][f];
        if (n >= 0 && keep[std::size_t(n)]) continue;
        const auto& tet = m.tets[std::size_t(t)];
        const std::array<int, 3> face{tet[kTetFaces[f][0]], tet[kTetFaces[f][1]], tet[kTetFaces[f][2]]};
        if (counts(face[0]) || counts(face[1]) || counts(face[2])) faces.push_back(face);
      }
    std::vector<std::uint64_t> edges;  // boundary face edges with an endpoint that counts, sorted
    edges.reserve(faces.size() * 3);
    for (const auto& f : faces)
      for (int k = 0; k < 3; ++k) {
        on_boundary_[std::size_t(f[k])] = 1;
        if (counts(f[k]) || counts(f[(k + 1) % 3])) edges.push_back(edge_key(f[k], f[(k + 1) % 3]));
      }
    std::sort(edges.begin(), edges.end());
    for (std::size_t begin = 0; begin < edges.size();) {
      std::size_t end = begin + 1;
      while (end < edges.size() && edges[end] == edges[begin]) ++end;
      if (end - begin != 2) out.nonmanifold_edges.emplace_back(int(edges[begin] >> 32), int(edges[begin] & 0xffffffffu));
      begin = end;
    }
    auto on_boundary_face = [&](int u, int v) { return std::binary_search(edges.begin(), edges.end(), edge_key(u, v)); };

    // Vertex links: (vertex, link edge from, link edge to) for every corner of a boundary face.
    std::vector<std::array<int, 3>> corners;
    corners.reserve(3 * faces.size());
    for (const auto& f : faces)
      for (int k = 0; k < 3; ++k)
        if (counts(f[k])) corners.push_back({f[k], f[(k + 1) % 3], f[(k + 2) % 3]});
    std::sort(corners.begin(), corners.end());
    for (std::size_t begin = 0; begin < corners.size();) {
      std::size_t end = begin;
      while (end < corners.size() && corners[end][0] == corners[begin][0]) ++end;
      if (link_cycles(corners, begin, end) > 1) out.nonmanifold_vertices.push_back(corners[begin][0]);
      begin = end;
    }

    // Tets with four boundary vertices; interior edges between two boundary vertices.
    for (int t : tets) {
      const auto& tet = m.tets[std::size_t(t)];
      int count = 0;
      for (int v : tet) count += on_boundary_[std::size_t(v)];
      if (count < 2) continue;
      if (count == 4) out.four_boundary_node_tets.push_back(t);
      for (const auto& e : kTetEdges) {
        const int u = tet[e[0]], v = tet[e[1]];
        if (on_boundary_[std::size_t(u)] && on_boundary_[std::size_t(v)] && (counts(u) || counts(v)) && !on_boundary_face(u, v))
          out.interior_boundary_edges.emplace_back(std::min(u, v), std::max(u, v));
      }
    }
    sort_unique(out.nonmanifold_edges);
    sort_unique(out.nonmanifold_vertices);
    sort_unique(out.four_boundary_node_tets);
    sort_unique(out.interior_boundary_edges);
    return out;
  }

  // Cycles of a vertex's link (corners[begin, end) share the vertex); 0 when an edge of the link is
  // used twice (a non-manifold edge, reported as such).
  static int link_cycles(const std::vector<std::array<int, 3>>& corners, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i)
      for (std::size_t j = i + 1; j < end; ++j)
        if (corners[i][1] == corners[j][1]) return 0;
    std::vector<char> seen(end - begin, 0);
    int cycles = 0;
    for (std::size_t s = 0; s < end - begin; ++s) {
      if (seen[s]) continue;
      ++cycles;
      std::size_t cur = s;
      while (!seen[cur]) {
        seen[cur] = 1;
        const int next = corners[begin + cur][2];
        std::size_t found = cur;
        for (std::size_t j = 0; j < end - begin; ++j)
          if (corners[begin + j][1] == next) found = j;
        cur = found;
      }
    }
    return cycles;
  }

  const Pool& pool_;
  std::vector<char> on_boundary_, in_region_, tet_seen_;
};

// The kept set as the clean-up grows it, with a log of the tets added (where the next pass looks).
struct KeptSet {
  std::vector<char>& keep;
  std::vector<int> added;  // since the log was last taken

  bool add(int t) {
    if (keep[std::size_t(t)]) return false;
    keep[std::size_t(t)] = 1;
    added.push_back(t);
    return true;
  }
  std::vector<int> take_log() { return std::exchange(added, {}); }
};

// Adds the pool tets around v; returns how many were added.
std::size_t add_star(const Pool& pool, int v, KeptSet& kept) {
  std::size_t added = 0;
  for (std::size_t s = pool.star_begin[std::size_t(v)]; s < pool.star_begin[std::size_t(v) + 1]; ++s)
    added += kept.add(pool.star[s]);
  return added;
}

// Adds the star of the first candidate that has a tet left to add.
std::size_t add_first_star(const Pool& pool, const std::vector<int>& candidates, KeptSet& kept) {
  for (int v : candidates)
    if (std::size_t added = add_star(pool, v, kept)) return added;
  return 0;
}

// Candidates ordered by Φ, then index.
std::vector<int> by_phi(std::vector<int> vertices, const std::vector<double>& phi) {
  std::sort(vertices.begin(), vertices.end(), [&](int a, int b) {
    return phi[std::size_t(a)] != phi[std::size_t(b)] ? phi[std::size_t(a)] < phi[std::size_t(b)] : a < b;
  });
  return vertices;
}

// Pockets of dropped tets enclosed by kept ones (not face-connected through dropped tets to the
// pool's outer boundary) and thin: max Φ over their vertices below kCavityEdges times their
// longest edge. They are lattice artefacts in folds of the surface; a real void of the object is
// wider and stays.
constexpr double kCavityEdges = 4.0;

class CavityFill {
 public:
  CavityFill(const Pool& pool, const std::vector<double>& phi) : pool_(pool), phi_(phi), flood_(pool.mesh.tets.size(), 0) {}

  /// Fills the thin enclosed pockets anywhere; returns the tets added.
  std::size_t everywhere(KeptSet& kept) {
    pass_start_ = last_flood_ + 1;
    std::size_t added = 0;
    for (std::size_t seed = 0; seed < kept.keep.size(); ++seed) added += from(int(seed), kept);
    return added;
  }
  /// The same, for the pockets beside the tets `next_to` (a pocket elsewhere has not changed
  /// since the last call: it still reaches the outer boundary, or is still too wide).
  std::size_t next_to(const std::vector<int>& tets, KeptSet& kept) {
    pass_start_ = last_flood_ + 1;
    std::size_t added = 0;
    for (int t : tets)
      for (int f = 0; f < 4; ++f)
        if (const int n = pool_.neighbour[std::size_t(t)][f]; n >= 0) added += from(n, kept);
    return added;
  }

 private:
  // Floods the dropped tets face-connected to seed (breadth first, stopping at the pool's outer
  // boundary or at a tet an earlier flood of this pass reached: the same pocket, already judged
  // not to be filled) and fills them if they form a thin enclosed pocket.
  std::size_t from(int seed, KeptSet& kept) {
    if (kept.keep[std::size_t(seed)] || flood_[std::size_t(seed)] >= pass_start_) return 0;
    const int id = ++last_flood_;
    members_.assign(1, seed);
    flood_[std::size_t(seed)] = id;
    for (std::size_t next = 0; next < members_.size(); ++next)
      for (int f = 0; f < 4; ++f) {
        const int n = pool_.neighbour[std::size_t(members_[next])][f];
        if (n < 0) return 0;
        if (kept.keep[std::size_t(n)] || flood_[std::size_t(n)] == id) continue;
        if (flood_[std::size_t(n)] >= pass_start_) return 0;
        flood_[std::size_t(n)] = id;
        members_.push_back(n);
      }
    const TetMesh& m = pool_.mesh;
    double max_phi = -INFINITY, longest2 = 0;
    for (int t : members_) {
      const auto& tet = m.tets[std::size_t(t)];
      for (int v : tet) max_phi = std::max(max_phi, phi_[std::size_t(v)]);
      for (const auto& e : kTetEdges)
        longest2 = std::max(longest2, (m.vertices[std::size_t(tet[e[0]])] - m.vertices[std::size_t(tet[e[1]])]).squaredNorm());
    }
    if (max_phi >= kCavityEdges * std::sqrt(longest2)) return 0;
    for (int t : members_) kept.add(t);
    return members_.size();
  }

  const Pool& pool_;
  const std::vector<double>& phi_;
  std::vector<int> flood_;  // the flood that last reached each tet (0: none)
  int last_flood_ = 0, pass_start_ = 1;  // floods of the current pass have ids >= pass_start_
  std::vector<int> members_;
};

}  // namespace

std::vector<char> keep_possibly_inside(const TetMesh& mesh, const std::vector<double>& phi) {
  std::vector<char> keep(mesh.tets.size(), 0);
#pragma omp parallel for schedule(static)
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tet = mesh.tets[t];
    bool inside = false, may_cross = true;
    for (int k = 0; k < 4; ++k) {
      const double value = phi[std::size_t(tet[k])];
      inside = inside || value < 0;
      double reach2 = 0;  // squared distance to the farthest other vertex
      for (int m = 0; m < 4; ++m)
        reach2 = std::max(reach2, (mesh.vertices[std::size_t(tet[k])] - mesh.vertices[std::size_t(tet[m])]).squaredNorm());
      may_cross = may_cross && value < std::sqrt(reach2);
    }
    keep[t] = inside || may_cross;
  }
  return keep;
}

BoundaryCleanupStats enforce_boundary_topology(const TetMesh& mesh, const std::vector<double>& phi,
                                               std::vector<char>& keep, const ProgressFn& progress,
                                               CleanupSearch passes) {
  BoundaryCleanupStats stats;
  const Pool pool(mesh);
  KeptSet kept{keep, {}};
  CavityFill cavities(pool, phi);
  ViolationSearch search(pool);
  std::vector<int> region;  // vertices of the violations the last pass found and of the tets it added
  auto add_vertices_of = [&](const std::vector<int>& tets) {
    for (int t : tets) region.insert(region.end(), mesh.tets[std::size_t(t)].begin(), mesh.tets[std::size_t(t)].end());
  };
  for (;;) {
    report(progress, "clean-up", std::min(0.9, 0.1 * stats.rounds));
    const std::vector<int> fixed = kept.take_log();
    const bool everywhere = stats.rounds == 0 || passes == CleanupSearch::Everywhere;
    const std::size_t filled = everywhere ? cavities.everywhere(kept) : cavities.next_to(fixed, kept);
    stats.added += filled;
    stats.filled_cavity_tets += filled;
    add_vertices_of(fixed);
    add_vertices_of(kept.take_log());
    const Violations found = everywhere ? search.everywhere(keep) : search.around(region, keep);
    if (found.total() == 0) break;
    ++stats.rounds;
    region = found.vertices(mesh);
    std::size_t added = 0;
    for (const auto& [u, v] : found.nonmanifold_edges) {
      std::size_t here = 0;
      for (std::size_t s = pool.star_begin[std::size_t(u)]; s < pool.star_begin[std::size_t(u) + 1]; ++s) {
        const int t = pool.star[s];
        const auto& tet = mesh.tets[std::size_t(t)];
        if (std::find(tet.begin(), tet.end(), v) != tet.end()) here += kept.add(t);
      }
      if (!here) here = add_first_star(pool, by_phi({u, v}, phi), kept);
      added += here;
    }
    for (int v : found.nonmanifold_vertices) added += add_star(pool, v, kept);
    for (int t : found.four_boundary_node_tets) {
      const auto& tet = mesh.tets[std::size_t(t)];
      added += add_first_star(pool, by_phi({tet[0], tet[1], tet[2], tet[3]}, phi), kept);
    }
    for (const auto& [u, v] : found.interior_boundary_edges) added += add_first_star(pool, by_phi({u, v}, phi), kept);
    stats.fixed_nonmanifold_edges += found.nonmanifold_edges.size();
    stats.fixed_nonmanifold_vertices += found.nonmanifold_vertices.size();
    stats.fixed_four_boundary_node_tets += found.four_boundary_node_tets.size();
    stats.fixed_interior_boundary_edges += found.interior_boundary_edges.size();
    stats.added += added;
    if (added == 0)
      throw NumericalError("candidate clean-up: " + std::to_string(found.total()) +
                           " boundary defects lie on the outer boundary of the lattice, where no tet is left to add");
  }
  stats.on_boundary = search.on_boundary();
  report(progress, "clean-up", 1.0);
  return stats;
}

std::size_t fill_thin_cavities(const TetMesh& mesh, const std::vector<double>& phi, std::vector<char>& keep) {
  const Pool pool(mesh);
  KeptSet kept{keep, {}};
  return CavityFill(pool, phi).everywhere(kept);
}

BoundaryViolations boundary_violations(const TetMesh& mesh) {
  const Pool pool(mesh);
  const Violations found = ViolationSearch(pool).everywhere(std::vector<char>(mesh.tets.size(), 1));
  BoundaryViolations out;
  out.nonmanifold_edges = found.nonmanifold_edges.size();
  out.nonmanifold_vertices = found.nonmanifold_vertices.size();
  out.four_boundary_node_tets = found.four_boundary_node_tets.size();
  out.interior_boundary_edges = found.interior_boundary_edges.size();
  return out;
}

}  // namespace isotet
