#include "lib/compress/worst_tet_smoothing.h"

#include <Eigen/SVD>
#include <LBFGS.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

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

// The largest relative gain on any of the four bounds from `last` to `now`.
double gain_of(const Bounds& last, const Bounds& now) {
  return std::max({1 - now.max_ar / last.max_ar, 1 - last.min_da / now.min_da,
                   1 - (180 - last.max_da) / (180 - now.max_da), 1 - now.max_re / last.max_re});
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

  // Sets the reference bounds to the mesh's and returns the tets of badness above `fraction` as
  // (−badness, tet), worst first (ties by index).
  std::vector<std::pair<double, int>> worst_tets(double fraction) {
    ref_ = global_bounds();
    std::vector<std::pair<double, int>> worst;
    for (std::size_t t = 0; t < shapes_.size(); ++t) {
      const double badness = terms_of(shapes_[t], ref_).badness();
      if (badness > fraction) worst.push_back({-badness, int(t)});
    }
    std::sort(worst.begin(), worst.end());
    return worst;
  }

  // One sweep; returns the number of accepted moves.
  std::size_t sweep() {
    const std::vector<std::pair<double, int>> worst = worst_tets(options_.worst_fraction);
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

  // One joint round (see the header); returns the clusters whose move was accepted.
  std::size_t joint_round(std::size_t& clusters_tried) {
    std::vector<std::pair<double, int>> seeds = worst_tets(options_.joint_fraction);
    if (seeds.size() > std::size_t(options_.joint_max_tets)) seeds.resize(std::size_t(options_.joint_max_tets));
    // Active vertices: the movable corners of the seeds (adding their neighbours gained nothing
    // measurable and cost 7 %: docs/decisions.md#compress-joint-smoothing).
    std::vector<char> active(mesh_.vertices.size(), 0);
    for (const auto& e : seeds)
      for (int v : mesh_.tets[std::size_t(e.second)])
        if (movable(v)) active[std::size_t(v)] = 1;
    // Clusters: active vertices joined through a common tet (union-find; the smallest index names it).
    std::vector<int> parent(mesh_.vertices.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int v) {
      while (parent[std::size_t(v)] != v) v = parent[std::size_t(v)] = parent[std::size_t(parent[std::size_t(v)])];
      return v;
    };
    std::vector<int> tets;
    for (std::size_t t = 0; t < mesh_.tets.size(); ++t) {
      int first = -1;
      for (int v : mesh_.tets[t]) {
        if (!active[std::size_t(v)]) continue;
        if (first < 0) {
          first = v;
        } else {
          const int a = find(first), b = find(v);
          if (a != b) parent[std::size_t(std::max(a, b))] = std::min(a, b);
        }
      }
      if (first >= 0) tets.push_back(int(t));
    }
    std::vector<int> cluster_of(mesh_.vertices.size(), -1), roots;
    std::vector<std::vector<int>> vertices, cluster_tets;
    for (std::size_t v = 0; v < mesh_.vertices.size(); ++v) {
      if (!active[v]) continue;
      const int r = find(int(v));
      if (cluster_of[std::size_t(r)] < 0) {
        cluster_of[std::size_t(r)] = int(vertices.size());
        vertices.emplace_back();
        cluster_tets.emplace_back();
      }
      vertices[std::size_t(cluster_of[std::size_t(r)])].push_back(int(v));
    }
    for (int t : tets)
      for (int v : mesh_.tets[std::size_t(t)])
        if (active[std::size_t(v)]) {
          cluster_tets[std::size_t(cluster_of[std::size_t(find(v))])].push_back(t);
          break;
        }
    clusters_tried += vertices.size();
    // Clusters share no tet and no moving vertex: solved in parallel, each the same as alone.
    std::size_t accepted = 0;
    const std::ptrdiff_t n = std::ptrdiff_t(vertices.size());
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : accepted)
    for (std::ptrdiff_t c = 0; c < n; ++c) accepted += solve_cluster(vertices[std::size_t(c)], cluster_tets[std::size_t(c)]);
    return accepted;
  }

 private:
  // The joint problem of one cluster: variables z (per vertex 3 offsets, or 2 tangent coordinates
  // on the boundary, in units of the cluster's shortest edge), objective the soft maximum
  // F = m + log Σ exp(β (term − m)) / β over 14 terms of every tet of the cluster: per edge e
  // MiDA/θ_e and (180° − MaDA)/(180° − θ_e), and AR/MaAR, RE/MaRE (the mesh's bounds: the sweeps'
  // badness with the min and max dihedral split per edge, so each term is smooth almost everywhere),
  // with its exact gradient (tet_measures.h; on the boundary through the tangent plane of the
  // projected point, the derivative of a projection onto a smooth surface).
  struct Cluster {
    const Smoother* self = nullptr;
    std::vector<int> vertices;            // the active vertices
    std::vector<int> tets;                // the tets with an active corner
    std::vector<Eigen::Vector3d> origin;  // their start positions
    std::vector<Eigen::Matrix3d> frame;   // columns: the directions of their variables
    std::vector<int> dofs;                // 3, 2 on the surface, 0 for a boundary vertex off it (held);
                                          // constrained: the directions its map keeps (0 at a corner)
    std::vector<char> slides;             // constrained: placed by options.constrained_move
    std::vector<int> first_dof;
    std::vector<std::array<int, 4>> corner;  // per tet: local active index of each corner, or -1
    double unit = 1;
    double beta = 30;
    double best_max = std::numeric_limits<double>::infinity();  // the smallest largest term seen
    Eigen::VectorXd best_z;                                    // where

    bool position(std::size_t i, const Eigen::VectorXd& z, Eigen::Vector3d& p) const {
      p = origin[i];
      if (dofs[i] == 0) return true;  // held
      for (int d = 0; d < dofs[i]; ++d) p += unit * z[first_dof[i] + d] * frame[i].col(d);
      if (slides[i]) return self->options_.constrained_move(vertices[i], origin[i], p);
      if (dofs[i] == 2) return self->options_.project_to_surface(p);
      return true;  // 3: interior
    }
    const Eigen::Vector3d& corner_position(std::size_t k, int q, const std::vector<Eigen::Vector3d>& at) const {
      const int i = corner[k][std::size_t(q)];
      return i < 0 ? self->mesh_.vertices[std::size_t(self->mesh_.tets[std::size_t(tets[k])][std::size_t(q)])]
                   : at[std::size_t(i)];
    }
    double operator()(const Eigen::VectorXd& z, Eigen::VectorXd& grad) {
      constexpr double kInf = std::numeric_limits<double>::infinity();
      constexpr double kDeg = 180.0 / 3.14159265358979323846;
      std::vector<Eigen::Vector3d> at(vertices.size());
      for (std::size_t i = 0; i < vertices.size(); ++i)
        if (!position(i, z, at[i])) return kInf;
      const Bounds& ref = self->ref_;
      // Terms and their gradients with respect to each tet's corners.
      const std::size_t nt = tets.size();
      std::vector<std::array<double, 14>> term(nt);   // the terms, then their exponentials (below)
      std::vector<std::array<double, 12>> slope(nt);   // ∂term/∂θ (per radian)
      std::vector<std::array<std::array<Eigen::Vector3d, 4>, 6>> dtheta(nt);
      std::vector<std::array<std::array<Eigen::Vector3d, 4>, 2>> dratio(nt);  // ∂(AR/MaAR), ∂(RE/MaRE)
      double shift = -kInf;
      for (std::size_t k = 0; k < nt; ++k) {
        Eigen::Vector3d p[4];
        for (int q = 0; q < 4; ++q) p[q] = corner_position(k, q, at);
        if (!(six_signed_volume(p[0], p[1], p[2], p[3]) > 0)) return kInf;
        double theta[6];
        Eigen::Vector3d g[6][4];
        dihedral_angles_with_gradients(p, theta, g);
        for (int e = 0; e < 6; ++e) {
          const double deg = theta[e] * kDeg;
          term[k][std::size_t(e)] = ref.min_da / deg;
          slope[k][std::size_t(e)] = -ref.min_da / (deg * deg) * kDeg;
          term[k][std::size_t(6 + e)] = (180.0 - ref.max_da) / (180.0 - deg);
          slope[k][std::size_t(6 + e)] = (180.0 - ref.max_da) / ((180.0 - deg) * (180.0 - deg)) * kDeg;
          for (int q = 0; q < 4; ++q) dtheta[k][std::size_t(e)][std::size_t(q)] = g[e][q];
        }
        double ar = 0, re = 0;
        Eigen::Vector3d gar[4], gre[4];
        ratios_with_gradients(p, ar, gar, re, gre);
        term[k][12] = ar / ref.max_ar;
        term[k][13] = re / ref.max_re;
        for (int q = 0; q < 4; ++q) {
          dratio[k][0][std::size_t(q)] = gar[q] / ref.max_ar;
          dratio[k][1][std::size_t(q)] = gre[q] / ref.max_re;
        }
        for (int x = 0; x < 14; ++x) {
          if (!std::isfinite(term[k][std::size_t(x)])) return kInf;
          shift = std::max(shift, term[k][std::size_t(x)]);
        }
      }
      // Each term's exp(β (term − shift)), computed once: the sum and the gradient's weights.
      double total = 0;
      for (std::size_t k = 0; k < nt; ++k)
        for (double& x : term[k]) total += x = std::exp(beta * (x - shift));
      const double f = shift + std::log(total) / beta;
      // ∇F in positions, then through each vertex's variables.
      std::vector<Eigen::Vector3d> gp(vertices.size(), Eigen::Vector3d::Zero());
      for (std::size_t k = 0; k < nt; ++k)
        for (int e = 0; e < 6; ++e) {
          const double w = (term[k][std::size_t(e)] * slope[k][std::size_t(e)] +
                            term[k][std::size_t(6 + e)] * slope[k][std::size_t(6 + e)]) / total;
          for (int q = 0; q < 4; ++q) {
            const int i = corner[k][std::size_t(q)];
            if (i >= 0) gp[std::size_t(i)] += w * dtheta[k][std::size_t(e)][std::size_t(q)];
          }
        }
      for (std::size_t k = 0; k < nt; ++k)
        for (int r = 0; r < 2; ++r) {
          const double w = term[k][std::size_t(12 + r)] / total;
          for (int q = 0; q < 4; ++q) {
            const int i = corner[k][std::size_t(q)];
            if (i >= 0) gp[std::size_t(i)] += w * dratio[k][std::size_t(r)][std::size_t(q)];
          }
        }
      for (std::size_t i = 0; i < vertices.size(); ++i) {
        Eigen::Vector3d g = gp[i];
        // A constrained vertex's map: its Jacobian at the start is about the projector onto the
        // frame's columns, so the gradient is taken along them (approximate off the start; the
        // judge is exact).
        if (dofs[i] == 2 && !slides[i]) {  // the projection's derivative on the surface: the tangent plane's projector
          const Eigen::Vector3d n = self->options_.surface_normal(at[i]);
          if (n.allFinite()) g -= g.dot(n) * n;
        }
        for (int d = 0; d < dofs[i]; ++d) grad[first_dof[i] + d] = unit * g.dot(frame[i].col(d));
      }
      // The largest term is the cluster's badness (the judge's measure): keep the point where it was
      // smallest. F exceeds it by up to log(#terms)/β and may trade it for fewer near-worst terms.
      if (shift < best_max) best_max = shift, best_z = z;
      return f;
    }
  };

  // Solves one cluster; writes its vertices and their tets' shapes when the cluster's largest
  // badness (the four measures, as the sweeps judge: aspect and radius-edge ratio included) drops.
  // Returns 1 if accepted.
  std::size_t solve_cluster(const std::vector<int>& vertices, const std::vector<int>& tets) {
    Cluster c;
    c.self = this;
    c.vertices = vertices;
    c.tets = tets;
    c.beta = options_.joint_sharpness;
    double shortest = std::numeric_limits<double>::infinity(), before = 0;
    for (int t : tets) {
      before = std::max(before, terms_of(shapes_[std::size_t(t)], ref_).badness());
      const auto& tet = mesh_.tets[std::size_t(t)];
      for (const auto& e : kTetEdges)
        shortest = std::min(shortest, (mesh_.vertices[std::size_t(tet[e[0]])] - mesh_.vertices[std::size_t(tet[e[1]])]).norm());
    }
    if (!(shortest > 0) || !std::isfinite(before)) return 0;
    c.unit = shortest;
    int total_dofs = 0;
    for (int v : vertices) {
      const Eigen::Vector3d& p = mesh_.vertices[std::size_t(v)];
      c.origin.push_back(p);
      Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();
      int dofs = 3;
      const bool slides = constrained(v);
      if (slides) {
        // The directions its map keeps: the map's Jacobian at p (central differences),
        // orthonormalised; a singular value above ½ is a variable (1 on a curve, 2 on a patch or an
        // interface, 0 at a corner). Held when the map refuses, or moves p and so inverts a tet.
        const double eps = 1e-4 * shortest;
        Eigen::Vector3d plus[3], minus[3];
        bool maps = axis_neighbours(v, p, eps, plus, minus);
        Eigen::Matrix3d jacobian;
        for (int axis = 0; axis < 3; ++axis) jacobian.col(axis) = (plus[axis] - minus[axis]) / (2 * eps);
        Eigen::Vector3d on = p;
        maps = maps && jacobian.allFinite() && place(v, p, on) &&
               can_start_from(v, p, on, shortest);
        dofs = 0;
        if (maps) {
          const Eigen::JacobiSVD<Eigen::Matrix3d> svd(jacobian, Eigen::ComputeFullU);
          const Eigen::Vector3d singular = svd.singularValues();
          dofs = int((singular.array() > 0.5).count());
          frame = svd.matrixU();
        }
      } else if (boundary_[std::size_t(v)]) {
        // On the surface: 2 tangent variables. Off it (a projection compress had to cut back): the
        // same, starting from its projection, when that inverts none of its tets; else (or without
        // a normal there) it stays where it is, since a variable's projection would invert a tet.
        Eigen::Vector3d on = p;
        Eigen::Vector3d normal = options_.surface_normal ? options_.surface_normal(p) : Eigen::Vector3d(0, 0, 0);
        const bool projects = options_.project_to_surface(on) && normal.allFinite() && normal.norm() > 0.5;
        dofs = projects && can_start_from(v, p, on, shortest) ? 2 : 0;
        if (dofs == 0) normal = Eigen::Vector3d::UnitZ();
        normal.normalize();
        Eigen::Vector3d t1 = normal.cross(std::abs(normal.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY());
        t1.normalize();
        frame.col(0) = t1;
        frame.col(1) = normal.cross(t1);
      }
      c.frame.push_back(frame);
      c.dofs.push_back(dofs);
      c.slides.push_back(slides);
      c.first_dof.push_back(total_dofs);
      total_dofs += dofs;
    }
    // Local indices: active vertex -> position in `vertices` (sorted ascending).
    auto local_index = [&](int v) {
      const auto it = std::lower_bound(vertices.begin(), vertices.end(), v);
      return it != vertices.end() && *it == v ? int(it - vertices.begin()) : -1;
    };
    c.corner.resize(tets.size());
    for (std::size_t k = 0; k < tets.size(); ++k)
      for (int q = 0; q < 4; ++q) c.corner[k][std::size_t(q)] = local_index(mesh_.tets[std::size_t(tets[k])][std::size_t(q)]);
    LBFGSpp::LBFGSParam<double> param;
    param.m = 6;
    param.max_iterations = options_.joint_iterations;
    param.epsilon = 1e-6;
    param.past = 3;
    param.delta = 1e-6;
    param.max_linesearch = 30;
    LBFGSpp::LBFGSSolver<double> solver(param);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(total_dofs);
    double fz = 0;
    try {
      solver.minimize(c, z, fz);
    } catch (const std::exception&) {
      // Line search stalled at a kink of the soft maximum: the best point seen is the answer.
    }
    if (c.best_z.size() != z.size()) return 0;
    std::vector<Eigen::Vector3d> at(vertices.size());
    for (std::size_t i = 0; i < vertices.size(); ++i)
      if (!c.position(i, c.best_z, at[i])) return 0;
    // The exact judge: every tet valid and the cluster's worst badness lower than before.
    std::vector<TetShape> shapes(tets.size());
    double after = 0;
    for (std::size_t k = 0; k < tets.size(); ++k) {
      shapes[k] = tet_shape(c.corner_position(k, 0, at), c.corner_position(k, 1, at), c.corner_position(k, 2, at),
                            c.corner_position(k, 3, at));
      if (!(shapes[k].six_signed_volume > 0)) return 0;
      after = std::max(after, terms_of(shapes[k], ref_).badness());
    }
    if (!(after < before * (1 - 1e-9))) return 0;
    for (std::size_t i = 0; i < vertices.size(); ++i) mesh_.vertices[std::size_t(vertices[i])] = at[i];
    for (std::size_t k = 0; k < tets.size(); ++k) shapes_[std::size_t(tets[k])] = shapes[k];
    return 1;
  }

  bool constrained(int v) const { return !options_.fixed.empty() && options_.fixed[std::size_t(v)]; }

  bool movable(int v) const {
    if (constrained(v)) return bool(options_.constrained_move);
    return !boundary_[std::size_t(v)] || bool(options_.project_to_surface);
  }

  // Where vertex v, at `from`, lands when asked for `to`: a constrained vertex through its map, a
  // boundary vertex projected onto the surface; false when it cannot go there.
  bool place(int v, const Eigen::Vector3d& from, Eigen::Vector3d& to) const {
    if (constrained(v)) return options_.constrained_move(v, from, to);
    if (boundary_[std::size_t(v)]) return options_.project_to_surface(to);
    return true;
  }

  // Whether vertex v, at p, may start a joint round from `on` (its projection or mapped point):
  // it is p already (within 1e-9 of `length`), or it inverts none of v's tets.
  bool can_start_from(int v, const Eigen::Vector3d& p, const Eigen::Vector3d& on, double length) const {
    return (on - p).norm() <= 1e-9 * length || std::isfinite(star_badness(v, on));
  }

  // The points x ± eps along each axis, for central differences; a constrained vertex's through its
  // map (so the differences follow its curve or patch). False when the map refuses one.
  bool axis_neighbours(int v, const Eigen::Vector3d& x, double eps, Eigen::Vector3d plus[3], Eigen::Vector3d minus[3]) const {
    for (int axis = 0; axis < 3; ++axis) {
      plus[axis] = minus[axis] = x;
      plus[axis][axis] += eps;
      minus[axis][axis] -= eps;
      if (constrained(v) && !(place(v, x, plus[axis]) && place(v, x, minus[axis]))) return false;
    }
    return true;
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
      // A constrained vertex's terms are differentiated through its map (along its curve or
      // patch), so its direction needs no tangent plane.
      const bool slides = constrained(v);
      Eigen::Vector3d plus[3], minus[3];
      if (!axis_neighbours(v, x, eps, plus, minus)) return accepted;
      std::vector<Eigen::Vector3d> gradients;
      for (int k = offsets_[std::size_t(v)]; k < offsets_[std::size_t(v) + 1]; ++k) {
        const int t = star_[std::size_t(k)];
        const Terms at = terms_of(shapes_[std::size_t(t)], ref_);
        if (!(at.badness() >= 0.99 * now)) continue;
        Terms ahead[3], behind[3];  // the tet's terms at the six neighbouring points, measured once
        for (int axis = 0; axis < 3; ++axis) {
          ahead[axis] = terms_of(shape_of(t, v, plus[axis]), ref_);
          behind[axis] = terms_of(shape_of(t, v, minus[axis]), ref_);
        }
        for (int term = 0; term < 4; ++term) {
          if (!(at.term[term] >= 0.99 * now)) continue;
          Eigen::Vector3d g;
          for (int axis = 0; axis < 3; ++axis) g[axis] = (ahead[axis].term[term] - behind[axis].term[term]) / (2 * eps);
          if (g.allFinite()) gradients.push_back(g);
        }
      }
      if (gradients.empty()) return accepted;
      if (boundary_[std::size_t(v)] && options_.surface_normal && !slides) {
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
        if (!place(v, x, trial)) continue;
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
  // Sweeps until they stall, then a joint round; again while a joint round moves a cluster.
  for (int joint = 0;; ++joint) {
    Bounds last = smoother.global_bounds();
    for (int sweep = 0; sweep < options.sweeps; ++sweep) {
      const std::size_t moves = smoother.sweep();
      ++result.sweeps;
      result.moves += moves;
      if (moves == 0) break;
      // Stop once a sweep gains less than `min_gain` (relative) on every one of the four bounds.
      const Bounds now = smoother.global_bounds();
      const double gain = gain_of(last, now);
      last = now;
      if (!(gain >= options.min_gain)) break;
    }
    if (joint >= options.joint_rounds) break;
    const Bounds before_round = smoother.global_bounds();
    const std::size_t accepted = smoother.joint_round(result.joint_clusters);
    ++result.joint_rounds;
    result.joint_accepted += accepted;
    if (accepted == 0 || !(gain_of(before_round, smoother.global_bounds()) >= options.min_gain)) break;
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
