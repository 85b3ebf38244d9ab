// Cubic B-spline interpolation of a volume: the SDM "wrapped in a cubic B-spline" (METHOD.md),
// giving values, gradients and Hessians anywhere, C² smooth. The coefficients are prefiltered
// (Unser's recursive filter, mirror boundaries) so the spline interpolates the samples exactly.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "lib/core/volume.h"

namespace isotet {

class BsplineVolume {
 public:
  /// Prefilters `volume` (O(N), multithreaded over lines). Precondition: volume.validate() passes.
  explicit BsplineVolume(const Volume& volume);

  /// Interpolated value at a world point. Outside the grid the value at the nearest point of
  /// the grid box plus the distance to that box is returned, so an SDM stays "outside" there.
  /// ("Nearest" = clamping the continuous index per axis, the Euclidean nearest point for an
  /// orthogonal direction matrix; the distance is the world length of the clamped offset.)
  /// The gradient and Hessian below are the exact derivatives of that function, so outside the
  /// box the gradient points away from it and the spline stays C⁰ across the box faces.
  /// Thread-safe (const, no allocation).
  double value(const Eigen::Vector3d& world) const;
  /// Value and world-space gradient.
  double value_and_gradient(const Eigen::Vector3d& world, Eigen::Vector3d& gradient) const;
  /// Value, world-space gradient and Hessian.
  double value_gradient_hessian(const Eigen::Vector3d& world, Eigen::Vector3d& gradient,
                                Eigen::Matrix3d& hessian) const;
  const Grid& grid() const { return grid_; }

 private:
  // order 0: value; 1: + gradient; 2: + Hessian (world coordinates).
  double evaluate(const Eigen::Vector3d& world, int order, Eigen::Vector3d* gradient,
                  Eigen::Matrix3d* hessian) const;
  // The spline at a continuous index inside the box: value, index-space gradient and Hessian
  // (as far as `order`, a template argument so the unused sums are not compiled in).
  template <int order>
  double evaluate_index(const Eigen::Vector3d& index, Eigen::Vector3d& gradient, Eigen::Matrix3d& hessian) const;

  Grid grid_;
  Eigen::Matrix3d index_to_world_;  // grid_.index_to_world()
  Eigen::Matrix3d world_to_index_;  // inverse of grid_.index_to_world()
  std::vector<double> coefficients_;
};

/// Moves p onto the spline's zero level set; returns the final |value| (world units). Damped
/// Newton steps p ← p − Φ ∇Φ/|∇Φ|², at most half a voxel long, each halved until |Φ| decreases:
/// near thin parts |∇Φ| drops below 1 and a full step can overshoot to the far side of the
/// feature. Newton stalls where Φ has a local extremum near the surface — a crease narrower than
/// the spline resolves; if |Φ| is then still above kZeroLevelTolerance `voxel`, the nearest sign
/// change of Φ on rays in the 26 lattice directions (radius 1/4, 1/2, 1, 2 voxels, nearest radius
/// first) is bisected instead. p is left where Newton stopped when none is found.
/// Why damped, and why the rays: docs/decisions.md#numerics-projection.
double project_to_zero_level(const BsplineVolume& phi, Eigen::Vector3d& p, double voxel);
/// |Φ|, in voxels, below which a point counts as on the zero level set.
constexpr double kZeroLevelTolerance = 1e-3;

}  // namespace isotet
