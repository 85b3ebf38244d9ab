#include "lib/features/boundary_classification.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <queue>
#include <string>
#include <utility>

#include "lib/core/error.h"
#include "lib/numerics/bvh.h"

namespace isotet {

namespace {

double squared_distance_to_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).squaredNorm();
}

// The boundary as a graph: vertices (mesh indices), unique edges, adjacency with lengths.
struct BoundaryGraph {
  std::vector<std::array<int, 3>> faces;
  std::vector<int> vertices;                               // sorted mesh indices
  std::vector<std::vector<std::pair<int, double>>> adj;    // per mesh vertex
};

BoundaryGraph boundary_graph(const TetMesh& mesh) {
  BoundaryGraph g;
  g.faces = boundary_faces(mesh);
  g.vertices = boundary_vertices(g.faces);
  g.adj.resize(mesh.vertices.size());
  std::vector<std::pair<int, int>> edges;
  for (const auto& f : g.faces)
    for (int k = 0; k < 3; ++k) edges.push_back({std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3])});
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (const auto& [a, b] : edges) {
    const double l = (mesh.vertices[a] - mesh.vertices[b]).norm();
    g.adj[a].push_back({b, l});
    g.adj[b].push_back({a, l});
  }
  return g;
}

int nearest_vertex(const TetMesh& mesh, const std::vector<int>& candidates, const Eigen::Vector3d& p) {
  int best = -1;
  double best_d = INFINITY;
  for (int v : candidates) {
    const double d = (mesh.vertices[v] - p).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = v;
    }
  }
  return best;
}

// Points every ≤ h along a polyline (its vertices kept), with the index of the segment each lies on.
std::vector<std::pair<Eigen::Vector3d, int>> resample(const FeatureCurve& c, double h) {
  std::vector<std::pair<Eigen::Vector3d, int>> out;
  const int n = int(c.points.size());
  const int segments = c.closed ? n : n - 1;
  for (int s = 0; s < segments; ++s) {
    const Eigen::Vector3d &a = c.points[s], &b = c.points[(s + 1) % n];
    const int steps = std::max(1, int(std::ceil((b - a).norm() / h)));
    for (int k = 0; k < steps; ++k) out.push_back({a + (b - a) * (double(k) / steps), s});
  }
  if (!c.closed) out.push_back({c.points.back(), std::max(0, segments - 1)});
  return out;
}

}  // namespace

Eigen::Vector3d closest_point_on_polyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& points,
                                          bool closed) {
  if (points.empty()) return p;
  Eigen::Vector3d best = points[0];
  double best_d = (p - best).squaredNorm();
  const std::size_t n = points.size(), segments = closed ? n : n - 1;
  for (std::size_t s = 0; s < segments; ++s) {
    const Eigen::Vector3d &a = points[s], &b = points[(s + 1) % n];
    const Eigen::Vector3d ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector3d q = a + t * ab;
    const double d = (q - p).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = q;
    }
  }
  return best;
}

BoundaryClassification classify_boundary(const TetMesh& mesh, const FeatureCurves& features, const TriMesh* surface) {
  BoundaryClassification out;
  const int nv = int(mesh.vertices.size());
  out.kind.assign(nv, BoundaryClassification::Interior);
  out.owner.assign(nv, -1);
  const BoundaryGraph g = boundary_graph(mesh);
  if (g.faces.empty()) {
    if (!features.empty()) throw InputError("boundary classification: the mesh has no boundary faces");
    return out;
  }
  for (int v : g.vertices) out.kind[v] = BoundaryClassification::Patch;
  std::vector<double> lengths;
  for (int v : g.vertices)
    for (const auto& [w, l] : g.adj[v])
      if (w > v) lengths.push_back(l);
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  const double h = lengths[lengths.size() / 2];
  out.spacing = h;

  // 1. Corners.
  for (std::size_t c = 0; c < features.corners.size(); ++c) {
    const int v = nearest_vertex(mesh, g.vertices, features.corners[c]);
    out.corner_vertex.push_back(v);
    out.kind[v] = BoundaryClassification::Corner;
    out.owner[v] = int(c);
  }
  auto corner_at = [&](const Eigen::Vector3d& p) {
    for (std::size_t c = 0; c < features.corners.size(); ++c)
      if (features.corners[c] == p) return out.corner_vertex[c];
    return -1;
  };

  // 2. Chains: bounded Dijkstra between consecutive sample vertices, near the polyline.
  std::vector<double> dist(nv, INFINITY);
  std::vector<int> prev(nv, -1), touched;
  for (std::size_t ci = 0; ci < features.curves.size(); ++ci) {
    const FeatureCurve& curve = features.curves[ci];
    const auto samples = resample(curve, h);
    std::vector<int> stops, stop_segment;  // sample vertices, and the polyline segment of each
    for (std::size_t s = 0; s < samples.size(); ++s) {
      int v = -1;
      if (!curve.closed && (s == 0 || s + 1 == samples.size())) v = corner_at(samples[s].first);
      if (v < 0) v = nearest_vertex(mesh, g.vertices, samples[s].first);
      if (stops.empty() || stops.back() != v) {
        stops.push_back(v);
        stop_segment.push_back(samples[s].second);
      }
    }
    if (curve.closed && stops.size() > 1 && stops.front() == stops.back()) {
      stops.pop_back();
      stop_segment.pop_back();
    }
    std::vector<int> chain{stops[0]};
    bool failed = false;
    const std::size_t legs = curve.closed ? stops.size() : stops.size() - 1;
    const int np = int(curve.points.size());
    for (std::size_t leg = 0; leg < legs && stops.size() > 1; ++leg) {
      const int from = stops[leg], to = stops[(leg + 1) % stops.size()];
      // The part of the polyline this leg follows: its stops' segments and two more on each side.
      const int segments = curve.closed ? np : np - 1;
      int first = stop_segment[leg] - 2, last = stop_segment[(leg + 1) % stops.size()] + 2;
      if (last < first + 2) last += segments;  // a closed curve's last leg wraps around
      if (last - first + 1 > segments || !curve.closed) {
        first = curve.closed ? 0 : std::max(first, 0);
        last = curve.closed ? segments - 1 : std::min(last, segments - 1);
      }
      auto edge_cost = [&](int a, int b, double l) {
        const Eigen::Vector3d m = 0.5 * (mesh.vertices[a] + mesh.vertices[b]);
        double d2 = INFINITY;
        for (int k = first; k <= last; ++k) {
          const int s = ((k % segments) + segments) % segments;
          d2 = std::min(d2, squared_distance_to_segment(m, curve.points[s], curve.points[(s + 1) % np]));
        }
        return l * (1.0 + 10.0 * d2 / (h * h));
      };
      for (int t : touched) {
        dist[t] = INFINITY;
        prev[t] = -1;
      }
      touched.clear();
      using Item = std::pair<double, int>;
      std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
      dist[from] = 0;
      touched.push_back(from);
      queue.push({0.0, from});
      const double reach = 4.0 * ((mesh.vertices[to] - mesh.vertices[from]).norm() + h);
      while (!queue.empty()) {
        const auto [d, v] = queue.top();
        queue.pop();
        if (d > dist[v]) continue;
        if (v == to) break;
        for (const auto& [w, l] : g.adj[v]) {
          if (w != to && out.kind[w] != BoundaryClassification::Patch) continue;  // other chains, corners
          if ((mesh.vertices[w] - mesh.vertices[from]).norm() > reach) continue;
          const double nd = d + edge_cost(v, w, l);
          if (nd < dist[w]) {
            if (dist[w] == INFINITY) touched.push_back(w);
            dist[w] = nd;
            prev[w] = v;
            queue.push({nd, w});
          }
        }
      }
      if (dist[to] == INFINITY) {  // the boundary cannot carry this curve: it stays unconstrained
        failed = true;
        break;
      }
      std::vector<int> path;
      for (int v = to; v != from; v = prev[v]) path.push_back(v);
      std::reverse(path.begin(), path.end());
      for (int v : path) {
        if (!(curve.closed && leg + 1 == legs && v == stops[0])) chain.push_back(v);
        if (out.kind[v] == BoundaryClassification::Patch) {
          out.kind[v] = BoundaryClassification::Curve;
          out.owner[v] = int(ci);
        }
      }
    }
    if (failed) {  // undo this curve's vertices (corners stay corners)
      for (int v : chain)
        if (out.kind[v] == BoundaryClassification::Curve && out.owner[v] == int(ci)) {
          out.kind[v] = BoundaryClassification::Patch;
          out.owner[v] = -1;
        }
      out.skipped_curves.push_back(int(ci));
      out.curve_chains.emplace_back();
      continue;
    }
    // A chain through two sides of one boundary triangle would flatten it on the curve: take its
    // third side instead (repeated until no such detour is left).
    for (bool changed = true; changed && chain.size() > 2;) {
      changed = false;
      const std::size_t n = chain.size();
      for (std::size_t i = 0; i < n && chain.size() > 2; ++i) {
        if (!curve.closed && (i == 0 || i + 1 >= chain.size())) continue;
        const std::size_t m = chain.size();
        const int a = chain[(i + m - 1) % m], b = chain[i % m], c = chain[(i + 1) % m];
        if (out.kind[b] == BoundaryClassification::Corner) continue;
        bool adjacent = false;
        for (const auto& [w, l] : g.adj[a]) adjacent |= w == c;
        if (!adjacent) continue;
        out.kind[b] = BoundaryClassification::Patch;
        out.owner[b] = -1;
        chain.erase(chain.begin() + std::ptrdiff_t(i % m));
        changed = true;
        break;
      }
    }
    if (out.kind[chain[0]] == BoundaryClassification::Patch) {
      out.kind[chain[0]] = BoundaryClassification::Curve;
      out.owner[chain[0]] = int(ci);
    }
    out.curve_chains.push_back(std::move(chain));
  }

  // 3. Regions of boundary faces across non-chain edges.
  std::map<std::pair<int, int>, std::vector<int>> faces_of_edge;
  for (int f = 0; f < int(g.faces.size()); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = g.faces[f][k], b = g.faces[f][(k + 1) % 3];
      faces_of_edge[{std::min(a, b), std::max(a, b)}].push_back(f);
    }
  std::map<std::pair<int, int>, bool> chain_edge;
  for (std::size_t ci = 0; ci < out.curve_chains.size(); ++ci) {
    const auto& ch = out.curve_chains[ci];
    const std::size_t n = ch.size(), m = features.curves[ci].closed ? n : n - 1;
    for (std::size_t i = 0; i < m && n > 1; ++i)
      chain_edge[{std::min(ch[i], ch[(i + 1) % n]), std::max(ch[i], ch[(i + 1) % n])}] = true;
  }
  std::vector<int> region(g.faces.size(), -1);
  for (int seed = 0; seed < int(g.faces.size()); ++seed) {
    if (region[seed] >= 0) continue;
    const int id = out.regions++;
    std::vector<int> stack{seed};
    region[seed] = id;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const int a = g.faces[f][k], b = g.faces[f][(k + 1) % 3];
        const std::pair<int, int> e{std::min(a, b), std::max(a, b)};
        if (chain_edge.count(e)) continue;
        for (int o : faces_of_edge[e])
          if (region[o] < 0) {
            region[o] = id;
            stack.push_back(o);
          }
      }
    }
  }
  for (int f = 0; f < int(g.faces.size()); ++f)
    for (int v : g.faces[f])
      if (out.kind[v] == BoundaryClassification::Patch) out.owner[v] = region[f];

  // Regions → input patches by a vote of their vertices' nearest input triangles.
  out.region_patch.assign(out.regions, -1);
  if (surface && !surface->triangles.empty() && features.triangle_patch.size() == surface->triangles.size()) {
    const TriangleBvh bvh(*surface);
    std::vector<std::map<int, int>> votes(out.regions);
    for (int v : g.vertices)
      if (out.kind[v] == BoundaryClassification::Patch) {
        const int t = bvh.closest(mesh.vertices[v]).triangle;
        if (t >= 0 && features.triangle_patch[t] >= 0) ++votes[out.owner[v]][features.triangle_patch[t]];
      }
    for (int r = 0; r < out.regions; ++r) {
      int best = 0;
      for (const auto& [patch, count] : votes[r])
        if (count > best) {
          best = count;
          out.region_patch[r] = patch;
        }
    }
  }
  return out;
}

namespace {

// Smallest angle of triangle (a, b, c), degrees; 0 for a degenerate one.
double smallest_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d p[3] = {a, b, c};
  double smallest = 180;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d u = p[(k + 1) % 3] - p[k], w = p[(k + 2) % 3] - p[k];
    const double nu = u.norm(), nw = w.norm();
    if (!(nu > 0 && nw > 0)) return 0;
    smallest = std::min(smallest, std::atan2(u.cross(w).norm(), u.dot(w)) * 180.0 / M_PI);
  }
  return smallest;
}

}  // namespace

FeatureRelease release_flattening_constraints(const TetMesh& mesh, const BoundaryClassification& classes,
                                              const ConstraintProjection& project, double min_angle_deg,
                                              std::vector<signed char>& constrained) {
  if (constrained.size() != mesh.vertices.size() || classes.kind.size() != mesh.vertices.size())
    throw InputError("feature release: one constraint flag and one class per mesh vertex needed");
  if (!(min_angle_deg > 0 && min_angle_deg < 60)) throw InputError("feature release: min_angle_deg must be in (0, 60)");
  FeatureRelease out;
  const std::vector<std::array<int, 3>> faces = boundary_faces(mesh);
  std::vector<Eigen::Vector3d> target(mesh.vertices.size());
  auto place = [&](int v) {
    target[std::size_t(v)] = constrained[std::size_t(v)] ? project(v, mesh.vertices[std::size_t(v)])
                                                         : mesh.vertices[std::size_t(v)];
  };
  for (const auto& f : faces)
    for (int v : f) place(v);
  // Release order within a face: patch vertices, then curve vertices, corners last.
  const int order[3] = {BoundaryClassification::Patch, BoundaryClassification::Curve, BoundaryClassification::Corner};
  for (out.passes = 1; out.passes <= 16; ++out.passes) {
    std::vector<int> release;
    std::size_t flat = 0;
    for (const auto& f : faces) {
      if (!(constrained[std::size_t(f[0])] || constrained[std::size_t(f[1])] || constrained[std::size_t(f[2])])) continue;
      // Flattened by the constraints: below the bound, and flatter than the face is where it is now
      // (a face the candidate itself has that thin is no constraint's doing; releasing cannot help).
      const double projected =
          smallest_angle_deg(target[std::size_t(f[0])], target[std::size_t(f[1])], target[std::size_t(f[2])]);
      if (projected >= min_angle_deg ||
          projected >= smallest_angle_deg(mesh.vertices[std::size_t(f[0])], mesh.vertices[std::size_t(f[1])],
                                          mesh.vertices[std::size_t(f[2])]))
        continue;
      ++flat;
      // Of the first kind present, the vertex whose release opens the face most (ties: first in the face).
      for (int kind : order) {
        int best = -1;
        double best_angle = -1;
        for (int k = 0; k < 3; ++k) {
          const int v = f[std::size_t(k)];
          if (!constrained[std::size_t(v)] || classes.kind[std::size_t(v)] != kind) continue;
          Eigen::Vector3d q[3] = {target[std::size_t(f[0])], target[std::size_t(f[1])], target[std::size_t(f[2])]};
          q[k] = mesh.vertices[std::size_t(v)];
          const double angle = smallest_angle_deg(q[0], q[1], q[2]);
          if (angle > best_angle) {
            best_angle = angle;
            best = v;
          }
        }
        if (best >= 0) {
          release.push_back(best);
          break;
        }
      }
    }
    if (out.passes == 1) out.flat_faces = flat;
    if (release.empty()) break;
    std::sort(release.begin(), release.end());
    release.erase(std::unique(release.begin(), release.end()), release.end());
    for (int v : release) {
      constrained[std::size_t(v)] = 0;
      place(v);
    }
    out.released_vertices += release.size();
  }
  out.passes = std::min(out.passes, 16);
  return out;
}

struct PatchProjector::Impl {
  std::vector<TriMesh> meshes;
  std::vector<std::unique_ptr<TriangleBvh>> trees;
};

PatchProjector::PatchProjector(const TriMesh& surface, const std::vector<int>& triangle_patch)
    : impl_(std::make_unique<Impl>()) {
  if (triangle_patch.size() != surface.triangles.size())
    throw InputError("patch projection: one patch per triangle needed");
  int patches = 0;
  for (int p : triangle_patch) patches = std::max(patches, p + 1);
  impl_->meshes.resize(patches);
  for (auto& m : impl_->meshes) m.vertices = surface.vertices;
  for (std::size_t t = 0; t < surface.triangles.size(); ++t)
    if (triangle_patch[t] >= 0) impl_->meshes[triangle_patch[t]].triangles.push_back(surface.triangles[t]);
  for (const auto& m : impl_->meshes) impl_->trees.push_back(std::make_unique<TriangleBvh>(m));
}

PatchProjector::~PatchProjector() = default;

int PatchProjector::patches() const { return int(impl_->meshes.size()); }

Eigen::Vector3d PatchProjector::closest(const Eigen::Vector3d& p, int patch) const {
  if (patch < 0 || patch >= patches()) throw InputError("patch projection: patch " + std::to_string(patch) + " out of range");
  const TriangleBvh::Hit hit = impl_->trees[patch]->closest(p);
  return hit.triangle >= 0 ? hit.point : p;
}

}  // namespace isotet
