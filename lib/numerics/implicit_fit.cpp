#include "lib/numerics/implicit_fit.h"

#include <LBFGS.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet {
namespace {

// Uniform cubic B-spline weights of the 4 knots base-1..base+2 at fraction f ∈ [0, 1), and their
// derivatives with respect to the knot coordinate.
void cubic_weights(double f, double w[4], double dw[4]) {
  const double g = 1.0 - f, f2 = f * f, f3 = f2 * f;
  w[0] = g * g * g / 6.0;
  w[1] = (3.0 * f3 - 6.0 * f2 + 4.0) / 6.0;
  w[2] = (-3.0 * f3 + 3.0 * f2 + 3.0 * f + 1.0) / 6.0;
  w[3] = f3 / 6.0;
  dw[0] = -0.5 * g * g;
  dw[1] = 1.5 * f2 - 2.0 * f;
  dw[2] = -1.5 * f2 + f + 0.5;
  dw[3] = 0.5 * f2;
}

// Taps of one axis at one voxel: knots first..first+n-1 (n = 3 when the voxel sits on a knot).
struct AxisTaps {
  int first = 0;
  int n = 0;
  double w[4]{}, dw[4]{};  // dw: derivative w.r.t. the world coordinate along the axis
};

AxisTaps voxel_taps(int v, int knot_spacing, double spacing) {
  AxisTaps t;
  const int base = v / knot_spacing + 1;
  const int rem = v % knot_spacing;
  cubic_weights(double(rem) / knot_spacing, t.w, t.dw);
  for (double& d : t.dw) d /= knot_spacing * spacing;
  t.first = base - 1;
  t.n = rem == 0 ? 3 : 4;
  return t;
}

// Block size of the fixed-order sums of the smoothness terms (deterministic whatever the thread
// count). An evaluation is one parallel region (a fork/join costs more than the per-unknown copies
// when the cores are shared: libgomp spin-waits on a loaded machine).
constexpr std::size_t kSumBlock = 4096;
// Knot planes per slab of the coloured scatter (a sample touches 4 consecutive planes).
constexpr int kSlab = 4;
// Largest x gap (voxels) between consecutive samples of one run: wider gaps start a new run, whose
// knot window would otherwise span knots no sample needs. Why 4 (1 to 8 within 2 %):
// docs/decisions.md#sdm-mask-fit-row-sums.
constexpr int kRunGap = 4;

// Samples [begin, end) of one voxel row (same j, k, increasing i), whose x taps lie in the knot
// window first_knot .. first_knot + knots − 1 (along axis 0).
struct Run {
  std::size_t begin, end;
  int first_knot, knots;
};

class FitProblem {
 public:
  FitProblem(const ImplicitFitSamples& s, const ImplicitFitOptions& o, ImplicitSpline& spline)
      : s_(s), alpha_(o.alpha), anchor_(o.anchor), smoothness_(o.smoothness), spline_(spline) {
    unit_ = s.spacing.minCoeff();
    for (int a = 0; a < 3; ++a) {
      taps_[a].resize(s.size[a]);
      for (int v = 0; v < s.size[a]; ++v) {
        taps_[a][v] = voxel_taps(v, o.knot_spacing[a], s.spacing[a]);
      }
    }
    const std::size_t ns = s.voxel.size();
    ijk_.resize(ns);
    for (std::size_t n = 0; n < ns; ++n) {
      const std::int32_t v = s.voxel[n];
      ijk_[n] = {int(v % s.size[0]), int((v / s.size[0]) % s.size[1]), int(v / (std::int64_t(s.size[0]) * s.size[1]))};
    }
    // Unknowns: knots whose support holds a sample.
    std::vector<std::uint8_t> used(spline.coefficients().size(), 0);
    for (std::size_t n = 0; n < ns; ++n) {
      const AxisTaps &ta = taps_[0][ijk_[n][0]], &tb = taps_[1][ijk_[n][1]], &tc = taps_[2][ijk_[n][2]];
      for (int c = 0; c < tc.n; ++c)
        for (int b = 0; b < tb.n; ++b)
          for (int a = 0; a < ta.n; ++a) used[spline.knot_index(ta.first + a, tb.first + b, tc.first + c)] = 1;
    }
    for (std::size_t j = 0; j < used.size(); ++j)
      if (used[j]) unknowns_.push_back(std::int32_t(j));
    unknown_of_.assign(used.size(), -1);
    for (std::size_t u = 0; u < unknowns_.size(); ++u) unknown_of_[unknowns_[u]] = std::int32_t(u);
    const int ka = spline.knots()[0], kb = spline.knots()[1];
    unknown_coord_.resize(unknowns_.size());
    for (std::size_t u = 0; u < unknowns_.size(); ++u) {
      const std::int32_t j = unknowns_[u];
      unknown_coord_[u] = {int(j % ka), int((j / ka) % kb), int(j / (std::int64_t(ka) * kb))};
    }
    // Knots near a kink take no part in the smoothness penalty.
    for (const std::int32_t v : s.kinks) {
      const std::int64_t vi = v % s.size[0], vj = (v / s.size[0]) % s.size[1], vk = v / (std::int64_t(s.size[0]) * s.size[1]);
      const AxisTaps &ta = taps_[0][vi], &tb = taps_[1][vj], &tc = taps_[2][vk];
      for (int c = 0; c < tc.n; ++c)
        for (int b = 0; b < tb.n; ++b)
          for (int a = 0; a < ta.n; ++a) unknown_of_[spline.knot_index(ta.first + a, tb.first + b, tc.first + c)] = -1;
    }
    scatter_.assign(spline.coefficients().size(), 0.0);
    // Slabs of kSlab knot planes along k: samples are in voxel order, so each slab is a range.
    // A sample writes to planes first..first+3, so slabs g and g+2 never write the same knot.
    slab_start_.push_back(0);
    for (std::size_t n = 0; n < ns; ++n) {
      const int slab = taps_[2][ijk_[n][2]].first / kSlab;
      while (int(slab_start_.size()) <= slab) slab_start_.push_back(n);
    }
    slab_start_.push_back(ns);
    // Runs: samples of one voxel row (same j, k) at most kRunGap voxels apart share the row's
    // coefficient sums (evaluate_run); per slab a range of runs.
    run_of_slab_.push_back(0);
    for (std::size_t g = 0; g + 1 < slab_start_.size(); ++g) {
      for (std::size_t n = slab_start_[g]; n < slab_start_[g + 1];) {
        std::size_t end = n + 1;
        while (end < slab_start_[g + 1] && ijk_[end][1] == ijk_[n][1] && ijk_[end][2] == ijk_[n][2] &&
               ijk_[end][0] - ijk_[end - 1][0] <= kRunGap)
          ++end;
        const AxisTaps &first = taps_[0][ijk_[n][0]], &last = taps_[0][ijk_[end - 1][0]];
        runs_.push_back({n, end, first.first, last.first + last.n - first.first});
        max_run_knots_ = std::max(max_run_knots_, runs_.back().knots);
        n = end;
      }
      run_of_slab_.push_back(runs_.size());
    }
  }

  std::size_t unknowns() const { return unknowns_.size(); }

  // Quasi-interpolant start: wⱼ = Σ β dᵢ / Σ β over the samples in the support of knot j, both
  // sums spread from the samples run by run (as the gradient is).
  Eigen::VectorXd initial_guess() {
    std::vector<double> weight(scatter_.size(), 0.0);
    for (const std::int32_t j : unknowns_) scatter_[j] = 0.0;
#pragma omp parallel
    {
      RunSums numerator(max_run_knots_), denominator(max_run_knots_);  // (their dy, dz sums stay 0)
      for_each_slab([&](int g) {
        for (std::size_t r = run_of_slab_[g]; r < run_of_slab_[g + 1]; ++r) {
          const Run& run = runs_[r];
          std::fill_n(numerator.g_value.begin(), run.knots, 0.0);
          std::fill_n(denominator.g_value.begin(), run.knots, 0.0);
          for (std::size_t n = run.begin; n < run.end; ++n) {
            const AxisTaps& ta = taps_[0][ijk_[n][0]];
            const int offset = ta.first - run.first_knot;
            for (int m = 0; m < ta.n; ++m) {
              numerator.g_value[offset + m] += ta.w[m] * s_.target[n];
              denominator.g_value[offset + m] += ta.w[m];
            }
          }
          scatter_run(run, numerator, scatter_);
          scatter_run(run, denominator, weight);
        }
      });
    }
    Eigen::VectorXd x(unknowns_.size());
    for (std::size_t u = 0; u < unknowns_.size(); ++u) {
      const std::int32_t j = unknowns_[u];
      x[u] = weight[j] > 0 ? scatter_[j] / weight[j] : 0.0;
    }
    return x;
  }

  // The unknowns' values in a full coefficient vector.
  Eigen::VectorXd gather_start(const std::vector<double>& coefficients) const {
    Eigen::VectorXd x(unknowns_.size());
    for (std::size_t u = 0; u < unknowns_.size(); ++u) x[u] = coefficients[unknowns_[u]];
    return x;
  }

  void set_least_squares(bool ls) { least_squares_ = ls; }

  // F(x) and its gradient; LBFGS++ calling convention.
  int evaluations = 0;
  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& grad) {
    ++evaluations;
    std::vector<double>& W = spline_.coefficients();
    const double inv_unit2 = 1.0 / (unit_ * unit_);
    const long long n_unknowns = (long long)unknowns_.size();
    const int slabs = int(slab_start_.size()) - 1;
    const bool smooth = smoothness_ > 0 && !least_squares_;
    const long long penalty_blocks = smooth ? (n_unknowns + (long long)kSumBlock - 1) / (long long)kSumBlock : 0;
    slab_terms_.assign(std::size_t(slabs), 0.0);
    penalty_terms_.assign(std::size_t(penalty_blocks), 0.0);
    // One parallel region: the coefficients in, the slabs in two colours, the gradient out, the
    // smoothness terms. Each slab's and each block's sum goes in a fixed order, and the totals
    // add them in order: the result does not depend on the thread count.
#pragma omp parallel
    {
#pragma omp for schedule(static)
      for (long long u = 0; u < n_unknowns; ++u) {
        W[unknowns_[u]] = x[u];
        scatter_[unknowns_[u]] = 0.0;
      }
      RunSums sums(max_run_knots_);
      for_each_slab([&](int g) {
        double slab_total = 0;
        for (std::size_t r = run_of_slab_[g]; r < run_of_slab_[g + 1]; ++r) {
          const Run& run = runs_[r];
          row_sums(run, sums);
          for (std::size_t n = run.begin; n < run.end; ++n) {
            double I, gr[3];
            evaluate(run, sums, n, I, gr);
            const double d = s_.target[n] - I;
            double term = 0, dI = 0, q[3] = {0, 0, 0};
            if (least_squares_) {
              term = d * d * inv_unit2;
              dI = -2.0 * d * inv_unit2;
            } else {
              const double h = s_.half_width[n];
              if (d > h) {
                term = (d - h) * (d - h) * inv_unit2;
                dI = -2.0 * (d - h) * inv_unit2;
              } else if (d < -h) {
                term = (d + h) * (d + h) * inv_unit2;
                dI = -2.0 * (d + h) * inv_unit2;
              }
              term += anchor_ * d * d * inv_unit2;
              dI -= 2.0 * anchor_ * d * inv_unit2;
              const double norm =
                  std::sqrt(gr[0] * gr[0] + gr[1] * gr[1] + gr[2] * gr[2]);
              term += alpha_ * (norm - 1.0) * (norm - 1.0);
              const double factor =
                  norm > 0 ? 2.0 * alpha_ * (norm - 1.0) / norm : 0.0;
              for (int a = 0; a < 3; ++a)
                q[a] = factor * gr[a];
            }
            slab_total += term;
            add_to_run(run, sums, n, dI, q);
          }
          scatter_run(run, sums, scatter_);
        }
        slab_terms_[std::size_t(g)] = slab_total;
      });
#pragma omp for schedule(static)
      for (long long u = 0; u < n_unknowns; ++u) grad[u] = scatter_[unknowns_[u]];
      if (smooth) {
#pragma omp for schedule(static)
        for (long long block = 0; block < penalty_blocks; ++block)
          penalty_terms_[std::size_t(block)] =
              add_smoothness(x, grad, block * (long long)kSumBlock, std::min(n_unknowns, (block + 1) * (long long)kSumBlock));
      }
    }
    double f = 0;
    for (double t : slab_terms_) f += t;
    for (double t : penalty_terms_) f += t;
    if (f < best_f_) {
      best_f_ = f;
      best_x_ = x;
    }
    return f;
  }

  // μ Σ (Δ³ₐ w)² / unit² over every run of 4 consecutive unknown knots (none near a kink) along each axis a (the
  // third differences of the coefficients, ∝ ∂³I/∂xₐ³ in a knot cell), for the runs starting at
  // unknowns [begin, end): returns their sum (in order), and adds their gradient to grad there.
  double add_smoothness(const Eigen::VectorXd& x, Eigen::VectorXd& grad, long long begin, long long end) const {
    static constexpr double c[4] = {-1.0, 3.0, -3.0, 1.0};
    const double scale = smoothness_ / (unit_ * unit_);
    const int ka = spline_.knots()[0], kb = spline_.knots()[1];
    const std::int64_t stride[3] = {1, ka, std::int64_t(ka) * kb};
    // Third difference of the run starting at knot j, at coordinate `coord` along axis a; false if
    // the run leaves the lattice or a knot of it is not unknown.
    auto run = [&](std::int64_t j, int a, int coord, double& value) {
      if (coord < 0 || coord + 3 >= spline_.knots()[a]) return false;
      value = 0;
      for (int p = 0; p < 4; ++p) {
        const std::int32_t v = unknown_of_[j + p * stride[a]];
        if (v < 0) return false;
        value += c[p] * x[v];
      }
      return true;
    };
    double total = 0;
    for (long long u = begin; u < end; ++u) {
      const std::int64_t j = unknowns_[u];
      const std::array<int, 3>& coord = unknown_coord_[u];
      double term = 0, g = 0, value = 0;
      for (int a = 0; a < 3; ++a) {
        if (run(j, a, coord[a], value)) term += value * value;
        for (int p = 0; p < 4; ++p)  // runs holding j at position p
          if (run(j - p * stride[a], a, coord[a] - p, value)) g += 2.0 * c[p] * value;
      }
      total += scale * term;
      grad[u] += scale * g;
    }
    return total;
  }

  void reset_best() { best_f_ = std::numeric_limits<double>::infinity(); }
  double best_f() const { return best_f_; }
  const Eigen::VectorXd& best_x() const { return best_x_; }

  // Writes x into the spline's coefficients (the rest stay 0).
  void store(const Eigen::VectorXd& x) {
    for (std::size_t u = 0; u < unknowns_.size(); ++u) spline_.coefficients()[unknowns_[u]] = x[u];
  }

 private:
  // A run's row sums: per knot a of its x window, the coefficients summed over the row's 4×4 (b, c)
  // knots with the tensor weights of I (value), of ∂I/∂y and of ∂I/∂z; and the adjoint sums the
  // run's samples add before scatter_run spreads them over those knots.
  struct RunSums {
    explicit RunSums(int knots) : value(knots), dy(knots), dz(knots), g_value(knots), g_dy(knots), g_dz(knots) {}
    std::vector<double> value, dy, dz, g_value, g_dy, g_dz;
  };

  void row_sums(const Run& run, RunSums& sums) const {
    const AxisTaps &tb = taps_[1][ijk_[run.begin][1]], &tc = taps_[2][ijk_[run.begin][2]];
    const std::vector<double>& W = spline_.coefficients();
    std::fill_n(sums.value.begin(), run.knots, 0.0);
    std::fill_n(sums.dy.begin(), run.knots, 0.0);
    std::fill_n(sums.dz.begin(), run.knots, 0.0);
    std::fill_n(sums.g_value.begin(), run.knots, 0.0);
    std::fill_n(sums.g_dy.begin(), run.knots, 0.0);
    std::fill_n(sums.g_dz.begin(), run.knots, 0.0);
    for (int c = 0; c < tc.n; ++c)
      for (int b = 0; b < tb.n; ++b) {
        const double* row = &W[spline_.knot_index(run.first_knot, tb.first + b, tc.first + c)];
        const double wbc = tb.w[b] * tc.w[c], dbc = tb.dw[b] * tc.w[c], bdc = tb.w[b] * tc.dw[c];
        for (int a = 0; a < run.knots; ++a) {
          sums.value[a] += row[a] * wbc;
          sums.dy[a] += row[a] * dbc;
          sums.dz[a] += row[a] * bdc;
        }
      }
  }

  // I and ∇I (world units) at sample n of `run` from its row sums.
  void evaluate(const Run& run, const RunSums& sums, std::size_t n, double& I, double g[3]) const {
    const AxisTaps& ta = taps_[0][ijk_[n][0]];
    const int offset = ta.first - run.first_knot;
    double v = 0, gx = 0, gy = 0, gz = 0;
    for (int a = 0; a < ta.n; ++a) {
      v += ta.w[a] * sums.value[offset + a];
      gx += ta.dw[a] * sums.value[offset + a];
      gy += ta.w[a] * sums.dy[offset + a];
      gz += ta.w[a] * sums.dz[offset + a];
    }
    I = v;
    g[0] = gx;
    g[1] = gy;
    g[2] = gz;
  }

  // Adds sample n's ∂F/∂I = dI and ∂F/∂∇I = q to the run's adjoint sums.
  void add_to_run(const Run& run, RunSums& sums, std::size_t n, double dI, const double q[3]) const {
    const AxisTaps& ta = taps_[0][ijk_[n][0]];
    const int offset = ta.first - run.first_knot;
    for (int a = 0; a < ta.n; ++a) {
      sums.g_value[offset + a] += ta.w[a] * dI + ta.dw[a] * q[0];
      sums.g_dy[offset + a] += ta.w[a] * q[1];
      sums.g_dz[offset + a] += ta.w[a] * q[2];
    }
  }

  // Calls fn(g) for every slab g, in two colours (even slabs, then odd), the slabs of one colour
  // spread over the threads: a sample writes to 4 consecutive knot planes, so slabs g and g + 2
  // never write the same knot. An orphaned `omp for`: call it inside a parallel region.
  template <class Fn>
  void for_each_slab(Fn&& fn) const {
    const int slabs = int(slab_start_.size()) - 1;
    for (int colour = 0; colour < 2; ++colour) {
#pragma omp for schedule(dynamic, 1)
      for (int g = colour; g < slabs; g += 2) fn(g);
    }
  }

  // Adds the run's adjoint sums to the knots of its window in `out` (the transpose of row_sums:
  // ∂F/∂w into scatter_, or the quasi-interpolant's sums).
  void scatter_run(const Run& run, const RunSums& sums, std::vector<double>& out) const {
    const AxisTaps &tb = taps_[1][ijk_[run.begin][1]], &tc = taps_[2][ijk_[run.begin][2]];
    for (int c = 0; c < tc.n; ++c)
      for (int b = 0; b < tb.n; ++b) {
        double* row = &out[spline_.knot_index(run.first_knot, tb.first + b, tc.first + c)];
        const double wbc = tb.w[b] * tc.w[c], dbc = tb.dw[b] * tc.w[c], bdc = tb.w[b] * tc.dw[c];
        for (int a = 0; a < run.knots; ++a) row[a] += sums.g_value[a] * wbc + sums.g_dy[a] * dbc + sums.g_dz[a] * bdc;
      }
  }

  const ImplicitFitSamples& s_;
  double alpha_;
  double anchor_;
  double smoothness_;
  double unit_ = 1;
  bool least_squares_ = true;
  ImplicitSpline& spline_;
  std::array<std::vector<AxisTaps>, 3> taps_;
  std::vector<std::array<int, 3>> ijk_;
  std::vector<std::int32_t> unknowns_;
  std::vector<std::array<int, 3>> unknown_coord_;  // knot lattice coordinates (a, b, c) of each unknown
  std::vector<std::int32_t> unknown_of_;  // coefficient index -> unknown; -1 if fixed at 0 or near a kink
  std::vector<double> slab_terms_;     // per slab: its samples' terms summed in order
  std::vector<double> penalty_terms_;  // per block of kSumBlock unknowns: their smoothness terms
  std::vector<double> scatter_;
  std::vector<std::size_t> slab_start_;
  std::vector<Run> runs_;
  std::vector<std::size_t> run_of_slab_;  // slab g's runs: runs_[run_of_slab_[g], run_of_slab_[g + 1])
  int max_run_knots_ = 0;
  double best_f_ = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_x_;
};

// Runs L-BFGS; a line-search failure near the optimum keeps the best point seen.
int minimise(FitProblem& problem, Eigen::VectorXd& x, int max_iterations) {
  if (max_iterations <= 0) return 0;
  LBFGSpp::LBFGSParam<double> param;
  param.m = 8;
  param.max_iterations = max_iterations;
  param.epsilon = 1e-6;
  param.epsilon_rel = 1e-7;
  param.past = 3;
  param.delta = 1e-7;
  LBFGSpp::LBFGSSolver<double> solver(param);
  problem.reset_best();
  double fx = 0;
  int iterations = max_iterations;
  try {
    iterations = solver.minimize(problem, x, fx);
  } catch (const std::exception&) {
    // Line search stalled (flat dead zone / rounding): the best point seen is the answer.
  }
  if (problem.best_x().size() == x.size()) x = problem.best_x();
  return iterations;
}

}  // namespace

ImplicitSpline::ImplicitSpline(const std::array<int, 3>& size, const Eigen::Vector3d& spacing,
                               const std::array<int, 3>& knot_spacing)
    : knot_spacing_(knot_spacing), spacing_(spacing) {
  for (int a = 0; a < 3; ++a) knots_[a] = (size[a] - 1) / knot_spacing[a] + 4;
  check_allocation(double(knots_[0]) * knots_[1] * knots_[2], sizeof(double), "implicit fit lattice");
  coefficients_.assign(std::size_t(knots_[0]) * knots_[1] * knots_[2], 0.0);
}

double ImplicitSpline::value(const Eigen::Vector3d& p) const {
  Eigen::Vector3d g;
  return value_and_gradient(p, g);
}

double ImplicitSpline::value_and_gradient(const Eigen::Vector3d& p, Eigen::Vector3d& gradient) const {
  int first[3];
  double w[3][4], dw[3][4];
  for (int a = 0; a < 3; ++a) {
    const double u = p[a] / (spacing_[a] * knot_spacing_[a]) + 1.0;
    const double base = std::floor(u);
    cubic_weights(u - base, w[a], dw[a]);
    for (double& d : dw[a]) d /= spacing_[a] * knot_spacing_[a];
    first[a] = int(base) - 1;
  }
  double v = 0, gx = 0, gy = 0, gz = 0;
  // Coefficients beyond the lattice count as 0; `checked` is false when all 64 knots are in it
  // (every query of the closest-point search), and the loops are then compiled without the tests.
  auto accumulate = [&](auto checked) {
    for (int c = 0; c < 4; ++c) {
      const int kc = first[2] + c;
      if (checked && (kc < 0 || kc >= knots_[2])) continue;
      for (int b = 0; b < 4; ++b) {
        const int kb = first[1] + b;
        if (checked && (kb < 0 || kb >= knots_[1])) continue;
        double s0 = 0, s1 = 0;
        for (int a = 0; a < 4; ++a) {
          const int ka = first[0] + a;
          if (checked && (ka < 0 || ka >= knots_[0])) continue;
          const double coefficient = coefficients_[knot_index(ka, kb, kc)];
          s0 += coefficient * w[0][a];
          s1 += coefficient * dw[0][a];
        }
        v += s0 * w[1][b] * w[2][c];
        gx += s1 * w[1][b] * w[2][c];
        gy += s0 * dw[1][b] * w[2][c];
        gz += s0 * w[1][b] * dw[2][c];
      }
    }
  };
  if (first[0] >= 0 && first[1] >= 0 && first[2] >= 0 && first[0] + 3 < knots_[0] && first[1] + 3 < knots_[1] &&
      first[2] + 3 < knots_[2])
    accumulate(std::false_type{});
  else
    accumulate(std::true_type{});
  gradient = {gx, gy, gz};
  return v;
}

ImplicitFit fit_implicit(const ImplicitFitSamples& samples, const ImplicitFitOptions& options) {
  const std::size_t ns = samples.voxel.size();
  if (ns == 0) throw InputError("implicit fit: no band sample");
  if (samples.target.size() != ns || samples.half_width.size() != ns)
    throw InputError("implicit fit: voxel, target and half_width sizes differ");
  for (int a = 0; a < 3; ++a)
    if (options.knot_spacing[a] < 1) throw InputError("implicit fit: knot spacing must be an integer >= 1");
  if (!(options.alpha >= 0) || !std::isfinite(options.alpha)) throw InputError("implicit fit: alpha must be >= 0");
  if (!(options.anchor >= 0) || !std::isfinite(options.anchor)) throw InputError("implicit fit: anchor must be >= 0");
  if (!(options.smoothness >= 0) || !std::isfinite(options.smoothness))
    throw InputError("implicit fit: smoothness must be >= 0");
  for (int a = 0; a < 3; ++a)
    if (samples.size[a] <= 0) throw InputError("implicit fit: grid has an empty axis");
  if (!(samples.spacing.array() > 0).all() || !samples.spacing.allFinite())
    throw InputError("implicit fit: spacing must be positive and finite");
  const std::int64_t voxels = std::int64_t(samples.size[0]) * samples.size[1] * samples.size[2];
  for (std::size_t n = 0; n < ns; ++n) {
    if (samples.voxel[n] < 0 || samples.voxel[n] >= voxels)
      throw InputError("implicit fit: sample voxel index outside the grid");
    if (!std::isfinite(samples.target[n]) || !(samples.half_width[n] >= 0) || !std::isfinite(samples.half_width[n]))
      throw InputError("implicit fit: non-finite target or negative half width");
  }
  for (const std::int32_t v : samples.kinks)
    if (v < 0 || v >= voxels) throw InputError("implicit fit: kink voxel index outside the grid");
  check_allocation(double(ns), 12 * sizeof(double), "implicit fit samples");

  ImplicitFit fit;
  fit.spline = ImplicitSpline(samples.size, samples.spacing, options.knot_spacing);
  FitProblem problem(samples, options, fit.spline);
  fit.unknowns = problem.unknowns();
  report(options.progress, "implicit fit", 0.0);

  Eigen::VectorXd x;
  Eigen::VectorXd g;
  if (options.start) {
    if (options.start->size() != fit.spline.coefficients().size())
      throw InputError("implicit fit: warm start has the wrong number of coefficients");
    x = problem.gather_start(*options.start);
    g.resize(x.size());
  } else {
    x = problem.initial_guess();
    problem.set_least_squares(true);
    fit.ls_iterations = minimise(problem, x, options.ls_iterations);
    g.resize(x.size());
    fit.ls_objective = problem(x, g);
  }
  report(options.progress, "implicit fit", 0.4);

  problem.set_least_squares(false);
  fit.initial_objective = problem(x, g);
  fit.iterations = minimise(problem, x, options.max_iterations);
  fit.objective = problem(x, g);
  fit.evaluations = problem.evaluations;
  problem.store(x);
  report(options.progress, "implicit fit", 1.0);
  return fit;
}

}  // namespace isotet
