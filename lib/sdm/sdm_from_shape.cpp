#include "lib/sdm/sdm_from_shape.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet {

namespace {

const char* kind_name(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::Sphere: return "sphere";
    case ShapeKind::Box: return "box";
    case ShapeKind::Capsule: return "capsule";
    case ShapeKind::Torus: return "torus";
    case ShapeKind::Ellipsoid: return "ellipsoid";
  }
  return "shape";
}

bool positive(double x) { return x > 0 && std::isfinite(x); }

// Eberly's bisection for the root s > s0 of Σ (r_i z_i / (s + r_i))² = 1 (r_last = 1).
template <int N>
double eberly_root(const std::array<double, N>& r, const std::array<double, N>& z, double g) {
  std::array<double, N> n;
  double length = 0;
  for (int i = 0; i < N; ++i) n[i] = r[i] * z[i], length = std::hypot(length, n[i]);
  double s0 = z[N - 1] - 1, s1 = g < 0 ? 0.0 : length - 1, s = 0;
  for (int iteration = 0; iteration < 2200; ++iteration) {
    s = 0.5 * (s0 + s1);
    if (s == s0 || s == s1) break;
    double value = -1;
    for (int i = 0; i < N; ++i) {
      const double ratio = n[i] / (s + r[i]);
      value += ratio * ratio;
    }
    if (value > 0)
      s0 = s;
    else if (value < 0)
      s1 = s;
    else
      break;
  }
  return s;
}

// Distance from (y0, y1), y >= 0, to the ellipse with semi-axes e0 >= e1 > 0.
double ellipse_distance(double e0, double e1, double y0, double y1) {
  if (y1 > 0) {
    if (y0 > 0) {
      const double z0 = y0 / e0, z1 = y1 / e1, g = z0 * z0 + z1 * z1 - 1;
      if (g == 0) return 0;
      const double r0 = (e0 / e1) * (e0 / e1);
      const double s = eberly_root<2>({r0, 1.0}, {z0, z1}, g);
      const double x0 = r0 * y0 / (s + r0), x1 = y1 / (s + 1);
      return std::hypot(x0 - y0, x1 - y1);
    }
    return std::abs(y1 - e1);
  }
  const double numer0 = e0 * y0, denom0 = e0 * e0 - e1 * e1;
  if (numer0 < denom0) {
    const double xde0 = numer0 / denom0;
    const double x0 = e0 * xde0, x1 = e1 * std::sqrt(std::max(0.0, 1 - xde0 * xde0));
    return std::hypot(x0 - y0, x1);
  }
  return std::abs(y0 - e0);
}

// Distance from y >= 0 to the ellipsoid with semi-axes e0 >= e1 >= e2 > 0 (Eberly 2013).
double ellipsoid_distance(const std::array<double, 3>& e, const std::array<double, 3>& y) {
  if (y[2] > 0) {
    if (y[1] > 0) {
      if (y[0] > 0) {
        const double z0 = y[0] / e[0], z1 = y[1] / e[1], z2 = y[2] / e[2];
        const double g = z0 * z0 + z1 * z1 + z2 * z2 - 1;
        if (g == 0) return 0;
        const double r0 = (e[0] / e[2]) * (e[0] / e[2]), r1 = (e[1] / e[2]) * (e[1] / e[2]);
        const double s = eberly_root<3>({r0, r1, 1.0}, {z0, z1, z2}, g);
        const double x0 = r0 * y[0] / (s + r0), x1 = r1 * y[1] / (s + r1), x2 = y[2] / (s + 1);
        return std::sqrt((x0 - y[0]) * (x0 - y[0]) + (x1 - y[1]) * (x1 - y[1]) + (x2 - y[2]) * (x2 - y[2]));
      }
      return ellipse_distance(e[1], e[2], y[1], y[2]);
    }
    if (y[0] > 0) return ellipse_distance(e[0], e[2], y[0], y[2]);
    return std::abs(y[2] - e[2]);
  }
  const double denom0 = e[0] * e[0] - e[2] * e[2], denom1 = e[1] * e[1] - e[2] * e[2];
  const double numer0 = e[0] * y[0], numer1 = e[1] * y[1];
  if (numer0 < denom0 && numer1 < denom1) {
    const double xde0 = numer0 / denom0, xde1 = numer1 / denom1;
    const double discr = 1 - xde0 * xde0 - xde1 * xde1;
    if (discr > 0) {
      const double x0 = e[0] * xde0, x1 = e[1] * xde1, x2 = e[2] * std::sqrt(discr);
      return std::sqrt((x0 - y[0]) * (x0 - y[0]) + (x1 - y[1]) * (x1 - y[1]) + x2 * x2);
    }
  }
  return ellipse_distance(e[0], e[1], y[0], y[1]);
}

double signed_ellipsoid_distance(const Eigen::Vector3d& radii, const Eigen::Vector3d& q) {
  // Sort the axes by decreasing semi-axis and fold the point into the first octant.
  std::array<int, 3> axes{0, 1, 2};
  std::sort(axes.begin(), axes.end(), [&](int a, int b) { return radii[a] > radii[b]; });
  std::array<double, 3> e, y;
  double level = 0;
  for (int k = 0; k < 3; ++k) {
    e[k] = radii[axes[k]];
    y[k] = std::abs(q[axes[k]]);
    level += (y[k] / e[k]) * (y[k] / e[k]);
  }
  const double d = ellipsoid_distance(e, y);
  return level < 1 ? -d : d;
}

}  // namespace

ShapeKind shape_kind_from_name(const std::string& name) {
  for (ShapeKind kind : {ShapeKind::Sphere, ShapeKind::Box, ShapeKind::Capsule, ShapeKind::Torus, ShapeKind::Ellipsoid})
    if (name == kind_name(kind)) return kind;
  throw InputError("unknown shape '" + name + "' (sphere, box, capsule, torus, ellipsoid)");
}

void validate_shape(const Shape& s) {
  const std::string name = kind_name(s.kind);
  if (!s.centre.allFinite()) throw InputError(name + ": centre must be finite");
  switch (s.kind) {
    case ShapeKind::Sphere:
      if (!positive(s.radius)) throw InputError(name + ": radius must be positive and finite");
      break;
    case ShapeKind::Box:
      if (!positive(s.size.minCoeff()) || !s.size.allFinite()) throw InputError(name + ": size must be positive and finite");
      break;
    case ShapeKind::Capsule:
      if (!positive(s.radius)) throw InputError(name + ": radius must be positive and finite");
      if (!(s.length >= 0) || !std::isfinite(s.length)) throw InputError(name + ": length must be >= 0 and finite");
      break;
    case ShapeKind::Torus:
      if (!positive(s.minor) || !positive(s.major)) throw InputError(name + ": major and minor radii must be positive and finite");
      if (!(s.minor < s.major)) throw InputError(name + ": minor radius must be smaller than the major radius");
      break;
    case ShapeKind::Ellipsoid:
      if (!positive(s.radii.minCoeff()) || !s.radii.allFinite()) throw InputError(name + ": radii must be positive and finite");
      break;
  }
}

double shape_distance(const Shape& s, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = p - s.centre;
  switch (s.kind) {
    case ShapeKind::Sphere: return q.norm() - s.radius;
    case ShapeKind::Box: {
      const Eigen::Vector3d d = q.cwiseAbs() - 0.5 * s.size;
      return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
    }
    case ShapeKind::Capsule: {
      const double half = 0.5 * s.length;
      const double z = std::clamp(q.z(), -half, half);
      return (q - Eigen::Vector3d(0, 0, z)).norm() - s.radius;
    }
    case ShapeKind::Torus: return std::hypot(std::hypot(q.x(), q.y()) - s.major, q.z()) - s.minor;
    case ShapeKind::Ellipsoid: return signed_ellipsoid_distance(s.radii, q);
  }
  return 0;
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> shape_bounds(const Shape& s) {
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  switch (s.kind) {
    case ShapeKind::Sphere: half.setConstant(s.radius); break;
    case ShapeKind::Box: half = 0.5 * s.size; break;
    case ShapeKind::Capsule: half = Eigen::Vector3d(s.radius, s.radius, s.radius + 0.5 * s.length); break;
    case ShapeKind::Torus: half = Eigen::Vector3d(s.major + s.minor, s.major + s.minor, s.minor); break;
    case ShapeKind::Ellipsoid: half = s.radii; break;
  }
  return {s.centre - half, s.centre + half};
}

Sdm sdm_from_shape(const Shape& shape, const SdmFromShapeOptions& options) {
  validate_shape(shape);
  if (!positive(options.voxel_size)) throw InputError("voxel size must be positive and finite");
  if (options.padding < 0) throw InputError("padding must be >= 0");
  const double h = options.voxel_size;
  const auto [lo, hi] = shape_bounds(shape);
  double samples[3], count = 1;
  for (int axis = 0; axis < 3; ++axis) {
    samples[axis] = std::ceil((hi[axis] - lo[axis]) / h - 1e-9) + 1 + 2.0 * options.padding;
    count *= samples[axis];
  }
  char what[160];
  std::snprintf(what, sizeof what, "%s: SDM of %.0fx%.0fx%.0f samples at voxel %g", kind_name(shape.kind), samples[0],
                samples[1], samples[2], h);
  check_allocation(count, sizeof(double), what);
  if (std::max({samples[0], samples[1], samples[2]}) > 2e9) throw ResourceError(std::string(what) + ": too many samples");

  Sdm sdm;
  sdm.type = ScalarType::Float32;
  sdm.grid.spacing.setConstant(h);
  sdm.grid.origin = lo - Eigen::Vector3d::Constant(options.padding * h);
  for (int axis = 0; axis < 3; ++axis) sdm.grid.size[axis] = int(samples[axis]);
  sdm.values.resize(sdm.grid.sample_count());
  report(options.progress, "distance", 0.0);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < sdm.grid.size[2]; ++k)
    for (int j = 0; j < sdm.grid.size[1]; ++j)
      for (int i = 0; i < sdm.grid.size[0]; ++i) sdm.at(i, j, k) = shape_distance(shape, sdm.grid.world(i, j, k));
  report(options.progress, "distance", 1.0);
  return sdm;
}

}  // namespace isotet
