#include "lib/compress/compress.h"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "lib/numerics/bspline.h"
#include "lib/core/error.h"
#include "lib/core/memory_limit.h"
#include "lib/core/spatial_order.h"
#include "lib/numerics/tet_measures.h"

namespace isotet {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr std::ptrdiff_t kBlock = 4096;  // items per block of the deterministic sums
// Loops shorter than this run on one thread: below it OpenMP's fork/join (and, on a loaded
// machine, its spin-waiting) costs more than the work. Results do not depend on it.
constexpr std::ptrdiff_t kParallelMinimum = 16384;

std::string format_double(double value, const char* format = "%.6g") {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// Vector updates and sums below this many entries run on one thread: they are memory-bound and
// cheap next to an evaluation, and every parallel region is a fork/join that costs far more than
// its work when the cores are shared (2 threads on the loaded 2-core VM, 110,931-tet dragon:
// 44.5 s CPU / 129 s wall with libgomp's default spin-waiting, 11.1 / 44.9 s with
// OMP_WAIT_POLICY=passive). Results do not depend on it (elementwise work, fixed-order sums).
constexpr std::ptrdiff_t kVectorParallelMinimum = std::ptrdiff_t(1) << 21;

// Runs f(begin, length) over the chunks of kBlock items of [0, n), in parallel when n is large.
// For elementwise work only: then the result does not depend on the split.
template <class F>
void in_chunks(std::ptrdiff_t n, const F& f) {
  const std::ptrdiff_t chunks = (n + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static) if (n >= kVectorParallelMinimum)
  for (std::ptrdiff_t c = 0; c < chunks; ++c) f(c * kBlock, std::min(n, (c + 1) * kBlock) - c * kBlock);
}

// Sum of values[0..n) in fixed blocks combined in block order: the same bits for any thread count.
double deterministic_sum(const double* values, std::ptrdiff_t n, std::vector<double>& block_sums) {
  const std::ptrdiff_t blocks = (n + kBlock - 1) / kBlock;
  block_sums.assign(std::size_t(blocks), 0.0);  // capacity reserved up front: no reallocation
#pragma omp parallel for schedule(static) if (n >= kVectorParallelMinimum)
  for (std::ptrdiff_t b = 0; b < blocks; ++b) {
    double s = 0.0;
    const std::ptrdiff_t end = std::min(n, (b + 1) * kBlock);
    for (std::ptrdiff_t i = b * kBlock; i < end; ++i) s += values[i];
    block_sums[std::size_t(b)] = s;
  }
  double total = 0.0;
  for (double s : block_sums) total += s;
  return total;
}

// Which vertices are on the boundary and which tet corners each vertex is.
struct MeshTopology {
  std::vector<int> boundary;       // sorted boundary vertex indices (+ constrained interior ones, see below)
  std::vector<int> boundary_slot;  // #V: position in `boundary`, or −1
  std::vector<int> offsets;        // #V + 1, CSR into corners
  std::vector<int> corners;        // 4·#T entries, tet·4 + local corner, increasing per vertex
  std::vector<char> interface;     // empty, or #V: 1 for an interior vertex in `boundary` as a constrained one
};

// `interior_constrained` (empty, or #V flags from BoundaryConstraints::classify with
// interior_vertices): those of them off the boundary join `boundary` (label interfaces).
MeshTopology topology_of(const TetMesh& mesh, const std::vector<signed char>& interior_constrained = {}) {
  MeshTopology topo;
  topo.boundary = boundary_vertices(boundary_faces(mesh));
  if (!interior_constrained.empty()) {
    topo.interface.assign(mesh.vertices.size(), 0);
    std::vector<char> outer(mesh.vertices.size(), 0);
    for (int v : topo.boundary) outer[std::size_t(v)] = 1;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
      if (interior_constrained[v] && !outer[v]) {
        topo.interface[v] = 1;
        topo.boundary.push_back(int(v));
      }
    std::sort(topo.boundary.begin(), topo.boundary.end());
  }
  topo.boundary_slot.assign(mesh.vertices.size(), -1);
  for (std::size_t b = 0; b < topo.boundary.size(); ++b) topo.boundary_slot[std::size_t(topo.boundary[b])] = int(b);
  topo.offsets.assign(mesh.vertices.size() + 1, 0);
  for (const auto& t : mesh.tets)
    for (int v : t) ++topo.offsets[std::size_t(v) + 1];
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) topo.offsets[v + 1] += topo.offsets[v];
  topo.corners.resize(mesh.tets.size() * 4);
  std::vector<int> fill(topo.offsets.begin(), topo.offsets.end() - 1);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int c = 0; c < 4; ++c) topo.corners[std::size_t(fill[std::size_t(mesh.tets[t][std::size_t(c)])]++)] = int(t * 4 + std::size_t(c));
  return topo;
}

inline TetCorners corners_of(const std::array<int, 4>& tet, const Eigen::VectorXd& x) {
  TetCorners v;
  for (int c = 0; c < 4; ++c) v.col(c) = x.segment<3>(3 * std::ptrdiff_t(tet[std::size_t(c)]));
  return v;
}

// F(x) = w Σ_b (Φ(x_b)/h)² + γ Σ_T r(x_T), +∞ on inversion; x holds 3·#V coordinates.
class Objective {
 public:
  Objective(const TetMesh& mesh, const MeshTopology& topo, const BsplineVolume& phi, const CompressOptions& options,
            double spacing)
      : mesh_(mesh), topo_(topo), phi_(phi), measure_(options.measure), gamma_(options.gamma), h_(spacing),
        tet_value_(mesh.tets.size()), tet_gradient_(mesh.tets.size()), boundary_phi_(topo.boundary.size()),
        boundary_term_(topo.boundary.size()), boundary_gradient_(topo.boundary.size()),
        interior_term_(mesh.vertices.size(), 0.0), interior_gradient_(mesh.vertices.size()),
        tet_curvature_(mesh.tets.size(), 0.0), vertex_metric_(mesh.vertices.size(), 0.0),
        boundary_normal_(topo.boundary.size(), Eigen::Vector3d::Zero()), boundary_stiffness_(topo.boundary.size(), 0.0) {
    block_sums_.reserve(std::max(mesh.tets.size(), mesh.vertices.size()) / std::size_t(kBlock) + 1);
  }
  /// Extra (non-Eq. 1) term of the inward phase: weight · Σ_{interior v} max(0, Φ(x_v)/h + margin)²,
  /// pushing interior vertices at least margin·h inside the surface. weight 0 = Eq. 1 exactly.
  void set_interior_penalty(double weight, double margin) {
    interior_weight_ = weight;
    interior_margin_ = margin;
  }

  void set_fidelity_weight(double w) { weight_ = w; }
  void set_boundary_fixed(bool fixed) { boundary_fixed_ = fixed; }
  /// Feature constraints: a constrained boundary vertex's fidelity term is w·|x − project(x)|²/h²
  /// (its distance to its own corner, curve or patch) instead of w·(Φ/h)².
  void set_constraints(const BoundaryConstraints* constraints, const std::vector<signed char>* constrained) {
    constraints_ = constraints;
    constrained_ = constrained;
  }
  /// Regulariser γ Σ r^power (the relaxation's extra phase; 1 = Eq. 1).
  void set_power(double power) { power_ = power; }

  /// Active set: evaluate only the tets with a corner in `vertices` (sorted, distinct), the
  /// boundary terms of those vertices and their gradient entries; F then lacks the terms of the
  /// other (frozen) tets and vertices, a constant while only `vertices` move. Null = everything.
  void set_active(const std::vector<int>* vertices) {
    active_ = vertices != nullptr;
    active_vertices_.clear();
    active_tets_.clear();
    active_boundary_.clear();
    if (!active_) return;
    active_vertices_ = *vertices;
    std::vector<char> touched(mesh_.tets.size(), 0);
    for (int v : active_vertices_) {
      for (int k = topo_.offsets[std::size_t(v)]; k < topo_.offsets[std::size_t(v) + 1]; ++k)
        touched[std::size_t(topo_.corners[std::size_t(k)] / 4)] = 1;
      if (topo_.boundary_slot[std::size_t(v)] >= 0) active_boundary_.push_back(topo_.boundary_slot[std::size_t(v)]);
    }
    for (std::size_t t = 0; t < touched.size(); ++t)
      if (touched[t]) active_tets_.push_back(int(t));
  }
  const std::array<int, 4>& tet(int t) const { return mesh_.tets[std::size_t(t)]; }
  std::size_t active_tet_count() const { return active_ ? active_tets_.size() : mesh_.tets.size(); }

  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& gradient) {
    ++evaluations_;
    evaluated_tets_ += double(active_ ? active_tets_.size() : mesh_.tets.size());
    // Item i of each loop: tet, boundary slot and vertex i, or the i-th active one. Values go
    // to position i of the value buffers (summed in that order), gradients to the item's own entry.
    const std::ptrdiff_t n_tets = std::ptrdiff_t(active_ ? active_tets_.size() : mesh_.tets.size());
    bool invalid = false;
    // Four tets at a time (r_eig: oriented_r_eig_x4, vectorised); a last partial group repeats its
    // last tet in the spare lanes, whose results are dropped. Each tet's figures depend on it alone.
    const std::ptrdiff_t n_groups = (n_tets + 3) / 4;
#pragma omp parallel for schedule(static) reduction(|| : invalid) if (n_tets >= kParallelMinimum)
    for (std::ptrdiff_t group = 0; group < n_groups; ++group) {
      const int lanes = int(std::min<std::ptrdiff_t>(4, n_tets - 4 * group));
      TetCorners v[4], spare;
      std::size_t tet[4];
      const TetCorners* corners[4];
      TetCorners* gradients[4];
      double r[4];
      for (int l = 0; l < 4; ++l) {
        const std::ptrdiff_t i = 4 * group + std::min(l, lanes - 1);
        tet[l] = active_ ? std::size_t(active_tets_[std::size_t(i)]) : std::size_t(i);
        v[l] = corners_of(mesh_.tets[tet[l]], x);
        corners[l] = &v[l];
        gradients[l] = l < lanes ? &tet_gradient_[tet[l]] : &spare;
      }
      if (measure_ == CovarianceMeasure::Eig) {
        oriented_r_eig_x4(corners, r, gradients);
      } else {
        for (int l = 0; l < lanes; ++l) r[l] = oriented_covariance_measure(measure_, v[l], gradients[l]);
      }
      for (int l = 0; l < lanes; ++l) {
        const std::size_t t = tet[l];
        if (!std::isfinite(r[l])) invalid = true;
        double slope = 1.0;  // d(r^p)/dr
        if (power_ != 1.0 && std::isfinite(r[l])) {  // r^p (relaxation phase only): ∂ = p r^(p−1) ∂r
          const double rp = power_ == 4.0 ? (r[l] * r[l]) * (r[l] * r[l]) : std::pow(r[l], power_);
          slope = power_ * (r[l] > 0.0 ? rp / r[l] : 0.0);
          tet_gradient_[t] *= slope;
          r[l] = rp;
        }
        tet_value_[std::size_t(4 * group + l)] = gamma_ * r[l];
        // The preconditioner's weight of this tet at each corner: r's curvature scales as 1/size²
        // (r is scale-free), times d(r^p)/dr; the common factor is fitted by the solver (metric_scale).
        tet_curvature_[t] = gamma_ * slope / (v[l].colwise() - v[l].rowwise().mean()).squaredNorm();
      }
    }
    if (invalid) return kInfinity;

    const std::ptrdiff_t n_boundary = std::ptrdiff_t(active_ ? active_boundary_.size() : topo_.boundary.size());
    const double inv_h2 = 1.0 / (h_ * h_);
#pragma omp parallel for schedule(static) if (n_boundary >= kParallelMinimum)
    for (std::ptrdiff_t i = 0; i < n_boundary; ++i) {
      const std::size_t b = active_ ? std::size_t(active_boundary_[std::size_t(i)]) : std::size_t(i);
      Eigen::Vector3d g;
      const int v = topo_.boundary[b];
      const Eigen::Vector3d p = x.segment<3>(3 * std::ptrdiff_t(v));
      const double phi = phi_.value_and_gradient(p, g);
      boundary_phi_[b] = phi;
      boundary_normal_[b] = g;
      boundary_stiffness_[b] = boundary_fixed_ ? 0.0 : 2.0 * weight_ * inv_h2;  // Gauss–Newton: ∂²/∂x² of w(Φ/h)² ≈ 2w/h² ∇Φ∇Φᵀ
      if (constraints_ && (*constrained_)[std::size_t(v)]) {
        boundary_stiffness_[b] = 0.0;  // its own projection's Hessian, not ∇Φ∇Φᵀ: left to L-BFGS
        if (constraints_->residual) {  // a smooth residual with its own gradient (label interfaces)
          Eigen::Vector3d gr;
          const double r = constraints_->residual(v, p, gr);
          if (!topo_.interface.empty() && topo_.interface[std::size_t(v)]) boundary_phi_[b] = std::sqrt(r);
          boundary_term_[std::size_t(i)] = weight_ * r * inv_h2;
          boundary_gradient_[b] = (weight_ * inv_h2) * gr;
          continue;
        }
        const Eigen::Vector3d d = p - constraints_->project(v, p);
        boundary_term_[std::size_t(i)] = weight_ * d.squaredNorm() * inv_h2;
        boundary_gradient_[b] = (2.0 * weight_ * inv_h2) * d;
        continue;
      }
      boundary_term_[std::size_t(i)] = weight_ * phi * phi * inv_h2;
      boundary_gradient_[b] = (2.0 * weight_ * phi * inv_h2) * g;
    }

    const std::ptrdiff_t n_vertices = std::ptrdiff_t(active_ ? active_vertices_.size() : mesh_.vertices.size());
    if (interior_weight_ > 0.0) {
#pragma omp parallel for schedule(static) if (n_vertices >= kParallelMinimum)
      for (std::ptrdiff_t i = 0; i < n_vertices; ++i) {
        const std::ptrdiff_t v = active_ ? std::ptrdiff_t(active_vertices_[std::size_t(i)]) : i;
        interior_term_[std::size_t(i)] = 0.0;
        interior_gradient_[std::size_t(v)].setZero();
        if (topo_.boundary_slot[std::size_t(v)] >= 0) continue;
        Eigen::Vector3d g;
        const double excess = phi_.value_and_gradient(x.segment<3>(3 * v), g) / h_ + interior_margin_;
        if (!(excess > 0.0)) continue;
        interior_term_[std::size_t(i)] = interior_weight_ * excess * excess;
        interior_gradient_[std::size_t(v)] = (2.0 * interior_weight_ * excess / h_) * g;
      }
    }
#pragma omp parallel for schedule(static) if (n_vertices >= kParallelMinimum)
    for (std::ptrdiff_t i = 0; i < n_vertices; ++i) {
      const std::ptrdiff_t v = active_ ? std::ptrdiff_t(active_vertices_[std::size_t(i)]) : i;
      gradient.segment<3>(3 * v) = vertex_gradient(std::size_t(v));
    }
    quality_sum_ = deterministic_sum(tet_value_.data(), n_tets, block_sums_) / gamma_;
    fidelity_sum_ = deterministic_sum(boundary_term_.data(), n_boundary, block_sums_);
    const double interior =
        interior_weight_ > 0.0 ? deterministic_sum(interior_term_.data(), n_vertices, block_sums_) : 0.0;
    return gamma_ * quality_sum_ + fidelity_sum_ + interior;
  }

  // Preconditioner of L-BFGS (docs/decisions.md#compress-preconditioner): per vertex the 3×3
  // block M_v = μ m_v I + a_b n nᵀ, m_v the sum of its tets' curvature weights, a_b n nᵀ the
  // Gauss–Newton Hessian of a free boundary vertex's fidelity term, μ fitted from each step
  // (metric_scale). Whole evaluations only (an active set uses L-BFGS' scalar start).
  bool has_metric() const { return !active_; }
  /// μ from a step s and the gradient change y along it: (sᵀy − sᵀ(a n nᵀ)s) / Σ_v m_v |s_v|², the
  /// curvature the fidelity blocks do not explain, per unit of the tets' weights (≥ 1 % of sᵀy's).
  double metric_scale(const Eigen::VectorXd& step, double sy) {
    double fidelity = 0.0, metric = 0.0, total = 0.0;
    for (double m : vertex_metric_) total += m;
    metric_floor_ = 1e-3 * total / double(std::max<std::size_t>(vertex_metric_.size(), 1));
    for (std::size_t b = 0; b < topo_.boundary.size(); ++b) {
      const double along = boundary_normal_[b].dot(step.segment<3>(3 * std::ptrdiff_t(topo_.boundary[b])));
      fidelity += boundary_stiffness_[b] * along * along;
    }
    for (std::size_t v = 0; v < vertex_metric_.size(); ++v)
      metric += (vertex_metric_[v] + metric_floor_) * step.segment<3>(3 * std::ptrdiff_t(v)).squaredNorm();
    return metric > 0.0 ? std::max(sy - fidelity, 0.01 * sy) / metric : 0.0;
  }
  /// q ← M⁻¹ q (Sherman–Morrison on each boundary block), μ from metric_scale (> 0).
  void apply_inverse_metric(Eigen::VectorXd& q, double mu) const {
    const std::ptrdiff_t n = std::ptrdiff_t(vertex_metric_.size());
    in_chunks(n, [&](std::ptrdiff_t begin, std::ptrdiff_t length) {
      for (std::ptrdiff_t v = begin; v < begin + length; ++v) {
        const double diagonal = mu * (vertex_metric_[std::size_t(v)] + metric_floor_);
        Eigen::Ref<Eigen::Vector3d> qv = q.segment<3>(3 * v);
        const int slot = topo_.boundary_slot[std::size_t(v)];
        if (slot >= 0 && boundary_stiffness_[std::size_t(slot)] > 0.0) {
          const Eigen::Vector3d& nv = boundary_normal_[std::size_t(slot)];
          const double a = boundary_stiffness_[std::size_t(slot)];
          qv -= (a * nv.dot(qv) / (diagonal + a * nv.squaredNorm())) * nv;
        }
        qv /= diagonal;
      }
    });
  }

  /// Φ at the boundary vertices, from the last finite evaluation.
  const std::vector<double>& boundary_phi() const { return boundary_phi_; }
  double quality_sum() const { return quality_sum_; }
  double fidelity_sum() const { return fidelity_sum_; }  // includes the weight
  int evaluations() const { return evaluations_; }
  double evaluated_tets() const { return evaluated_tets_; }

 private:
  // ∂F/∂x_v from the tet gradients and the vertex's own term. The one place where a boundary
  // vertex's gradient is formed (fixed in the relaxation): a per-vertex constraint goes here.
  Eigen::Vector3d vertex_gradient(std::size_t v) {
    const int slot = topo_.boundary_slot[v];
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    if (boundary_fixed_ && slot >= 0) {
      vertex_metric_[v] = 0.0;  // does not move (its q is 0); the floor keeps its block regular
      return g;
    }
    double metric = 0.0;
    for (int k = topo_.offsets[v]; k < topo_.offsets[v + 1]; ++k) {
      const int corner = topo_.corners[std::size_t(k)];
      g += tet_gradient_[std::size_t(corner / 4)].col(corner % 4);
      metric += tet_curvature_[std::size_t(corner / 4)];
    }
    vertex_metric_[v] = metric;
    g *= gamma_;
    if (slot >= 0) g += boundary_gradient_[std::size_t(slot)];
    else if (interior_weight_ > 0.0) g += interior_gradient_[v];
    return g;
  }

  const TetMesh& mesh_;
  const MeshTopology& topo_;
  const BsplineVolume& phi_;
  CovarianceMeasure measure_;
  double gamma_, h_;
  double weight_ = 1.0, power_ = 1.0;
  bool boundary_fixed_ = false;
  const BoundaryConstraints* constraints_ = nullptr;
  const std::vector<signed char>* constrained_ = nullptr;
  std::vector<double> tet_value_;
  std::vector<TetCorners> tet_gradient_;
  std::vector<double> boundary_phi_, boundary_term_;
  std::vector<Eigen::Vector3d> boundary_gradient_;
  std::vector<double> interior_term_;
  std::vector<Eigen::Vector3d> interior_gradient_;
  std::vector<double> tet_curvature_, vertex_metric_;  // the preconditioner's weights (#T, #V)
  std::vector<Eigen::Vector3d> boundary_normal_;        // ∇Φ at each boundary slot
  std::vector<double> boundary_stiffness_;              // 2w/h² (0: fixed or constrained)
  double metric_floor_ = 0.0;                           // 10⁻³ × the mean m_v: no block is singular
  double interior_weight_ = 0.0, interior_margin_ = 0.0;
  std::vector<double> block_sums_;
  bool active_ = false;
  std::vector<int> active_vertices_, active_tets_, active_boundary_;
  double quality_sum_ = 0, fidelity_sum_ = 0;
  int evaluations_ = 0;
  double evaluated_tets_ = 0;
};

// Largest vertex displacement of a 3·#V vector.
double max_vertex_norm(const Eigen::VectorXd& d) {
  const std::ptrdiff_t n = d.size() / 3;
  double m = 0.0;
#pragma omp parallel for schedule(static) reduction(max : m) if (3 * n >= kVectorParallelMinimum)
  for (std::ptrdiff_t v = 0; v < n; ++v) m = std::max(m, d.segment<3>(3 * v).squaredNorm());
  return std::sqrt(m);
}

struct SolveResult {
  int iterations = 0;
  double f = 0.0;
  int active_passes = 0;  // L-BFGS runs on an active set (active_set_lbfgs)
};

// L-BFGS (Nocedal & Wright, Alg. 7.4/7.5) with Armijo backtracking that halves on +∞ and caps
// trial steps at `max_move` per vertex; the first trial is the last accepted step fraction (below).
// `on_iteration(k, f)` is called after each accepted step.
template <typename Problem, typename OnIteration>
SolveResult lbfgs(Problem& objective, Eigen::VectorXd& x, double max_move, int max_iterations, double tolerance,
                  bool precondition, const OnIteration& on_iteration) {
  constexpr int kMemory = 8;
  constexpr int kStallIterations = 5;
  const std::ptrdiff_t n = x.size();
  std::vector<Eigen::VectorXd> s(kMemory, Eigen::VectorXd(n)), y(kMemory, Eigen::VectorXd(n));
  std::vector<double> rho(kMemory), alpha(kMemory);
  Eigen::VectorXd g(n), g_new(n), d(n), x_new(n), q(n), z;
  const bool use_metric = precondition && objective.has_metric();
  if (use_metric) z.resize(n);
  double mu = 0.0;  // the metric's scale from the newest pair (0: none, L-BFGS' scalar start)
  SolveResult result;
  result.f = objective(x, g);
  if (!std::isfinite(result.f)) throw NumericalError("compress: the objective is not finite at the start of a solve");
  int stored = 0, newest = -1, stalled = 0;
  // The first trial of each line search is the last accepted fraction of the full step, doubled
  // after a first-trial acceptance (at most 1): near inverting tets the full quasi-Newton step is
  // refused again and again, and each refusal costs an evaluation
  // (docs/decisions.md#compress-step-memory).
  double step_fraction = 1.0;
  // The vector updates run in parallel chunks (elementwise, so the bits do not depend on it); the
  // dot products stay whole-vector Eigen reductions, whose summation order is fixed.
  for (int k = 1; k <= max_iterations; ++k) {
    // Two-loop recursion: d = −H g.
    in_chunks(n, [&](std::ptrdiff_t b, std::ptrdiff_t len) { q.segment(b, len) = g.segment(b, len); });
    for (int i = 0; i < stored; ++i) {
      const int j = (newest - i + kMemory) % kMemory;
      const double a = alpha[std::size_t(j)] = rho[std::size_t(j)] * s[std::size_t(j)].dot(q);
      const Eigen::VectorXd& yj = y[std::size_t(j)];
      in_chunks(n, [&](std::ptrdiff_t b, std::ptrdiff_t len) { q.segment(b, len).noalias() -= a * yj.segment(b, len); });
    }
    if (stored > 0 && use_metric && mu > 0.0) {  // H0 = τ M⁻¹, τ = sᵀy / yᵀM⁻¹y (newest pair)
      objective.apply_inverse_metric(q, mu);
      const Eigen::VectorXd& yn = y[std::size_t(newest)];
      in_chunks(n, [&](std::ptrdiff_t b, std::ptrdiff_t len) { z.segment(b, len) = yn.segment(b, len); });
      objective.apply_inverse_metric(z, mu);
      const double scale = 1.0 / (rho[std::size_t(newest)] * yn.dot(z));
      in_chunks(n, [&](std::ptrdiff_t b, std::ptrdiff_t len) { q.segment(b, len) *= scale; });
    } else if (stored > 0) {
      const double scale = 1.0 / (rho[std::size_t(newest)] * y[std::size_t(newest)].squaredNorm());
      in_chunks(n, [&](std::ptrdiff_t b, std::ptrdiff_t len) { q.segment(b, len) *= scale; });
    }
    for (int i = stored - 1; i >= 0; --i) {
      const int j = (newest - i + kMemory) % kMemory;
      const double beta = rho[std::size_t(j)] * y[std::size_t(j)].dot(q);
      const double c = alpha[std::size_t(j)] - beta;
      const Eigen::VectorXd& sj = s[std::size_t(j)];
      in_chunks(n, [&](std::ptrdiff_t b, std::ptrdiff_t len) { q.segment(b, len).noalias() += c * sj.segment(b, len); });
    }
    in_chunks(n, [&](std::ptrdiff_t b, std::ptrdiff_t len) { d.segment(b, len) = -q.segment(b, len); });
    double slope = g.dot(d);
    if (!(slope < 0.0)) {  // not a descent direction: restart from steepest descent
      stored = 0;
      d = -g;
      slope = -g.squaredNorm();
      if (!(slope < 0.0)) break;  // zero gradient
    }
    const double largest = max_vertex_norm(d);
    if (!(largest > 0.0)) break;
    const double full_step = stored == 0 ? 0.1 * max_move / largest : std::min(1.0, max_move / largest);
    double step = full_step * step_fraction;
    double f_new = kInfinity;
    bool accepted = false;
    int trial = 0;
    for (; trial < 40; ++trial) {
      in_chunks(n, [&](std::ptrdiff_t b, std::ptrdiff_t len) { x_new.segment(b, len) = x.segment(b, len) + step * d.segment(b, len); });
      f_new = objective(x_new, g_new);
      if (std::isfinite(f_new) && f_new <= result.f + 1e-4 * step * slope) {
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    if (!accepted) {
      if (stored == 0) break;  // even steepest descent cannot decrease F: converged to rounding
      stored = 0;              // drop the curvature history and retry from steepest descent
      step_fraction = 1.0;
      continue;
    }
    step_fraction = trial == 0 ? std::min(1.0, 2.0 * step_fraction) : step / full_step;
    // Curvature pair, kept only when sᵀy > 0 (always true under Wolfe, not under Armijo alone);
    // the expressions below are evaluated lazily, without temporaries.
    const double sy = (x_new - x).dot(g_new - g);
    if (sy > 1e-12 * (x_new - x).norm() * (g_new - g).norm()) {
      const int slot = (newest + 1) % kMemory;
      Eigen::VectorXd &s_new = s[std::size_t(slot)], &y_new = y[std::size_t(slot)];
      in_chunks(n, [&](std::ptrdiff_t b, std::ptrdiff_t len) {
        s_new.segment(b, len) = x_new.segment(b, len) - x.segment(b, len);
        y_new.segment(b, len) = g_new.segment(b, len) - g.segment(b, len);
      });
      rho[std::size_t(slot)] = 1.0 / sy;
      newest = slot;
      stored = std::min(stored + 1, kMemory);
      if (use_metric) mu = objective.metric_scale(s_new, sy);  // the objective holds x_new's state
    }
    const double decrease = result.f - f_new;
    x.swap(x_new);
    g.swap(g_new);
    result.f = f_new;
    result.iterations = k;
    on_iteration(k, result.f);
    stalled = decrease <= tolerance * std::abs(result.f) ? stalled + 1 : 0;
    if (stalled >= kStallIterations) break;
  }
  // Leave the objective's cached boundary Φ at the returned point.
  objective(x, g);
  return result;
}

// The L-BFGS problem on the active vertices only: x and ∇F hold their coordinates in order;
// the others stay at `x_full`. F is the partial F plus the frozen terms, fixed at the first call
// from `f_full` (the whole F at the start), so values compare with those of a whole solve.
struct ActiveProblem {
  Objective& objective;
  const std::vector<int>& vertices;
  Eigen::VectorXd& x_full;
  Eigen::VectorXd& g_full;
  double f_full;
  bool first = true;
  double frozen = 0.0;
  void gather(const Eigen::VectorXd& full, Eigen::VectorXd& compact) const {
    for (std::size_t i = 0; i < vertices.size(); ++i)
      compact.segment<3>(3 * std::ptrdiff_t(i)) = full.segment<3>(3 * std::ptrdiff_t(vertices[i]));
  }
  bool has_metric() const { return false; }  // L-BFGS' scalar start on an active set
  double metric_scale(const Eigen::VectorXd&, double) { return 0.0; }
  void apply_inverse_metric(Eigen::VectorXd&, double) const {}
  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& gradient) {
    for (std::size_t i = 0; i < vertices.size(); ++i)
      x_full.segment<3>(3 * std::ptrdiff_t(vertices[i])) = x.segment<3>(3 * std::ptrdiff_t(i));
    const double f = objective(x_full, g_full);
    if (!std::isfinite(f)) return f;
    if (first) frozen = f_full - f;
    first = false;
    gather(g_full, gradient);
    return f + frozen;
  }
};

// One solve of F by L-BFGS on an active set (threshold > 0; else a plain whole solve): the
// vertices whose |∂F/∂x_v| exceeds threshold × the largest, grown by `rings` rings of tets, move;
// the rest stay. After each such solve F and ∇F are evaluated whole and the set is chosen
// again; the solve ends when one gains less than kStallIterations × tolerance × |F|, or when
// the set exceeds max_fraction of the vertices (then the rest is a whole solve), or at max_iterations in all.
template <typename OnIteration>
SolveResult active_set_lbfgs(Objective& objective, const MeshTopology& topo, Eigen::VectorXd& x, double max_move,
                             int max_iterations, double tolerance, double threshold, int rings,
                             double max_fraction, bool precondition, const OnIteration& on_iteration) {
  constexpr int kStallIterations = 5;
  if (!(threshold > 0.0)) return lbfgs(objective, x, max_move, max_iterations, tolerance, precondition, on_iteration);
  const std::size_t n_vertices = std::size_t(x.size() / 3);
  Eigen::VectorXd g(x.size());
  SolveResult total;
  total.f = objective(x, g);
  if (!std::isfinite(total.f)) throw NumericalError("compress: the objective is not finite at the start of a solve");
  std::vector<char> mark(n_vertices), grown(n_vertices);
  std::vector<int> vertices;
  while (total.iterations < max_iterations) {
    const int left = max_iterations - total.iterations;
    const int done = total.iterations;
    auto shifted = [&](int k, double f) { on_iteration(done + k, f); };
    const double cutoff = threshold * max_vertex_norm(g);
    for (std::size_t v = 0; v < n_vertices; ++v) mark[v] = g.segment<3>(3 * std::ptrdiff_t(v)).norm() > cutoff;
    for (int ring = 0; ring < rings; ++ring) {
      grown = mark;
      for (std::size_t v = 0; v < n_vertices; ++v) {
        if (!mark[v]) continue;
        for (int k = topo.offsets[v]; k < topo.offsets[v + 1]; ++k)
          for (int w : objective.tet(topo.corners[std::size_t(k)] / 4)) grown[std::size_t(w)] = 1;
      }
      mark.swap(grown);
    }
    vertices.clear();
    for (std::size_t v = 0; v < n_vertices; ++v)
      if (mark[v]) vertices.push_back(int(v));
    if (vertices.empty()) break;
    if (double(vertices.size()) > max_fraction * double(n_vertices)) {  // most of it moves: finish with a whole solve
      const SolveResult s = lbfgs(objective, x, max_move, left, tolerance, precondition, shifted);
      total.iterations += s.iterations;
      total.f = s.f;
      break;
    }
    objective.set_active(&vertices);
    ActiveProblem problem{objective, vertices, x, g, total.f};
    Eigen::VectorXd xc(3 * std::ptrdiff_t(vertices.size()));
    problem.gather(x, xc);
    const SolveResult s = lbfgs(problem, xc, max_move, left, tolerance, false, shifted);
    objective.set_active(nullptr);
    const double f = objective(x, g);  // x holds xc's last positions: lbfgs ends with an evaluation there
    if (!std::isfinite(f)) throw NumericalError("compress: the active-set solve ended at an inverted tet");
    const double decrease = total.f - f;
    ++total.active_passes;
    total.iterations += s.iterations;
    total.f = f;
    if (s.iterations == 0 || decrease <= kStallIterations * tolerance * std::abs(f)) break;
  }
  return total;
}

// MiDA and MaDA of the mesh at positions x.
std::pair<double, double> dihedral_range(const TetMesh& mesh, const Eigen::VectorXd& x) {
  double lo = 180.0, hi = 0.0;
  const std::ptrdiff_t n = std::ptrdiff_t(mesh.tets.size());
#pragma omp parallel for schedule(static) reduction(min : lo) reduction(max : hi) if (n >= kParallelMinimum)
  for (std::ptrdiff_t t = 0; t < n; ++t) {
    const auto& tet = mesh.tets[std::size_t(t)];
    const TetShape m = tet_shape(x.segment<3>(3 * tet[0]), x.segment<3>(3 * tet[1]), x.segment<3>(3 * tet[2]),
                                 x.segment<3>(3 * tet[3]));
    lo = std::min(lo, m.min_dihedral_deg);
    hi = std::max(hi, m.max_dihedral_deg);
  }
  return {lo, hi};
}

std::pair<double, double> abs_phi_max_mean(const std::vector<double>& phi) {
  double max_abs = 0.0, sum = 0.0;
  for (double p : phi) {
    max_abs = std::max(max_abs, std::abs(p));
    sum += std::abs(p);
  }
  return {max_abs, phi.empty() ? 0.0 : sum / double(phi.size())};
}

// Step 0: check the options and that the candidate is valid, positively oriented and inside the SDM.
void check_inputs(const TetMesh& mesh, const Sdm& sdm, const CompressOptions& o) {
  if (!(o.gamma > 0.0) || !std::isfinite(o.gamma))
    throw InputError("compress: gamma must be positive and finite (got " + format_double(o.gamma) + ")");
  if (o.rounds < 1) throw InputError("compress: rounds must be at least 1");
  if (o.max_iterations < 1) throw InputError("compress: the iteration limit must be at least 1");
  if (!(o.tolerance >= 0.0) || !std::isfinite(o.tolerance))
    throw InputError("compress: tolerance must be non-negative and finite");
  if (!(o.slide_fidelity > 0.0) || !std::isfinite(o.slide_fidelity))
    throw InputError("compress: the sliding fidelity factor must be positive and finite");
  if (o.slide_iterations < 0) throw InputError("compress: the sliding iteration limit must be non-negative");
  if (o.constrained_slide_iterations < 0)
    throw InputError("compress: the constrained sliding iteration limit must be non-negative");
  if (o.joint_rounds < 0) throw InputError("compress: the joint rounds must be non-negative");
  if (!(o.active_threshold >= 0.0 && o.active_threshold < 1.0))
    throw InputError("compress: the active-set threshold must be in [0, 1) (got " + format_double(o.active_threshold) + ")");
  if (!(o.active_max_fraction >= 0.0 && o.active_max_fraction <= 1.0))
    throw InputError("compress: the active-set fraction must be in [0, 1] (got " + format_double(o.active_max_fraction) + ")");
  if (o.active_rings < 0) throw InputError("compress: the active-set rings must be non-negative");
  if (!(o.spacing >= 0.0) || !std::isfinite(o.spacing))
    throw InputError("compress: spacing must be non-negative and finite");
  if (mesh.tets.empty()) throw InputError(o.mesh_name + ": the mesh has no tets");
  mesh.validate(o.mesh_name);
  sdm.validate(o.sdm_name);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tet = mesh.tets[t];
    const double six_volume = six_signed_volume(mesh.vertices[std::size_t(tet[0])], mesh.vertices[std::size_t(tet[1])],
                                                mesh.vertices[std::size_t(tet[2])], mesh.vertices[std::size_t(tet[3])]);
    if (!(six_volume > 0.0))
      throw InputError(o.mesh_name + ": tet " + std::to_string(t) + " is inverted or degenerate (signed volume " +
                       format_double(six_volume / 6.0) + "); compress needs a positively oriented mesh");
  }
}

// The SDM must cover the boundary: Φ is extrapolated outside the grid (lib/numerics/bspline.h), which is
// fine for the last lattice layer but not farther. A boundary vertex farther outside the grid
// box than the longest edge at it means the SDM and the mesh do not belong together. Interior
// vertices never read Φ (a coarse candidate may stick out of the SDM box there).
void check_coverage(const TetMesh& mesh, const MeshTopology& topo, const Sdm& sdm, const CompressOptions& o,
                    const std::vector<int>* old_vertex) {
  const Eigen::Vector3d upper(sdm.grid.size[0] - 1, sdm.grid.size[1] - 1, sdm.grid.size[2] - 1);
  const Eigen::Matrix3d index_to_world = sdm.grid.index_to_world();
  for (int v : topo.boundary) {
    const Eigen::Vector3d& p = mesh.vertices[std::size_t(v)];
    const Eigen::Vector3d u = sdm.grid.continuous_index(p);
    const Eigen::Vector3d clamped = u.cwiseMax(Eigen::Vector3d::Zero()).cwiseMin(upper);
    const double outside = (index_to_world * (u - clamped)).norm();
    if (outside == 0.0) continue;
    double h = 0.0;  // longest edge at v
    for (int k = topo.offsets[std::size_t(v)]; k < topo.offsets[std::size_t(v) + 1]; ++k) {
      const int corner = topo.corners[std::size_t(k)];
      for (int w : mesh.tets[std::size_t(corner / 4)]) h = std::max(h, (mesh.vertices[std::size_t(w)] - p).norm());
    }
    if (outside > h) {
      const auto [lo, hi] = sdm.grid.world_bounds();
      throw InputError(o.sdm_name + ": the SDM does not cover the mesh: boundary vertex " +
                       std::to_string(old_vertex ? (*old_vertex)[std::size_t(v)] : v) +
                       " at (" + format_double(p(0)) + ", " + format_double(p(1)) + ", " + format_double(p(2)) +
                       ") lies " + format_double(outside) + " outside the grid box (" + format_double(lo(0)) + ", " +
                       format_double(lo(1)) + ", " + format_double(lo(2)) + ")..(" + format_double(hi(0)) + ", " +
                       format_double(hi(1)) + ", " + format_double(hi(2)) + "), farther than its longest edge " +
                       format_double(h));
    }
  }
}

// h: median longest edge over tets with a boundary vertex (the lattice spacing near the surface).
double lattice_spacing(const TetMesh& mesh, const MeshTopology& topo) {
  std::vector<double> longest;
  for (const auto& tet : mesh.tets) {
    bool touches = false;
    for (int v : tet) touches = touches || topo.boundary_slot[std::size_t(v)] >= 0;
    if (!touches) continue;
    double m = 0.0;
    for (const auto& e : kTetEdges)
      m = std::max(m, (mesh.vertices[std::size_t(tet[std::size_t(e[0])])] - mesh.vertices[std::size_t(tet[std::size_t(e[1])])]).norm());
    longest.push_back(m);
  }
  std::nth_element(longest.begin(), longest.begin() + std::ptrdiff_t(longest.size() / 2), longest.end());
  return longest[longest.size() / 2];
}

// Step 2: Newton-project boundary vertices onto Φ = 0, cutting back steps that would invert a
// tet or shrink it below 20% of its volume. Returns the number of vertices cut back.
// With `constrained` (per vertex, from BoundaryConstraints::classify): those vertices go to
// constraints->project instead (and with `only_constrained` the others stay where they are).
std::size_t project_boundary(const TetMesh& mesh, const MeshTopology& topo, const BsplineVolume& phi,
                             double voxel, Eigen::VectorXd& x, const BoundaryConstraints* constraints = nullptr,
                             const std::vector<signed char>* constrained = nullptr, bool only_constrained = false) {
  const std::ptrdiff_t n_boundary = std::ptrdiff_t(topo.boundary.size());
  std::vector<Eigen::Vector3d> start(topo.boundary.size()), target(topo.boundary.size());
#pragma omp parallel for schedule(static) if (n_boundary >= kParallelMinimum)
  for (std::ptrdiff_t b = 0; b < n_boundary; ++b) {
    const int v = topo.boundary[std::size_t(b)];
    const Eigen::Vector3d p0 = x.segment<3>(3 * std::ptrdiff_t(v));
    Eigen::Vector3d p = p0;
    if (constrained && (*constrained)[std::size_t(v)])
      p = constraints->project(v, p0);
    else if (!only_constrained) {
      project_to_zero_level(phi, p, voxel);
      if (constraints && constraints->confine) p = constraints->confine(p);
    }
    start[std::size_t(b)] = p0;
    target[std::size_t(b)] = p;
  }
  const std::ptrdiff_t n_tets = std::ptrdiff_t(mesh.tets.size());
  std::vector<double> volume_before(mesh.tets.size());
#pragma omp parallel for schedule(static) if (n_tets >= kParallelMinimum)
  for (std::ptrdiff_t t = 0; t < n_tets; ++t) {
    const TetCorners v = corners_of(mesh.tets[std::size_t(t)], x);
    volume_before[std::size_t(t)] = (v.col(1) - v.col(0)).dot((v.col(2) - v.col(0)).cross(v.col(3) - v.col(0)));
  }
  std::vector<double> fraction(topo.boundary.size(), 1.0);
  std::vector<char> bad(mesh.tets.size(), 0);
  std::vector<char> limited(topo.boundary.size(), 0);
  for (int pass = 0; pass < 16; ++pass) {
#pragma omp parallel for schedule(static) if (n_boundary >= kParallelMinimum)
    for (std::ptrdiff_t b = 0; b < n_boundary; ++b)
      x.segment<3>(3 * std::ptrdiff_t(topo.boundary[std::size_t(b)])) =
          start[std::size_t(b)] + fraction[std::size_t(b)] * (target[std::size_t(b)] - start[std::size_t(b)]);
    bool any_bad = false;
#pragma omp parallel for schedule(static) reduction(|| : any_bad) if (n_tets >= kParallelMinimum)
    for (std::ptrdiff_t t = 0; t < n_tets; ++t) {
      const TetCorners v = corners_of(mesh.tets[std::size_t(t)], x);
      const double six_volume = (v.col(1) - v.col(0)).dot((v.col(2) - v.col(0)).cross(v.col(3) - v.col(0)));
      bad[std::size_t(t)] = !(six_volume > 0.2 * volume_before[std::size_t(t)]);
      any_bad = any_bad || bad[std::size_t(t)];
    }
    if (!any_bad) break;
    // Cut back every boundary vertex of a bad tet; on the last pass, cancel their steps.
    const double factor = pass < 14 ? 0.5 : 0.0;
#pragma omp parallel for schedule(static) if (n_boundary >= kParallelMinimum)
    for (std::ptrdiff_t b = 0; b < n_boundary; ++b) {
      const int v = topo.boundary[std::size_t(b)];
      bool touches_bad = false;
      for (int k = topo.offsets[std::size_t(v)]; k < topo.offsets[std::size_t(v) + 1]; ++k)
        touches_bad = touches_bad || bad[std::size_t(topo.corners[std::size_t(k)] / 4)];
      if (touches_bad) {
        fraction[std::size_t(b)] *= factor;
        limited[std::size_t(b)] = 1;
      }
    }
  }
  std::size_t count = 0;
  for (char l : limited) count += std::size_t(l);
  return count;
}

}  // namespace

// Working memory of compress, checked before allocating: per tet a value, a 3×4 gradient and 4
// incidences, an active-set entry, the renumbered copy (lib/core/spatial_order.h), and for step 4 a copy of its corners, its shape (5 doubles) and 4 star entries; per
// vertex the L-BFGS history (2 × 8 vectors) and 6 work vectors of 3 doubles; the B-spline
// coefficients.
void check_memory(const TetMesh& mesh, const Sdm& sdm) {
  // + the active-set tet list and marks, the renumbered copy (tets, sort keys, maps) and the
  // preconditioner (a weight per tet; a metric, a work vector and, at most, a normal and a stiffness per vertex)
  const double per_tet = 19 * sizeof(double) + 13 * sizeof(int) + 2 + 10 * sizeof(int);
  const double per_vertex = 3 * (2 * 8 + 6) * sizeof(double) + 3 * sizeof(int) + 5 * sizeof(double) + 8 * sizeof(double);
  check_allocation(double(mesh.tets.size()) * per_tet + double(mesh.vertices.size()) * per_vertex +
                       double(sdm.grid.sample_count()) * sizeof(double),
                   1.0, "compress working memory");
}

// Constraints on interior vertices (BoundaryConstraints::interior_vertices) are classified before
// the topology, which takes those vertices into its boundary set; empty otherwise.
std::vector<signed char> classify_interior_constraints(const TetMesh& candidate, const CompressOptions& options) {
  const BoundaryConstraints* c = options.constraints.get();
  if (!c || !c->interior_vertices || !options.project_boundary) return {};
  std::vector<signed char> constrained = c->classify(candidate);
  if (constrained.size() != candidate.vertices.size())
    throw InputError(options.mesh_name + ": the constraints classify " + std::to_string(constrained.size()) +
                     " vertices, the mesh has " + std::to_string(candidate.vertices.size()));
  return constrained;
}

struct CompressObjective::Impl {
  /// old_vertex (null: none): the caller's vertex numbers, for the messages about a vertex.
  Impl(const TetMesh& candidate, const Sdm& sdm, const CompressOptions& options, const std::vector<int>* old_vertex = nullptr)
      : interior_constrained((check_inputs(candidate, sdm, options), check_memory(candidate, sdm),
                              classify_interior_constraints(candidate, options))),
        topo(topology_of(candidate, interior_constrained)),
        h(options.spacing > 0.0 ? options.spacing : lattice_spacing(candidate, topo)),
        phi((check_coverage(candidate, topo, sdm, options, old_vertex), sdm)),
        objective(candidate, topo, phi, options, h) {}
  std::vector<signed char> interior_constrained;
  MeshTopology topo;
  double h;
  BsplineVolume phi;
  Objective objective;
};

CompressObjective::CompressObjective(const TetMesh& candidate, const Sdm& sdm, const CompressOptions& options)
    : impl_(std::make_unique<Impl>(candidate, sdm, options)) {}
CompressObjective::~CompressObjective() = default;
double CompressObjective::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd& gradient) {
  return impl_->objective(x, gradient);
}
void CompressObjective::set_fidelity_weight(double weight) { impl_->objective.set_fidelity_weight(weight); }
void CompressObjective::set_active(const std::vector<int>* vertices) {
  if (vertices)
    for (std::size_t i = 0; i < vertices->size(); ++i)
      if ((*vertices)[i] < 0 || std::size_t((*vertices)[i]) >= impl_->topo.boundary_slot.size() ||
          (i > 0 && (*vertices)[i] <= (*vertices)[i - 1]))
        throw InputError("compress objective: active vertices must be increasing vertex indices");
  impl_->objective.set_active(vertices);
}
double CompressObjective::spacing() const { return impl_->h; }
std::size_t CompressObjective::boundary_vertices() const { return impl_->topo.boundary.size(); }

namespace {

// compress on a mesh already in spatial order (lib/core/spatial_order.h); the public compress
// below renumbers, calls this and numbers the result back.
CompressResult compress_ordered(const TetMesh& candidate, const Sdm& sdm, const CompressOptions& options,
                                const std::vector<int>* old_vertex) {
  CompressObjective::Impl impl(candidate, sdm, options, old_vertex);
  const MeshTopology& topo = impl.topo;
  const double h = impl.h;
  const double voxel = sdm.grid.min_spacing();
  const BsplineVolume& phi = impl.phi;
  Objective& objective = impl.objective;

  Eigen::VectorXd x(3 * std::ptrdiff_t(candidate.vertices.size()));
  for (std::size_t v = 0; v < candidate.vertices.size(); ++v) x.segment<3>(3 * std::ptrdiff_t(v)) = candidate.vertices[v];

  CompressResult result;
  result.spacing = h;
  result.boundary_vertices = topo.boundary.size();
  // Feature constraints: classified once, on the candidate; its fidelity terms pull each constrained
  // vertex onto its own feature from the first solve on.
  std::vector<signed char> constrained;
  const BoundaryConstraints* constraints = options.constraints.get();
  if (constraints && options.project_boundary) {
    constrained = constraints->interior_vertices ? impl.interior_constrained : constraints->classify(candidate);
    if (constrained.size() != candidate.vertices.size())
      throw InputError(options.mesh_name + ": the feature constraints classify " + std::to_string(constrained.size()) +
                       " vertices, the mesh has " + std::to_string(candidate.vertices.size()));
    for (int v : topo.boundary) result.constrained_vertices += constrained[std::size_t(v)] != 0;
    if (result.constrained_vertices == 0) constraints = nullptr;
  } else {
    constraints = nullptr;
  }
  const std::vector<signed char>* constrained_ptr = constraints ? &constrained : nullptr;
  objective.set_constraints(constraints, constrained_ptr);
  const int solves = options.rounds + (options.project_boundary ? 1 : 0);
  std::string phase;
  auto log_iteration = [&](int k, double f) {
    if (!options.log) return;
    const auto [max_phi, mean_phi] = abs_phi_max_mean(objective.boundary_phi());
    log_line(options.log, phase + " iteration " + std::to_string(k) + ": F " + format_double(f) + ", max |phi| " +
                              format_double(max_phi / voxel, "%.3f") + " voxel (mean " +
                              format_double(mean_phi / voxel, "%.3f") + ")");
  };
  // One L-BFGS solve, recorded as a phase (iterations, evaluations, time, figures at its end).
  auto solve = [&](const std::string& name, int max_iterations) {
    phase = name;
    const auto start = std::chrono::steady_clock::now();
    const int evaluations_before = objective.evaluations();
    const double tets_before = objective.evaluated_tets();
    const SolveResult s = active_set_lbfgs(objective, topo, x, 0.5 * h, max_iterations, options.tolerance,
                                           options.active_threshold, options.active_rings, options.active_max_fraction,
                                           options.precondition, log_iteration);
    CompressPhase p;
    p.name = name;
    p.iterations = s.iterations;
    p.evaluations = objective.evaluations() - evaluations_before;
    p.active_passes = s.active_passes;
    p.tet_evaluations = (objective.evaluated_tets() - tets_before) / double(candidate.tets.size());
    p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    p.objective = s.f;
    const auto [max_phi, mean_phi] = abs_phi_max_mean(objective.boundary_phi());
    p.max_abs_phi_voxels = max_phi / voxel;
    p.mean_abs_phi_voxels = mean_phi / voxel;
    std::tie(p.min_dihedral_deg, p.max_dihedral_deg) = dihedral_range(candidate, x);
    result.iterations += s.iterations;
    log_line(options.log, name + ": " + std::to_string(p.iterations) + " iterations, " +
                              std::to_string(p.evaluations) + " evaluations (" + format_double(p.tet_evaluations, "%.1f") +
                              " whole, " + std::to_string(p.active_passes) + " active-set passes), " +
                              format_double(p.seconds, "%.2f") +
                              " s; F " + format_double(p.objective) + ", max |phi| " +
                              format_double(p.max_abs_phi_voxels, "%.3f") + " voxel (mean " +
                              format_double(p.mean_abs_phi_voxels, "%.3f") + "), MiDA " +
                              format_double(p.min_dihedral_deg, "%.2f") + " deg, MaDA " +
                              format_double(p.max_dihedral_deg, "%.2f") + " deg");
    result.phases.push_back(std::move(p));
  };

  report(options.progress, "compress", 0.0);
  // Step 0 (not Eq. 1): the inward phase. A candidate's interior vertices may lie outside the
  // surface or just inside it, where Eq. 1 has no force on them and the boundary cannot pass
  // them without flattening tets: push them margin·h inside first.
  if (options.interior_margin > 0.0) {
    objective.set_fidelity_weight(1.0);
    objective.set_interior_penalty(options.interior_weight, options.interior_margin);
    solve("inward phase", options.max_iterations);
    objective.set_interior_penalty(0.0, 0.0);
  }
  // Step 1: continuation rounds, fidelity weight 1, 10, 100, ...
  double weight = 1.0;
  for (int round = 0; round < options.rounds; ++round, weight *= 10.0) {
    objective.set_fidelity_weight(weight);
    solve("round " + std::to_string(round + 1) + "/" + std::to_string(options.rounds) + " (w " +
          format_double(weight) + ")",
          options.max_iterations);
    report(options.progress, "compress", double(round + 1) / solves);
  }
  // Step 1b (not Eq. 1): one more solve at the last weight with Σ r^relax_power, letting the
  // boundary slide along the surface to relieve the worst tets.
  if (options.slide && options.relax_power != 1.0) {
    objective.set_fidelity_weight(weight / 10.0 * options.slide_fidelity);
    objective.set_power(options.relax_power);
    const int limit = constraints ? options.constrained_slide_iterations : options.slide_iterations;
    solve("sliding", limit > 0 ? limit : options.max_iterations);
    objective.set_power(1.0);
  }
  // Steps 2 and 3: project the boundary onto Φ = 0, then relax the interior around it. When a
  // projection had to be cut back, the relaxation may have made room: try again (3 times at most).
  if (options.project_boundary) {
    objective.set_boundary_fixed(true);
    objective.set_fidelity_weight(1.0);
    for (int pass = 0; pass < 3; ++pass) {
      result.projection_limited = project_boundary(candidate, topo, phi, voxel, x, constraints, constrained_ptr);
      log_line(options.log, "projected " + std::to_string(topo.boundary.size()) +
                                " boundary vertices onto the surface (" + std::to_string(result.projection_limited) +
                                " cut back to avoid inversion)");
      objective.set_power(options.relax_power);
      solve("relaxation " + std::to_string(pass + 1), options.max_iterations);
      objective.set_power(1.0);
      if (result.projection_limited == 0) break;
    }
    report(options.progress, "compress", 1.0);
  }

  // Step 4 (not in the paper): local smoothing of the worst tets by aspect ratio and dihedral
  // angle, which Σ r does not rank the same way (lib/compress/worst_tet_smoothing.h); boundary vertices
  // slide along Φ = 0.
  if (options.smooth_worst_tets && options.project_boundary) {
    TetMesh moved;
    moved.tets = candidate.tets;
    moved.vertices.resize(candidate.vertices.size());
    for (std::size_t v = 0; v < candidate.vertices.size(); ++v) moved.vertices[v] = x.segment<3>(3 * std::ptrdiff_t(v));
    std::vector<bool> on_boundary(candidate.vertices.size(), false);
    for (int v : topo.boundary) on_boundary[std::size_t(v)] = true;
    WorstTetSmoothingOptions so;
    so.joint_rounds = options.joint_rounds;
    so.project_to_surface = [&](Eigen::Vector3d& p) {
      const bool on = project_to_zero_level(phi, p, voxel) <= kZeroLevelTolerance * voxel;
      if (constraints && constraints->confine) p = constraints->confine(p);
      return on;
    };
    so.surface_normal = [&](const Eigen::Vector3d& p) {
      Eigen::Vector3d g;
      phi.value_and_gradient(p, g);
      return Eigen::Vector3d(g.normalized());
    };
    if (constraints) {  // constrained vertices move only along their features or interfaces
      so.fixed.assign(candidate.vertices.size(), false);
      for (int v : topo.boundary) so.fixed[std::size_t(v)] = constrained[std::size_t(v)] != 0;
      if (options.smooth_constrained)
        so.constrained_move = [constraints](int v, const Eigen::Vector3d& from, Eigen::Vector3d& to) {
          if (constraints->slide) return constraints->slide(v, from, to);
          to = constraints->project(v, to);
          return to.allFinite();
        };
    }
    result.smoothing = smooth_worst_tets(moved, on_boundary, so);
    const WorstTetSmoothingResult& s = result.smoothing;
    for (std::size_t v = 0; v < candidate.vertices.size(); ++v) x.segment<3>(3 * std::ptrdiff_t(v)) = moved.vertices[v];
    log_line(options.log, "worst-tet smoothing: " + std::to_string(s.moves) + " moves in " + std::to_string(s.sweeps) +
                              " sweeps, " + std::to_string(s.joint_rounds) + " joint rounds (" +
                              std::to_string(s.joint_accepted) + " of " + std::to_string(s.joint_clusters) +
                              " clusters kept); MaAR " + format_double(s.max_aspect_ratio_before, "%.3f") + " -> " +
                              format_double(s.max_aspect_ratio_after, "%.3f") + ", MiDA " +
                              format_double(s.min_dihedral_before, "%.2f") + " -> " +
                              format_double(s.min_dihedral_after, "%.2f") + " deg, MaDA " +
                              format_double(s.max_dihedral_before, "%.2f") + " -> " +
                              format_double(s.max_dihedral_after, "%.2f") + " deg, " +
                              format_double(s.seconds, "%.2f") + " s");
  }

  // Final figures with w = 1.
  objective.set_boundary_fixed(false);
  objective.set_fidelity_weight(1.0);
  Eigen::VectorXd gradient(x.size());
  result.objective = objective(x, gradient);
  if (!std::isfinite(result.objective)) throw NumericalError("compress: the result has an inverted tet");
  result.quality_sum = objective.quality_sum();
  result.evaluations = objective.evaluations();
  const auto [max_phi, mean_phi] = abs_phi_max_mean(objective.boundary_phi());
  result.max_abs_phi_voxels = max_phi / voxel;
  result.mean_abs_phi_voxels = mean_phi / voxel;
  std::tie(result.min_dihedral_deg, result.max_dihedral_deg) = dihedral_range(candidate, x);

  // Positions only, in this mesh's numbering: compress() numbers them back and adds the caller's connectivity.
  result.mesh.vertices.resize(candidate.vertices.size());
  for (std::size_t v = 0; v < candidate.vertices.size(); ++v) result.mesh.vertices[v] = x.segment<3>(3 * std::ptrdiff_t(v));
  return result;
}

// The caller's constraints, seen from the renumbered mesh: vertex indices go through `order`,
// classify() is asked about the caller's own mesh.
std::shared_ptr<const BoundaryConstraints> renumbered_constraints(const BoundaryConstraints& c, const TetMesh& original,
                                                                  const SpatialOrder& order) {
  auto r = std::make_shared<BoundaryConstraints>(c);
  const std::vector<int>& old_vertex = order.old_vertex;
  if (c.classify)
    r->classify = [&c, &original, &old_vertex](const TetMesh&) {
      const std::vector<signed char> flags = c.classify(original);
      if (flags.size() != old_vertex.size()) return flags;  // compress names the size mismatch
      std::vector<signed char> renumbered(flags.size());
      for (std::size_t i = 0; i < flags.size(); ++i) renumbered[i] = flags[std::size_t(old_vertex[i])];
      return renumbered;
    };
  if (c.project)
    r->project = [&c, &old_vertex](int v, const Eigen::Vector3d& p) { return c.project(old_vertex[std::size_t(v)], p); };
  if (c.residual)
    r->residual = [&c, &old_vertex](int v, const Eigen::Vector3d& p, Eigen::Vector3d& g) {
      return c.residual(old_vertex[std::size_t(v)], p, g);
    };
  if (c.slide)
    r->slide = [&c, &old_vertex](int v, const Eigen::Vector3d& from, Eigen::Vector3d& to) {
      return c.slide(old_vertex[std::size_t(v)], from, to);
    };
  return r;
}

}  // namespace

CompressResult compress(const TetMesh& candidate, const Sdm& sdm, const CompressOptions& options) {
  // The caller's numbering in every message about the input; then the work in spatial order
  // (docs/decisions.md#compress-spatial-order), whose result does not depend on the input's numbering.
  check_inputs(candidate, sdm, options);
  check_memory(candidate, sdm);
  const SpatialOrder order = spatial_order(candidate);
  const TetMesh ordered = reordered(candidate, order);
  CompressOptions ordered_options = options;
  if (options.constraints) ordered_options.constraints = renumbered_constraints(*options.constraints, candidate, order);
  CompressResult result = compress_ordered(ordered, sdm, ordered_options, &order.old_vertex);
  TetMesh& mesh = result.mesh;
  std::vector<Eigen::Vector3d> moved(mesh.vertices.size());
  for (std::size_t i = 0; i < moved.size(); ++i) moved[std::size_t(order.old_vertex[i])] = mesh.vertices[i];
  mesh.vertices = std::move(moved);
  mesh.tets = candidate.tets;
  mesh.triangles = candidate.triangles;  // same connectivity, still valid
  mesh.triangle_labels = candidate.triangle_labels;
  mesh.tet_labels = candidate.tet_labels;
  mesh.vertex_labels = candidate.vertex_labels;
  return result;
}

}  // namespace isotet
