#include "lib/features/feature_curves.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

#include "lib/core/bucket_sort.h"
#include "lib/core/error.h"

namespace isotet {

namespace {

constexpr double kPi = 3.14159265358979323846;

void check_options(const FeatureCurveOptions& o) {
  if (!(o.feature_angle > 0.0 && o.feature_angle < 180.0))
    throw InputError(o.name + ": the feature angle must be in (0, 180) degrees");
  if (!(o.corner_angle > 0.0 && o.corner_angle < 180.0))
    throw InputError(o.name + ": the corner angle must be in (0, 180) degrees");
}

// A graph of feature edges over points, chained into polylines (shared by both inputs).
struct FeatureGraph {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<int, 2>> edges;
  std::vector<char> forced_corner;  // per point: a corner whatever its degree (non-manifold edge ends)
};

// Unit direction from `p` along the chain through neighbour `next`, walking on through degree-2
// points until the path is at least `min_length` long (0: the first segment), or zero if degenerate.
Eigen::Vector3d chain_direction(const FeatureGraph& g, const std::vector<std::vector<std::pair<int, int>>>& adj, int p,
                                int first_edge, double min_length) {
  int prev = p, edge = first_edge;
  int at = g.edges[edge][0] == p ? g.edges[edge][1] : g.edges[edge][0];
  double length = (g.points[at] - g.points[p]).norm();
  for (int steps = 0; length < min_length && adj[at].size() == 2 && at != p && steps < 64; ++steps) {
    const auto& [e0, o0] = adj[at][0];
    const auto& [e1, o1] = adj[at][1];
    const int next_edge = e0 == edge ? e1 : e0;
    const int next = e0 == edge ? o1 : o0;
    prev = at;
    at = next;
    edge = next_edge;
    length += (g.points[at] - g.points[prev]).norm();
  }
  const Eigen::Vector3d d = g.points[at] - g.points[p];
  const double n = d.norm();
  return n > 0 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::Zero();
}

// Chains g's edges into polylines, corners at degree ≠ 2, forced corners and turns sharper than
// corner_angle (the turn measured over paths of at least min_length either side).
void chain(const FeatureGraph& g, double corner_angle_deg, double min_length, FeatureCurves& out,
           bool point_ids) {
  const int n = int(g.points.size());
  std::vector<std::vector<std::pair<int, int>>> adj(n);  // (edge, other point)
  for (int e = 0; e < int(g.edges.size()); ++e) {
    adj[g.edges[e][0]].push_back({e, g.edges[e][1]});
    adj[g.edges[e][1]].push_back({e, g.edges[e][0]});
  }
  const double cos_corner = std::cos(corner_angle_deg * kPi / 180.0);
  std::vector<char> corner(n, 0);
  std::vector<double> turn(n, -2.0);  // cosine of the turn at degree-2 points (1 = straight)
  for (int p = 0; p < n; ++p) {
    if (adj[p].empty()) continue;
    if (adj[p].size() != 2 || g.forced_corner[p]) {
      corner[p] = 1;
      continue;
    }
    // Turn at p: the incoming direction is minus the direction towards the first neighbour.
    const Eigen::Vector3d a = chain_direction(g, adj, p, adj[p][0].first, min_length);
    const Eigen::Vector3d b = chain_direction(g, adj, p, adj[p][1].first, min_length);
    if (!a.isZero() && !b.isZero()) turn[p] = (-a).dot(b);
  }
  // A sharp turn spread over a few points of a sampled curve counts once: a point turning beyond
  // the corner angle is a corner unless a point within min_length along the chain turns more.
  for (int p = 0; p < n; ++p) {
    if (corner[p] || turn[p] == -2.0 || !(turn[p] < cos_corner)) continue;
    bool sharpest = true;
    for (const auto& [first_edge, first_next] : adj[p]) {
      int prev = p, at = first_next, edge = first_edge;
      double length = (g.points[at] - g.points[p]).norm();
      for (int steps = 0; sharpest && length <= min_length && at != p && steps < 64; ++steps) {
        if (turn[at] != -2.0 && (turn[at] < turn[p] || (turn[at] == turn[p] && at < p))) sharpest = false;
        if (adj[at].size() != 2) break;
        const int next_edge = adj[at][0].first == edge ? adj[at][1].first : adj[at][0].first;
        prev = at;
        at = g.edges[next_edge][0] == at ? g.edges[next_edge][1] : g.edges[next_edge][0];
        edge = next_edge;
        length += (g.points[at] - g.points[prev]).norm();
      }
    }
    if (sharpest) corner[p] = 1;
  }
  std::vector<char> used(g.edges.size(), 0);
  auto walk = [&](int start, int edge, bool stop_at_start) {
    FeatureCurve curve;
    std::vector<int> ids{start};
    int at = start;
    while (true) {
      used[edge] = 1;
      at = g.edges[edge][0] == at ? g.edges[edge][1] : g.edges[edge][0];
      if (corner[at] || (stop_at_start && at == start)) {
        if (!(stop_at_start && at == start && !corner[at])) ids.push_back(at);
        curve.closed = stop_at_start && at == start && !corner[at];
        break;
      }
      ids.push_back(at);
      int next = -1;
      for (const auto& [e, o] : adj[at])
        if (!used[e]) next = e;
      if (next < 0) break;  // cannot happen at a degree-2 point whose other edge is unused
      edge = next;
    }
    for (int id : ids) curve.points.push_back(g.points[id]);
    if (point_ids) curve.vertices = ids;
    out.curves.push_back(std::move(curve));
  };
  for (int p = 0; p < n; ++p)
    if (corner[p]) {
      out.corners.push_back(g.points[p]);
      if (point_ids) out.corner_vertices.push_back(p);
      for (const auto& [e, o] : adj[p])
        if (!used[e]) walk(p, e, false);
    }
  for (int e = 0; e < int(g.edges.size()); ++e)
    if (!used[e]) walk(g.edges[e][0], e, true);  // a loop without corners
}

int find_root(std::vector<int>& parent, int a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}

}  // namespace

FeatureCurves feature_curves_of_surface(const TriMesh& mesh, const FeatureCurveOptions& options) {
  check_options(options);
  mesh.validate(options.name);
  FeatureCurves out;
  // Weld vertices at equal positions (OBJ/STL exports split them along normal or UV seams).
  const int nv = int(mesh.vertices.size());
  std::vector<int> order(nv), weld(nv);
  std::iota(order.begin(), order.end(), 0);
  auto less = [&](int a, int b) {
    const auto &p = mesh.vertices[a], &q = mesh.vertices[b];
    return p[0] != q[0] ? p[0] < q[0] : p[1] != q[1] ? p[1] < q[1] : p[2] != q[2] ? p[2] < q[2] : a < b;
  };
  std::sort(order.begin(), order.end(), less);
  for (int i = 0; i < nv; ++i) {
    if (i > 0 && mesh.vertices[order[i]] == mesh.vertices[order[i - 1]]) {
      weld[order[i]] = weld[order[i - 1]];
    } else {
      weld[order[i]] = int(out.welded_vertices.size());
      out.welded_vertices.push_back(mesh.vertices[order[i]]);
    }
  }
  // Oriented edges of the non-degenerate triangles, sorted so that each edge's faces are adjacent.
  const int nt = int(mesh.triangles.size());
  std::vector<Eigen::Vector3d> normal(nt, Eigen::Vector3d::Zero());
  struct HalfEdge {
    int lo, hi, triangle;
    bool forward;  // lo → hi in the triangle's order
  };
  std::vector<HalfEdge> unsorted;
  unsorted.reserve(3 * std::size_t(nt));
  out.triangle_patch.assign(nt, -1);
  for (int t = 0; t < nt; ++t) {
    const std::array<int, 3> v{weld[mesh.triangles[t][0]], weld[mesh.triangles[t][1]], weld[mesh.triangles[t][2]]};
    const auto& w = out.welded_vertices;
    const Eigen::Vector3d c = (w[v[1]] - w[v[0]]).cross(w[v[2]] - w[v[0]]);
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2] || !(c.norm() > 0)) continue;
    normal[t] = c.normalized();
    for (int k = 0; k < 3; ++k) {
      const int a = v[k], b = v[(k + 1) % 3];
      unsorted.push_back({std::min(a, b), std::max(a, b), t, a < b});
    }
  }
  // Grouped by the smaller vertex (counting sort), then by (larger vertex, triangle) within a group.
  std::vector<std::size_t> half_start;
  std::vector<HalfEdge> half;
  bucket_sort(
      unsorted.size(), out.welded_vertices.size(), [&](std::size_t i) { return std::size_t(unsorted[i].lo); },
      [&](std::size_t i) { return unsorted[i]; }, half_start, half);
  for (std::size_t lo = 0; lo + 1 < half_start.size(); ++lo)
    std::sort(half.begin() + std::ptrdiff_t(half_start[lo]), half.begin() + std::ptrdiff_t(half_start[lo + 1]),
              [](const HalfEdge& x, const HalfEdge& y) { return x.hi != y.hi ? x.hi < y.hi : x.triangle < y.triangle; });
  FeatureGraph g;
  g.points = out.welded_vertices;
  g.forced_corner.assign(g.points.size(), 0);
  std::vector<int> parent(nt);
  std::iota(parent.begin(), parent.end(), 0);
  const double cos_feature = std::cos(options.feature_angle * kPi / 180.0);
  for (std::size_t i = 0; i < half.size();) {
    std::size_t j = i;
    while (j < half.size() && half[j].lo == half[i].lo && half[j].hi == half[i].hi) ++j;
    const std::size_t faces = j - i;
    bool feature = true;
    if (faces == 1) {
      ++out.hole_edges;
    } else if (faces == 2) {
      const HalfEdge &a = half[i], &b = half[i + 1];
      // Consistently oriented neighbours traverse the edge in opposite directions.
      const double sign = a.forward != b.forward ? 1.0 : -1.0;
      feature = sign * normal[a.triangle].dot(normal[b.triangle]) < cos_feature;
      if (feature)
        ++out.sharp_edges;
      else
        parent[find_root(parent, a.triangle)] = find_root(parent, b.triangle);
    } else {
      ++out.nonmanifold_edges;
      g.forced_corner[half[i].lo] = g.forced_corner[half[i].hi] = 1;
    }
    if (feature) g.edges.push_back({half[i].lo, half[i].hi});
    i = j;
  }
  std::vector<int> patch_of_root(nt, -1);
  for (int t = 0; t < nt; ++t) {
    if (normal[t].isZero()) continue;
    int& id = patch_of_root[find_root(parent, t)];
    if (id < 0) id = out.patch_count++;
    out.triangle_patch[t] = id;
  }
  chain(g, options.corner_angle, 0.0, out, true);
  return out;
}

FeatureCurves feature_curves_of_sdm(const Sdm& sdm, const FeatureCurveOptions& options) {
  check_options(options);
  sdm.validate(options.name);
  FeatureCurves out;
  const Grid& grid = sdm.grid;
  const std::array<int, 3> n = grid.size;
  if (n[0] < 2 || n[1] < 2 || n[2] < 2) return out;
  FeatureGraph g;
  // Points: a sample (kind 3) or the zero crossing on the sample edge from (i, j, k) along axis
  // `kind` (0-2), found once and shared by every face and box edge that meets it.
  std::unordered_map<std::uint64_t, int> point_of;
  auto value = [&](const std::array<int, 3>& s) { return sdm.at(s[0], s[1], s[2]); };
  auto point = [&](std::array<int, 3> s, int kind) {
    const std::uint64_t key = std::uint64_t(grid.index(s[0], s[1], s[2])) * 4 + std::uint64_t(kind);
    const auto [it, fresh] = point_of.try_emplace(key, int(g.points.size()));
    if (fresh) {
      Eigen::Vector3d u(s[0], s[1], s[2]);
      if (kind < 3) {
        std::array<int, 3> s1 = s;
        ++s1[kind];
        const double v0 = value(s), v1 = value(s1);
        u[kind] += v0 / (v0 - v1);  // the signs differ, so v0 ≠ v1
      }
      g.points.push_back(grid.world(u));
    }
    return it->second;
  };
  auto inside = [&](const std::array<int, 3>& s) { return value(s) < 0.0; };
  // Marching squares on the six faces of the sample box.
  for (int axis = 0; axis < 3; ++axis)
    for (int side : {0, n[axis] - 1}) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int b = 0; b + 1 < n[v]; ++b)
        for (int a = 0; a + 1 < n[u]; ++a) {
          std::array<std::array<int, 3>, 4> c;
          const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
          for (int k = 0; k < 4; ++k) {
            c[k][axis] = side;
            c[k][u] = a + du[k];
            c[k][v] = b + dv[k];
          }
          std::array<bool, 4> in;
          double mean = 0;
          for (int k = 0; k < 4; ++k) {
            in[k] = inside(c[k]);
            mean += 0.25 * value(c[k]);
          }
          // Cell edge k joins corners k and k+1; its crossing point (when their signs differ).
          auto crossing = [&](int k) {
            const auto &p = c[k], &q = c[(k + 1) % 4];
            const int along = p[u] != q[u] ? u : v;
            std::array<int, 3> lo = p;
            lo[along] = std::min(p[along], q[along]);
            return point(lo, along);
          };
          int changes = 0;
          for (int k = 0; k < 4; ++k) changes += in[k] != in[(k + 1) % 4];
          if (changes == 2) {
            int ends[2], m = 0;
            for (int k = 0; k < 4; ++k)
              if (in[k] != in[(k + 1) % 4]) ends[m++] = crossing(k);
            g.edges.push_back({ends[0], ends[1]});
          } else if (changes == 4) {
            // Saddle: cut off the corners whose sign differs from the cell's mean.
            const bool centre_in = mean < 0.0;
            for (int k = 0; k < 4; ++k)
              if (in[k] != centre_in) g.edges.push_back({crossing((k + 3) % 4), crossing(k)});
          }
        }
    }
  // The twelve box edges: their parts inside the object are creases of the cut object.
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (int su : {0, n[u] - 1})
      for (int sv : {0, n[v] - 1})
        for (int t = 0; t + 1 < n[axis]; ++t) {
          std::array<int, 3> p, q;
          p[axis] = t;
          q[axis] = t + 1;
          p[u] = q[u] = su;
          p[v] = q[v] = sv;
          const bool ip = inside(p), iq = inside(q);
          if (ip && iq)
            g.edges.push_back({point(p, 3), point(q, 3)});
          else if (ip != iq)
            g.edges.push_back({point(ip ? p : q, 3), point(p, axis)});
        }
  }
  g.forced_corner.assign(g.points.size(), 0);
  // Turns measured over a voxel: marching squares' short pieces near samples do not make corners.
  chain(g, options.corner_angle, grid.min_spacing(), out, false);
  return out;
}

}  // namespace isotet
