#include "lib/compress/worst_tet_smoothing.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "lib/numerics/tet_measures.h"

namespace isotet {
namespace {

// The mesh's worst values of the three measures, fixed for a sweep: they normalise the badness.
struct Bounds {
  double max_ar = 0, min_da = 180, max_da = 0, max_re = 0;
};

// The four terms of a tet's badness: each is 1 where the tet equals the mesh's worst value of
// that measure, below 1 where it is better. Badness = the largest term.
struct Terms {
  double term[4];
  double badness() const { return std::max({term[0], term[1], term[2], term[3]}); }
};

Terms terms_of(const TetShape& s, const Bounds& ref) {
  return {{s.aspect_ratio / ref.max_ar, ref.min_da / s.min_dihedral_deg,
           (180.0 - ref.max_da) / (180.0 - s.max_dihedral_deg), s.radius_edge / ref.max_re}};
}

// Smallest-norm point of the convex hull of `g` (Gilbert's algorithm; a handful of points).
// Minus that point is the direction along which all the active terms decrease fastest together
// (steepest descent of their maximum).
Eigen::Vector3d min_norm_in_hull(const std::vector<Eigen::Vector3d>& g) {
  Eigen::Vector3d w = g.front();
  for (int it = 0; it < 100; ++it) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < g.size(); ++i)
      if (g[i].dot(w) < g[best].dot(w)) best = i;
    const Eigen::Vector3d to = g[best] - w;
    const double gap = -w.dot(to);
    if (!(gap > 1e-12 * w.squaredNorm()) || !(to.squaredNorm() > 0)) break;
    w += std::min(1.0, gap / to.squaredNorm()) * to;
  }
  return w;
}

class Smoother {
 public:
  Smoother(TetMesh& mesh, const std::vector<bool>& boundary, const WorstTetSmoothingOptions& options)
      : mesh_(mesh), boundary_(boundary), options_(options), shapes_(mesh.tets.size()) {
    offsets_.assign(mesh.vertices.size() + 1, 0);
    for (const auto& tet : mesh.tets)
      for (int v : tet) ++offsets_[std::size_t(v) + 1];
    std::partial_sum(offsets_.begin(), offsets_.end(), offsets_.begin());
    star_.resize(std::size_t(offsets_.back()));
    std::vector<int> fill(offsets_.begin(), offsets_.end() - 1);
    for (std::size_t t = 0; t < mesh.tets.size(); ++t)
      for (int v : mesh.tets[t]) star_[std::size_t(fill[std::size_t(v)]++)] = int(t);
    const std::ptrdiff_t n = std::ptrdiff_t(mesh.tets.size());
#pragma omp parallel for schedule(static) if (n >= 4096)
    for (std::ptrdiff_t t = 0; t < n; ++t) shapes_[std::size_t(t)] = shape_of(int(t), -1, Eigen::Vector3d());
  }

  Bounds global_bounds() const {
    Bounds b;
    for (const TetShape& s : shapes_) {
      b.max_ar = std::max(b.max_ar, s.aspect_ratio);
      b.min_da = std::min(b.min_da, s.min_dihedral_deg);
      b.max_da = std::max(b.max_da, s.max_dihedral_deg);
      b.max_re = std::max(b.max_re, s.radius_edge);
    }
    return b;
  }

  // One sweep; returns the number of accepted moves.
  std::size_t sweep() {
    ref_ = global_bounds();
    // Worst tets, worst first (ties by index).
    std::vector<std::pair<double, int>> worst;
    for (std::size_t t = 0; t < shapes_.size(); ++t) {
      const double badness = terms_of(shapes_[t], ref_).badness();
      if (badness > options_.worst_fraction) worst.push_back({-badness, int(t)});
    }
    std::sort(worst.begin(), worst.end());
    std::vector<char> visited(mesh_.vertices.size(), 0);
    std::size_t moves = 0;
    for (const auto& entry : worst)
      for (int v : mesh_.tets[std::size_t(entry.second)]) {
        if (visited[std::size_t(v)] || !movable(v)) continue;
        visited[std::size_t(v)] = 1;
        moves += improve(v);
      }
    return moves;
  }

 private:
  bool movable(int v) const {
    if (!options_.fixed.empty() && options_.fixed[std::size_t(v)]) return false;
    return !boundary_[std::size_t(v)] || bool(options_.project_to_surface);
  }

  // Shape of tet t, with vertex `moved` (if ≥ 0) at `at`.
  TetShape shape_of(int t, int moved, const Eigen::Vector3d& at) const {
    const auto& tet = mesh_.tets[std::size_t(t)];
    const Eigen::Vector3d* p[4];
    for (int i = 0; i < 4; ++i) p[i] = tet[i] == moved ? &at : &mesh_.vertices[std::size_t(tet[i])];
    return tet_shape(*p[0], *p[1], *p[2], *p[3]);
  }

  // Largest badness over the tets around v with v moved to `at`; +∞ if one inverts.
  double star_badness(int v, const Eigen::Vector3d& at) const {
    double worst = 0;
    for (int k = offsets_[std::size_t(v)]; k < offsets_[std::size_t(v) + 1]; ++k) {
      const TetShape s = shape_of(star_[std::size_t(k)], v, at);
      if (!(s.six_signed_volume > 0)) return INFINITY;
      worst = std::max(worst, terms_of(s, ref_).badness());
    }
    return worst;
  }

  double shortest_star_edge(int v) const {
    double shortest = INFINITY;
    for (int k = offsets_[std::size_t(v)]; k < offsets_[std::size_t(v) + 1]; ++k) {
      const auto& tet = mesh_.tets[std::size_t(star_[std::size_t(k)])];
      for (const auto& e : kTetEdges)
        shortest = std::min(shortest, (mesh_.vertices[std::size_t(tet[e[0]])] - mesh_.vertices[std::size_t(tet[e[1]])]).norm());
    }
    return shortest;
  }

  // Accepted steps of vertex v, at most options_.moves_per_vertex.
  int improve(int v) {
    Eigen::Vector3d& x = mesh_.vertices[std::size_t(v)];
    int accepted = 0;
    for (int move = 0; move < options_.moves_per_vertex; ++move) {
      // The star's shapes at x are cached in shapes_ (kept current after every accepted move).
      double now = 0;
      for (int k = offsets_[std::size_t(v)]; k < offsets_[std::size_t(v) + 1]; ++k)
        now = std::max(now, terms_of(shapes_[std::size_t(star_[std::size_t(k)])], ref_).badness());
      if (!(now > options_.worst_fraction)) return accepted;
      const double length = shortest_star_edge(v);
      // Gradients (central differences in x) of the terms within 1% of the star's worst: the
      // measures are smooth almost everywhere, their maximum is not.
      const double eps = 1e-4 * length;
      std::vector<Eigen::Vector3d> gradients;
      for (int k = offsets_[std::size_t(v)]; k < offsets_[std::size_t(v) + 1]; ++k) {
        const int t = star_[std::size_t(k)];
        const Terms at = terms_of(shapes_[std::size_t(t)], ref_);
        for (int term = 0; term < 4; ++term) {
          if (!(at.term[term] >= 0.99 * now)) continue;
          Eigen::Vector3d g;
          for (int axis = 0; axis < 3; ++axis) {
            Eigen::Vector3d plus = x, minus = x;
            plus[axis] += eps;
            minus[axis] -= eps;
            g[axis] = (terms_of(shape_of(t, v, plus), ref_).term[term] -
                       terms_of(shape_of(t, v, minus), ref_).term[term]) / (2 * eps);
          }
          if (g.allFinite()) gradients.push_back(g);
        }
      }
      if (gradients.empty()) return accepted;
      if (boundary_[std::size_t(v)] && options_.surface_normal) {
        // A boundary vertex moves in the tangent plane (the projection would undo a normal move).
        const Eigen::Vector3d normal = options_.surface_normal(x);
        if (normal.allFinite())
          for (Eigen::Vector3d& g : gradients) g -= g.dot(normal) * normal;
      }
      const Eigen::Vector3d w = min_norm_in_hull(gradients);
      if (!(w.norm() * length > 1e-9)) return accepted;  // stationary: no direction improves all active terms
      const Eigen::Vector3d direction = -w.normalized();
      bool stepped = false;
      for (double step = 0.25 * length; step > 1e-3 * length; step *= 0.5) {
        Eigen::Vector3d trial = x + step * direction;
        if (boundary_[std::size_t(v)] && !options_.project_to_surface(trial)) continue;
        if (!(star_badness(v, trial) < now * (1 - 1e-9))) continue;
        x = trial;
        for (int k = offsets_[std::size_t(v)]; k < offsets_[std::size_t(v) + 1]; ++k)
          shapes_[std::size_t(star_[std::size_t(k)])] = shape_of(star_[std::size_t(k)], -1, x);
        stepped = true;
        break;
      }
      if (!stepped) return accepted;
      ++accepted;
    }
    return accepted;
  }

  TetMesh& mesh_;
  const std::vector<bool>& boundary_;
  const WorstTetSmoothingOptions& options_;
  std::vector<TetShape> shapes_;
  std::vector<int> offsets_, star_;  // tets around each vertex (CSR)
  Bounds ref_;
};

}  // namespace

WorstTetSmoothingResult smooth_worst_tets(TetMesh& mesh, const std::vector<bool>& boundary,
                                          const WorstTetSmoothingOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  WorstTetSmoothingResult result;
  if (mesh.tets.empty()) return result;
  Smoother smoother(mesh, boundary, options);
  const Bounds before = smoother.global_bounds();
  result.max_aspect_ratio_before = result.max_aspect_ratio_after = before.max_ar;
  result.min_dihedral_before = result.min_dihedral_after = before.min_da;
  result.max_dihedral_before = result.max_dihedral_after = before.max_da;
  result.max_radius_edge_before = result.max_radius_edge_after = before.max_re;
  // A flat or inverted tet leaves no finite bound to normalise by: nothing to compare moves with.
  if (!(before.min_da > 0) || !(before.max_da < 180) || !std::isfinite(before.max_ar) || !std::isfinite(before.max_re))
    return result;
  Bounds last = before;
  for (int sweep = 0; sweep < options.sweeps; ++sweep) {
    const std::size_t moves = smoother.sweep();
    ++result.sweeps;
    result.moves += moves;
    if (moves == 0) break;
    // Stop once a sweep gains less than `min_gain` (relative) on every one of the three bounds.
    const Bounds now = smoother.global_bounds();
    const double gain = std::max({1 - now.max_ar / last.max_ar, 1 - last.min_da / now.min_da,
                                  1 - (180 - last.max_da) / (180 - now.max_da), 1 - now.max_re / last.max_re});
    last = now;
    if (!(gain >= options.min_gain)) break;
  }
  const Bounds after = smoother.global_bounds();
  result.max_aspect_ratio_before = before.max_ar;
  result.min_dihedral_before = before.min_da;
  result.max_dihedral_before = before.max_da;
  result.max_aspect_ratio_after = after.max_ar;
  result.min_dihedral_after = after.min_da;
  result.max_dihedral_after = after.max_da;
  result.max_radius_edge_before = before.max_re;
  result.max_radius_edge_after = after.max_re;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace isotet
