#include "lib/candidate/region_labels.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <utility>

#include "lib/core/error.h"

namespace isotet {

namespace {

std::uint64_t edge_key(int u, int v) {
  if (u > v) std::swap(u, v);
  return (std::uint64_t(std::uint32_t(u)) << 32) | std::uint32_t(v);
}

// The connectivity the rules look at, fixed while only labels change.
struct Topology {
  std::vector<std::size_t> star_begin;        // #V + 1
  std::vector<int> star;                      // tets around each vertex, ascending
  std::vector<std::array<int, 4>> neighbour;  // tet across face f (opposite vertex f), −1 on the outer boundary
  std::vector<char> outer;                    // #V: on a face with no neighbour
  // Every tet edge once per tet, sorted by edge: groups of the tets around each edge.
  std::vector<std::pair<std::uint64_t, int>> edge_tets;
  std::vector<std::uint64_t> outer_edges;     // sorted edges of outer faces

  Topology(const TetMesh& m, const std::string& name) {
    const std::size_t nv = m.vertices.size(), nt = m.tets.size();
    star_begin.assign(nv + 1, 0);
    for (const auto& t : m.tets)
      for (int v : t) ++star_begin[std::size_t(v) + 1];
    std::partial_sum(star_begin.begin(), star_begin.end(), star_begin.begin());
    star.resize(star_begin[nv]);
    std::vector<std::size_t> fill(star_begin.begin(), star_begin.end() - 1);
    for (std::size_t t = 0; t < nt; ++t)
      for (int v : m.tets[t]) star[fill[std::size_t(v)]++] = int(t);
    struct Face {
      std::array<int, 3> sorted;
      int tet, face;
      bool operator<(const Face& o) const { return sorted < o.sorted || (sorted == o.sorted && tet < o.tet); }
    };
    std::vector<Face> faces;
    faces.reserve(4 * nt);
    for (std::size_t t = 0; t < nt; ++t)
      for (int f = 0; f < 4; ++f) {
        std::array<int, 3> s{m.tets[t][std::size_t(kTetFaces[f][0])], m.tets[t][std::size_t(kTetFaces[f][1])],
                             m.tets[t][std::size_t(kTetFaces[f][2])]};
        std::sort(s.begin(), s.end());
        faces.push_back({s, int(t), f});
      }
    std::sort(faces.begin(), faces.end());
    neighbour.assign(nt, {-1, -1, -1, -1});
    outer.assign(nv, 0);
    for (std::size_t i = 0; i < faces.size();) {
      std::size_t j = i + 1;
      while (j < faces.size() && faces[j].sorted == faces[i].sorted) ++j;
      if (j - i > 2) throw InputError(name + ": the candidate is not conforming (a face in three tets)");
      if (j - i == 2) {
        neighbour[std::size_t(faces[i].tet)][std::size_t(faces[i].face)] = faces[i + 1].tet;
        neighbour[std::size_t(faces[i + 1].tet)][std::size_t(faces[i + 1].face)] = faces[i].tet;
      } else {
        const auto& s = faces[i].sorted;
        for (int v : s) outer[std::size_t(v)] = 1;
        outer_edges.push_back(edge_key(s[0], s[1]));
        outer_edges.push_back(edge_key(s[0], s[2]));
        outer_edges.push_back(edge_key(s[1], s[2]));
      }
      i = j;
    }
    std::sort(outer_edges.begin(), outer_edges.end());
    outer_edges.erase(std::unique(outer_edges.begin(), outer_edges.end()), outer_edges.end());
    edge_tets.reserve(6 * nt);
    for (std::size_t t = 0; t < nt; ++t)
      for (const auto& e : kTetEdges)
        edge_tets.emplace_back(edge_key(m.tets[t][std::size_t(e[0])], m.tets[t][std::size_t(e[1])]), int(t));
    std::sort(edge_tets.begin(), edge_tets.end());
  }
  bool is_outer_edge(std::uint64_t key) const { return std::binary_search(outer_edges.begin(), outer_edges.end(), key); }
};

// Face f of tet t is on the boundary of t's region: no neighbour, or one of another region.
bool region_face(const Topology& topo, const std::vector<int>& region, int t, int f) {
  const int n = topo.neighbour[std::size_t(t)][std::size_t(f)];
  return n < 0 || region[std::size_t(n)] != region[std::size_t(t)];
}

// A vertex on some region's boundary: on the outer boundary, or its tets in two regions or more.
std::vector<char> on_region_boundaries(const Topology& topo, const std::vector<int>& region) {
  const std::size_t nv = topo.outer.size();
  std::vector<char> on(nv, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    on[v] = topo.outer[v];
    for (std::size_t s = topo.star_begin[v]; !on[v] && s < topo.star_begin[v + 1]; ++s)
      on[v] = region[std::size_t(topo.star[s])] != region[std::size_t(topo.star[topo.star_begin[v]])];
  }
  return on;
}

// What one pass finds: the violations' counts and, per violation, the vertices a fix may relabel around.
struct Found {
  RegionViolations counts;
  std::vector<std::vector<int>> fix_candidates;  // per (i) or (ii) violation: the vertices a relabelling may centre on
  std::vector<std::pair<int, int>> split_edges;  // the (iii) edges
};

Found find_violations(const TetMesh& mesh, const Topology& topo, const std::vector<int>& region) {
  Found found;
  const std::vector<char> on = on_region_boundaries(topo, region);
  // (i) edges: a region's boundary faces through an edge, counted from the region's side.
  std::vector<std::pair<int, int>> per_region;  // (region, faces) around one edge
  for (std::size_t i = 0; i < topo.edge_tets.size();) {
    std::size_t j = i;
    while (j < topo.edge_tets.size() && topo.edge_tets[j].first == topo.edge_tets[i].first) ++j;
    const std::uint64_t key = topo.edge_tets[i].first;
    const int a = int(key >> 32), b = int(key & 0xffffffffu);
    per_region.clear();
    bool one_region = true;
    for (std::size_t k = i; k < j; ++k) {
      const int t = topo.edge_tets[k].second;
      one_region = one_region && region[std::size_t(t)] == region[std::size_t(topo.edge_tets[i].second)];
      const auto& tet = mesh.tets[std::size_t(t)];
      for (int f = 0; f < 4; ++f) {  // the two faces holding the edge: opposite the other two vertices
        if (tet[std::size_t(f)] == a || tet[std::size_t(f)] == b || !region_face(topo, region, t, f)) continue;
        auto it = std::find_if(per_region.begin(), per_region.end(),
                               [&](const std::pair<int, int>& p) { return p.first == region[std::size_t(t)]; });
        if (it == per_region.end()) per_region.emplace_back(region[std::size_t(t)], 1);
        else ++it->second;
      }
    }
    for (const auto& p : per_region)
      if (p.second > 2) {
        ++found.counts.nonmanifold_edges;
        found.fix_candidates.push_back({a, b});
        break;
      }
    // (iii): inside one region, on no outer face, both ends on region boundaries.
    if (one_region && on[std::size_t(a)] && on[std::size_t(b)] && !topo.is_outer_edge(key)) {
      ++found.counts.interior_boundary_edges;
      found.split_edges.emplace_back(a, b);
    }
    i = j;
  }
  // (i) vertices: per region around v, its boundary faces through v must form one fan (the
  // other two vertices of each face linked into one connected cycle or path).
  const std::size_t nv = mesh.vertices.size();
  for (std::size_t v = 0; v < nv; ++v) {
    if (!on[v]) continue;
    std::vector<int> regions_here;
    for (std::size_t s = topo.star_begin[v]; s < topo.star_begin[v + 1]; ++s) {
      const int r = region[std::size_t(topo.star[s])];
      if (std::find(regions_here.begin(), regions_here.end(), r) == regions_here.end()) regions_here.push_back(r);
    }
    bool bad = false;
    for (int r : regions_here) {
      std::vector<int> node, parent;  // union-find over the fan's other vertices
      auto find = [&](int i) {
        while (parent[std::size_t(i)] != i) i = parent[std::size_t(i)] = parent[std::size_t(parent[std::size_t(i)])];
        return i;
      };
      auto index = [&](int w) {
        const auto it = std::find(node.begin(), node.end(), w);
        if (it != node.end()) return int(it - node.begin());
        node.push_back(w);
        parent.push_back(int(parent.size()));
        return int(node.size()) - 1;
      };
      for (std::size_t s = topo.star_begin[v]; s < topo.star_begin[v + 1]; ++s) {
        const int t = topo.star[s];
        if (region[std::size_t(t)] != r) continue;
        const auto& tet = mesh.tets[std::size_t(t)];
        for (int f = 0; f < 4; ++f) {
          if (tet[std::size_t(f)] == int(v) || !region_face(topo, region, t, f)) continue;
          int w[2], n = 0;
          for (int c = 0; c < 3; ++c) {
            const int u = tet[std::size_t(kTetFaces[f][c])];
            if (u != int(v)) w[n++] = u;
          }
          const int p = find(index(w[0])), q = find(index(w[1]));
          if (p != q) parent[std::size_t(p)] = q;
        }
      }
      int components = 0;
      for (std::size_t i = 0; i < node.size(); ++i) components += find(int(i)) == int(i);
      bad = bad || components > 1;
    }
    if (bad) {
      ++found.counts.nonmanifold_vertices;
      found.fix_candidates.push_back({int(v)});
    }
  }
  // (ii): all four vertices on region boundaries. A tet with a (iii) edge is left to its split.
  std::vector<std::uint64_t> split_keys;
  for (const auto& [a, b] : found.split_edges) split_keys.push_back(edge_key(a, b));
  std::sort(split_keys.begin(), split_keys.end());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tet = mesh.tets[t];
    if (on[std::size_t(tet[0])] && on[std::size_t(tet[1])] && on[std::size_t(tet[2])] && on[std::size_t(tet[3])]) {
      ++found.counts.boundary_vertex_tets;
      bool has_split = false;
      for (const auto& e : kTetEdges)
        has_split = has_split || std::binary_search(split_keys.begin(), split_keys.end(),
                                                    edge_key(tet[std::size_t(e[0])], tet[std::size_t(e[1])]));
      if (!has_split) found.fix_candidates.push_back({tet[0], tet[1], tet[2], tet[3]});
    }
  }
  return found;
}

// Splits each edge (a, b) at its midpoint m: every tet around it becomes (…a…m…) in place and
// (…m…b…) appended, with its label, lock and cell fields; m's nearest region and depth are the
// fields' at m. Edges no longer present (split already through another) are skipped. Returns the
// edges split.
std::size_t split_edges(TetMesh& mesh, const std::vector<std::pair<int, int>>& edges, std::vector<int>& region,
                        std::vector<char>& locked, std::vector<int>& nearest, std::vector<double>& depth,
                        const LabelFields& fields) {
  std::vector<std::vector<int>> star(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int v : mesh.tets[t]) star[std::size_t(v)].push_back(int(t));
  std::size_t split = 0;
  for (const auto& [a, b] : edges) {
    std::vector<int> around;
    for (int t : star[std::size_t(a)])
      if (std::find(mesh.tets[std::size_t(t)].begin(), mesh.tets[std::size_t(t)].end(), b) != mesh.tets[std::size_t(t)].end())
        around.push_back(t);
    if (around.empty()) continue;
    const int m = int(mesh.vertices.size());
    mesh.vertices.push_back(0.5 * (mesh.vertices[std::size_t(a)] + mesh.vertices[std::size_t(b)]));
    double d = 0;
    nearest.push_back(fields.nearest(mesh.vertices.back(), &d));
    depth.push_back(d);
    star.emplace_back();
    for (int t : around) {
      std::array<int, 4> first = mesh.tets[std::size_t(t)], second = first;
      for (int c = 0; c < 4; ++c) {
        if (first[std::size_t(c)] == b) first[std::size_t(c)] = m;
        if (second[std::size_t(c)] == a) second[std::size_t(c)] = m;
      }
      const int child = int(mesh.tets.size());
      mesh.tets[std::size_t(t)] = first;
      mesh.tets.push_back(second);
      region.push_back(region[std::size_t(t)]);
      locked.push_back(locked[std::size_t(t)]);
      for (auto& field : mesh.cell_data) field.values.push_back(field.values[std::size_t(t)]);
      auto& sb = star[std::size_t(b)];
      sb.erase(std::find(sb.begin(), sb.end(), t));
      sb.push_back(child);
      star[std::size_t(m)].push_back(t);
      star[std::size_t(m)].push_back(child);
      for (int v : second)
        if (v != m && v != b) star[std::size_t(v)].push_back(child);
    }
    ++split;
  }
  for (auto& field : mesh.point_data) field.values.resize(mesh.vertices.size(), 0.0);
  return split;
}

std::vector<int> labels_as_regions(const std::vector<int>& labels) {
  std::vector<int> distinct = labels;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  std::vector<int> region(labels.size());
  for (std::size_t t = 0; t < labels.size(); ++t)
    region[t] = int(std::lower_bound(distinct.begin(), distinct.end(), labels[t]) - distinct.begin());
  return region;
}

}  // namespace

RegionViolations region_violations(const TetMesh& mesh) {
  if (mesh.tet_labels.size() != mesh.tets.size())
    throw InputError("region violations: the mesh needs one label per tet");
  const Topology topo(mesh, "region violations");
  return find_violations(mesh, topo, labels_as_regions(mesh.tet_labels)).counts;
}

std::string region_labels_summary(const RegionLabelsResult& result) {
  return "regions: " + std::to_string(result.labels.size()) + " labels, " + std::to_string(result.interface_faces) +
         " interface faces, " + std::to_string(result.split_edges) + " edges split, " + std::to_string(result.relabelled) +
         " tets relabelled in " + std::to_string(result.rounds) + " passes, " + std::to_string(result.remaining.total()) +
         " violations left, " + std::to_string(result.empty_labels.size()) + " labels without a tet";
}

RegionLabelsResult assign_region_labels(TetMesh& mesh, const LabelFields& fields, const RegionLabelsOptions& o) {
  if (mesh.tets.empty()) throw InputError(o.name + ": the candidate has no tets");
  if (o.max_rounds < 0) throw InputError(o.name + ": max_rounds must be ≥ 0");
  auto topo_ptr = std::make_unique<Topology>(mesh, o.name);
  const std::ptrdiff_t nt = std::ptrdiff_t(mesh.tets.size());

  // Step 1: the nearest region at each centroid.
  std::vector<int> region(mesh.tets.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t t = 0; t < nt; ++t) {
    const auto& tet = mesh.tets[std::size_t(t)];
    const Eigen::Vector3d centroid = 0.25 * (mesh.vertices[std::size_t(tet[0])] + mesh.vertices[std::size_t(tet[1])] +
                                             mesh.vertices[std::size_t(tet[2])] + mesh.vertices[std::size_t(tet[3])]);
    region[std::size_t(t)] = fields.nearest(centroid);
  }

  // Step 2: the clean-up passes. A fix relabels the tets around a vertex to the region nearest
  // that vertex and locks them: a later fix may not change a locked tet, so every fix locks at least
  // one more tet and the passes end (growing one region monotonically instead swallows a thin one:
  // a staircase interface in a BCC lattice relabels ring after ring).
  std::vector<double> depth(mesh.vertices.size());
  std::vector<int> nearest(mesh.vertices.size());
  const std::ptrdiff_t nv = std::ptrdiff_t(mesh.vertices.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t v = 0; v < nv; ++v) nearest[std::size_t(v)] = fields.nearest(mesh.vertices[std::size_t(v)], &depth[std::size_t(v)]);
  std::vector<char> locked(mesh.tets.size(), 0);
  // The region v's tets take: the nearest to v if one of them has it, else the smallest Φ among theirs.
  auto target_of = [&](int v) {
    int best = -1;
    double best_phi = 0;
    for (std::size_t s = topo_ptr->star_begin[std::size_t(v)]; s < topo_ptr->star_begin[std::size_t(v) + 1]; ++s) {
      const int r = region[std::size_t(topo_ptr->star[s])];
      if (r == nearest[std::size_t(v)]) return r;
      if (r == best) continue;
      const double phi = fields.value(r, mesh.vertices[std::size_t(v)]);
      if (best < 0 || phi < best_phi || (phi == best_phi && r < best)) best = r, best_phi = phi;
    }
    return best;
  };
  // A fix at v changes at least one tet and no locked one.
  auto fixable = [&](int v, int target) {
    bool changes = false;
    for (std::size_t s = topo_ptr->star_begin[std::size_t(v)]; s < topo_ptr->star_begin[std::size_t(v) + 1]; ++s) {
      const std::size_t t = std::size_t(topo_ptr->star[s]);
      if (region[t] == target) continue;
      if (locked[t]) return false;
      changes = true;
    }
    return changes;
  };
  RegionLabelsResult result;
  std::vector<char> touched(mesh.tets.size(), 0);
  Found found = find_violations(mesh, *topo_ptr, region);
  for (int sweep = 0; sweep < 4; ++sweep) {
    // 2a. Rule (iii): split each such edge at its midpoint (every tet around it into two, same
    // label). The new vertex is inside one region, so no edge from it joins two boundary vertices,
    // and the tets of (ii) that had such an edge get a vertex off the boundaries.
    if (!found.split_edges.empty()) {
      result.split_edges += split_edges(mesh, found.split_edges, region, locked, nearest, depth, fields);
      touched.assign(mesh.tets.size(), 0);
      topo_ptr = std::make_unique<Topology>(mesh, o.name);
      found = find_violations(mesh, *topo_ptr, region);
    }
    // 2b. What splits cannot fix, (i) and the (ii) tets whose edges all lie on region boundaries: relabelling.
    for (int pass = 0; pass < o.max_rounds && found.fix_candidates.size() > 0; ++pass) {
      ++result.rounds;
      std::fill(touched.begin(), touched.end(), 0);
      const std::size_t relabelled_before = result.relabelled;
      for (const std::vector<int>& candidates : found.fix_candidates) {
        // The vertex: a fixable one off the outer boundary when there is one (an outer vertex stays
        // on a region boundary), then the one most clearly in one region (largest depth), then the
        // smaller index.
        int v = -1, v_target = -1;
        for (int u : candidates) {
          const int target = target_of(u);
          if (!fixable(u, target)) continue;
          const bool better = v < 0 || (!topo_ptr->outer[std::size_t(u)] && topo_ptr->outer[std::size_t(v)]) ||
                              (topo_ptr->outer[std::size_t(u)] == topo_ptr->outer[std::size_t(v)] &&
                               (depth[std::size_t(u)] > depth[std::size_t(v)] || (depth[std::size_t(u)] == depth[std::size_t(v)] && u < v)));
          if (better) v = u, v_target = target;
        }
        if (v < 0) continue;  // nothing left to change here: the violation stays (counted)
        const std::size_t b = topo_ptr->star_begin[std::size_t(v)], e = topo_ptr->star_begin[std::size_t(v) + 1];
        bool free = true;
        for (std::size_t s = b; s < e; ++s) free = free && !touched[std::size_t(topo_ptr->star[s])];
        if (!free) continue;  // an overlapping fix ran this pass: look again next pass
        for (std::size_t s = b; s < e; ++s) {
          const std::size_t t = std::size_t(topo_ptr->star[s]);
          touched[t] = 1;
          locked[t] = 1;
          if (region[t] != v_target) ++result.relabelled;
          region[t] = v_target;
        }
      }
      found = find_violations(mesh, *topo_ptr, region);
      if (result.relabelled == relabelled_before && pass > 0) break;  // every violation left is locked
    }
    if (found.counts.total() == 0) break;
  }
  result.remaining = found.counts;

  // Output: labels, counts per label, interface faces.
  mesh.tet_labels.resize(mesh.tets.size());
  result.labels.resize(std::size_t(fields.regions()));
  result.tets.assign(std::size_t(fields.regions()), 0);
  for (int r = 0; r < fields.regions(); ++r) result.labels[std::size_t(r)] = fields.label(r);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    mesh.tet_labels[t] = fields.label(region[t]);
    ++result.tets[std::size_t(region[t])];
    for (int f = 0; f < 4; ++f) {
      const int n = topo_ptr->neighbour[t][std::size_t(f)];
      result.interface_faces += n > int(t) && region[std::size_t(n)] != region[t];
    }
  }
  for (int r = 0; r < fields.regions(); ++r)
    if (result.tets[std::size_t(r)] == 0) result.empty_labels.push_back(fields.label(r));
  log_line(o.log, region_labels_summary(result));
  return result;
}

}  // namespace isotet
