#include "lib/numerics/bspline.h"

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>

#include "lib/core/huge_pages.h"

namespace isotet {

namespace {

// Cubic B-spline interpolation prefilter (Unser 1991; Thévenaz, Blu & Unser 2000, "Interpolation
// revisited"): one causal and one anticausal first-order recursive filter with pole z = √3 − 2,
// gain (1 − z)(1 − 1/z) = 6, whole-sample mirror boundary conditions.
constexpr double kPole = -0.26794919243112270;  // √3 − 2
constexpr double kGain = 6.0;

// Initial causal coefficient for mirror boundaries: the exact sum over the mirrored, infinitely
// extended signal when the line is shorter than the horizon where z^n drops below 1e-17, the
// truncated sum otherwise.
double initial_causal_coefficient(const double* c, int n) {
  const int horizon = int(std::ceil(std::log(1e-17) / std::log(std::abs(kPole))));
  if (horizon < n) {
    double zn = kPole, sum = c[0];
    for (int k = 1; k < horizon; ++k) {
      sum += zn * c[k];
      zn *= kPole;
    }
    return sum;
  }
  double zn = kPole;
  const double iz = 1.0 / kPole;
  double z2n = std::pow(kPole, double(n - 1));
  double sum = c[0] + z2n * c[n - 1];
  z2n *= z2n * iz;
  for (int k = 1; k <= n - 2; ++k) {
    sum += (zn + z2n) * c[k];
    zn *= kPole;
    z2n *= iz;
  }
  return sum / (1.0 - zn * zn);
}

void prefilter_line(double* c, int n) {
  if (n < 2) return;  // a single sample is its own coefficient
  for (int k = 0; k < n; ++k) c[k] *= kGain;
  c[0] = initial_causal_coefficient(c, n);
  for (int k = 1; k < n; ++k) c[k] += kPole * c[k - 1];
  c[n - 1] = (kPole / (kPole * kPole - 1.0)) * (kPole * c[n - 2] + c[n - 1]);
  for (int k = n - 2; k >= 0; --k) c[k] = kPole * (c[k + 1] - c[k]);
}

// Whole-sample mirror of an index into 0..n−1 (period 2n − 2).
inline int mirror(int k, int n) {
  if (k >= 0 && k < n) return k;  // (inside: no division)
  if (n == 1) return 0;
  const int period = 2 * n - 2;
  k %= period;
  if (k < 0) k += period;
  return k >= n ? period - k : k;
}

// Cubic B-spline weights (and derivatives) of the 4 coefficients at offsets −1..2 of the base
// index, for a fraction t in [0, 1).
struct AxisWeights {
  double w[4], dw[4], d2w[4];
  int index[4];
};

template <int order>
inline void axis_weights(double u, int n, AxisWeights& a) {
  const double base = std::floor(u);
  const double t = u - base;
  const int b = int(base);
  const double s = 1.0 - t, t2 = t * t, t3 = t2 * t;
  a.w[0] = s * s * s / 6.0;
  a.w[1] = (4.0 - 6.0 * t2 + 3.0 * t3) / 6.0;
  a.w[2] = (1.0 + 3.0 * t + 3.0 * t2 - 3.0 * t3) / 6.0;
  a.w[3] = t3 / 6.0;
  if constexpr (order >= 1) {
    a.dw[0] = -0.5 * s * s;
    a.dw[1] = -2.0 * t + 1.5 * t2;
    a.dw[2] = 0.5 + t - 1.5 * t2;
    a.dw[3] = 0.5 * t2;
  }
  if constexpr (order >= 2) {
    a.d2w[0] = s;
    a.d2w[1] = -2.0 + 3.0 * t;
    a.d2w[2] = 1.0 - 3.0 * t;
    a.d2w[3] = t;
  }
  for (int m = 0; m < 4; ++m) a.index[m] = mirror(b - 1 + m, n);
}

}  // namespace

BsplineVolume::BsplineVolume(const Volume& volume)
    : grid_(volume.grid),
      index_to_world_(volume.grid.index_to_world()),
      world_to_index_(volume.grid.index_to_world().inverse()) {
  reserve_huge(coefficients_, volume.values.size());
  coefficients_.assign(volume.values.begin(), volume.values.end());
  const std::array<int, 3> n = grid_.size;
  const std::ptrdiff_t stride[3] = {1, std::ptrdiff_t(n[0]), std::ptrdiff_t(n[0]) * n[1]};
  double* data = coefficients_.data();
  for (int axis = 0; axis < 3; ++axis) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    const std::ptrdiff_t lines = std::ptrdiff_t(n[a1]) * n[a2];
    const int length = n[axis];
#pragma omp parallel
    {
      std::vector<double> line(static_cast<std::size_t>(length));
#pragma omp for schedule(static)
      for (std::ptrdiff_t l = 0; l < lines; ++l) {
        const std::ptrdiff_t i1 = l % n[a1], i2 = l / n[a1];
        double* start = data + i1 * stride[a1] + i2 * stride[a2];
        for (int k = 0; k < length; ++k) line[std::size_t(k)] = start[k * stride[axis]];
        prefilter_line(line.data(), length);
        for (int k = 0; k < length; ++k) start[k * stride[axis]] = line[std::size_t(k)];
      }
    }
  }
}

template <int order>
double BsplineVolume::evaluate_index(const Eigen::Vector3d& u, Eigen::Vector3d& g, Eigen::Matrix3d& h) const {
  AxisWeights ax[3];
  for (int d = 0; d < 3; ++d) axis_weights<order>(u(d), grid_.size[std::size_t(d)], ax[d]);
  const std::size_t sx = 1, sy = std::size_t(grid_.size[0]), sz = sy * std::size_t(grid_.size[1]);
  double value = 0.0;
  double gx = 0, gy = 0, gz = 0, hxx = 0, hyy = 0, hzz = 0, hxy = 0, hxz = 0, hyz = 0;
  for (int k = 0; k < 4; ++k) {
    const std::size_t oz = std::size_t(ax[2].index[k]) * sz;
    for (int j = 0; j < 4; ++j) {
      const std::size_t oyz = oz + std::size_t(ax[1].index[j]) * sy;
      // Sums over i of c, c·w', c·w'' for this (j, k) row.
      double r0 = 0, r1 = 0, r2 = 0;
      for (int i = 0; i < 4; ++i) {
        const double c = coefficients_[oyz + std::size_t(ax[0].index[i]) * sx];
        r0 += c * ax[0].w[i];
        if constexpr (order >= 1) r1 += c * ax[0].dw[i];
        if constexpr (order >= 2) r2 += c * ax[0].d2w[i];
      }
      const double wy = ax[1].w[j], wz = ax[2].w[k];
      value += r0 * wy * wz;
      if constexpr (order >= 1) {
        const double dwy = ax[1].dw[j], dwz = ax[2].dw[k];
        gx += r1 * wy * wz;
        gy += r0 * dwy * wz;
        gz += r0 * wy * dwz;
        if constexpr (order >= 2) {
          hxx += r2 * wy * wz;
          hyy += r0 * ax[1].d2w[j] * wz;
          hzz += r0 * wy * ax[2].d2w[k];
          hxy += r1 * dwy * wz;
          hxz += r1 * wy * dwz;
          hyz += r0 * dwy * dwz;
        }
      }
    }
  }
  if constexpr (order >= 1) g << gx, gy, gz;
  if constexpr (order >= 2) h << hxx, hxy, hxz, hxy, hyy, hyz, hxz, hyz, hzz;
  return value;
}

double BsplineVolume::evaluate(const Eigen::Vector3d& world, int order, Eigen::Vector3d* gradient,
                               Eigen::Matrix3d* hessian) const {
  const Eigen::Vector3d u = world_to_index_ * (world - grid_.origin);
  Eigen::Vector3d q = u;
  Eigen::Vector3d free_axes = Eigen::Vector3d::Ones();  // 1 where u is inside the box
  for (int d = 0; d < 3; ++d) {
    const double hi = double(grid_.size[std::size_t(d)] - 1);
    if (!(u(d) >= 0.0)) {  // also catches NaN, which then propagates
      q(d) = 0.0;
      free_axes(d) = 0.0;
    } else if (u(d) > hi) {
      q(d) = hi;
      free_axes(d) = 0.0;
    }
  }
  if (std::isnan(u.sum())) return std::nan("");
  Eigen::Vector3d g_index;
  Eigen::Matrix3d h_index;
  double value = order == 0   ? evaluate_index<0>(q, g_index, h_index)
                 : order == 1 ? evaluate_index<1>(q, g_index, h_index)
                              : evaluate_index<2>(q, g_index, h_index);
  if (order >= 1) {
    // Clamped axes do not move q: their index derivatives vanish.
    g_index = g_index.cwiseProduct(free_axes);
    *gradient = world_to_index_.transpose() * g_index;
    if (order >= 2) {
      h_index = free_axes.asDiagonal() * h_index * free_axes.asDiagonal();
      *hessian = world_to_index_.transpose() * h_index * world_to_index_;
    }
  }
  if (free_axes.minCoeff() < 1.0) {
    // Outside: add |d|, d = M (u − q) = A (x − o) + const with A = M diag(clamped) W.
    const Eigen::Vector3d offset = index_to_world_ * (u - q);
    const double distance = offset.norm();
    value += distance;
    if (order >= 1 && distance > 0.0) {
      const Eigen::Matrix3d a =
          index_to_world_ * (Eigen::Vector3d::Ones() - free_axes).asDiagonal() * world_to_index_;
      const Eigen::Vector3d n = offset / distance;
      *gradient += a.transpose() * n;
      if (order >= 2)
        *hessian += a.transpose() * (Eigen::Matrix3d::Identity() - n * n.transpose()) * a / distance;
    }
  }
  return value;
}

double BsplineVolume::value(const Eigen::Vector3d& world) const { return evaluate(world, 0, nullptr, nullptr); }

double BsplineVolume::value_and_gradient(const Eigen::Vector3d& world, Eigen::Vector3d& gradient) const {
  return evaluate(world, 1, &gradient, nullptr);
}

double BsplineVolume::value_gradient_hessian(const Eigen::Vector3d& world, Eigen::Vector3d& gradient,
                                             Eigen::Matrix3d& hessian) const {
  return evaluate(world, 2, &gradient, &hessian);
}

namespace {

// Nearest sign change of Φ from p (where Φ = value ≠ 0) on rays in the 26 lattice directions, at
// the smallest of the radii 1/4, 1/2, 1, 2 voxels that has one, bisected to the crossing; false
// when no ray crosses.
bool nearest_crossing_on_rays(const BsplineVolume& phi, double value, double voxel, Eigen::Vector3d& p) {
  for (double radius : {0.25, 0.5, 1.0, 2.0}) {
    double nearest = INFINITY;
    Eigen::Vector3d crossing = p;
    for (int d = 0; d < 27; ++d) {
      const Eigen::Vector3d direction(d % 3 - 1, d / 3 % 3 - 1, d / 9 - 1);
      if (d == 13) continue;  // (0, 0, 0)
      Eigen::Vector3d inside = p, outside = p + radius * voxel * direction.normalized();
      if (!(phi.value(outside) * value < 0)) continue;
      for (int it = 0; it < 50; ++it) {  // keeps phi(inside) with value's sign, phi(outside) opposite
        const Eigen::Vector3d mid = 0.5 * (inside + outside);
        (phi.value(mid) * value > 0 ? inside : outside) = mid;
      }
      const double distance = (inside - p).norm();
      if (distance < nearest) nearest = distance, crossing = inside;
    }
    if (std::isfinite(nearest)) {
      p = crossing;
      return true;
    }
  }
  return false;
}

}  // namespace

double project_to_zero_level(const BsplineVolume& phi, Eigen::Vector3d& p, double voxel) {
  Eigen::Vector3d g;
  double value = phi.value_and_gradient(p, g);
  for (int it = 0; it < 40 && value != 0.0; ++it) {
    const double g2 = g.squaredNorm();
    if (!(g2 > 1e-12)) break;
    Eigen::Vector3d step = (value / g2) * g;
    // No step longer than half a voxel: where |∇Φ| is small a full step jumps to another part of
    // the surface (dragon 538K: a vertex 0.22 voxel off went 0.9 voxel the other way).
    if (step.norm() > 0.5 * voxel) step *= 0.5 * voxel / step.norm();
    bool improved = false;
    for (double scale = 1.0; scale > 1e-3; scale *= 0.5) {
      const Eigen::Vector3d trial = p - scale * step;
      Eigen::Vector3d trial_gradient;
      const double trial_value = phi.value_and_gradient(trial, trial_gradient);
      if (std::abs(trial_value) < std::abs(value)) {
        p = trial;
        value = trial_value;
        g = trial_gradient;
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  if (std::abs(value) > kZeroLevelTolerance * voxel && nearest_crossing_on_rays(phi, value, voxel, p))
    return std::abs(phi.value(p));
  return std::abs(value);
}

}  // namespace isotet
