// Regular-grid scalar volumes in world coordinates: masks, CT and signed distance maps.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace isotet {

/// Sample type a volume had on disk, and the type a writer uses.
enum class ScalarType { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };
const char* scalar_type_name(ScalarType type);

/// A regular grid placed in the world. Sample (i, j, k) sits at
///   world = origin + directions * diag(spacing) * (i, j, k)ᵀ,
/// the convention of NRRD "space origin"/"space directions" and of a NIfTI sform.
struct Grid {
  std::array<int, 3> size{0, 0, 0};                    ///< samples along i, j, k
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();    ///< world position of sample (0,0,0)
  Eigen::Vector3d spacing = Eigen::Vector3d::Ones();   ///< world distance between samples, > 0
  Eigen::Matrix3d directions = Eigen::Matrix3d::Identity();  ///< columns: unit axis directions

  std::size_t sample_count() const {
    return std::size_t(size[0]) * std::size_t(size[1]) * std::size_t(size[2]);
  }
  /// Linear index, i fastest.
  std::size_t index(int i, int j, int k) const {
    return std::size_t(i) + std::size_t(size[0]) * (std::size_t(j) + std::size_t(size[1]) * std::size_t(k));
  }
  /// directions * diag(spacing): maps index offsets to world offsets.
  Eigen::Matrix3d index_to_world() const { return directions * spacing.asDiagonal(); }
  Eigen::Vector3d world(const Eigen::Vector3d& ijk) const { return origin + index_to_world() * ijk; }
  Eigen::Vector3d world(int i, int j, int k) const { return world(Eigen::Vector3d(i, j, k)); }
  /// Continuous index coordinates of a world point (inverse of world()).
  Eigen::Vector3d continuous_index(const Eigen::Vector3d& world_point) const;
  double min_spacing() const { return spacing.minCoeff(); }
  /// Axis-aligned world box of the sample positions: (min, max).
  std::pair<Eigen::Vector3d, Eigen::Vector3d> world_bounds() const;
  /// True when directions is the identity (axis-aligned grid).
  bool axis_aligned() const { return directions.isIdentity(1e-12); }
};

/// Scalar samples on a Grid, i fastest. For a signed distance map (Sdm) the values are
/// world-unit distances to the surface, negative inside (METHOD.md conventions).
struct Volume {
  Grid grid;
  std::vector<double> values;               ///< grid.sample_count() samples
  ScalarType type = ScalarType::Float32;    ///< type read from disk / type to write

  double& at(int i, int j, int k) { return values[grid.index(i, j, k)]; }
  double at(int i, int j, int k) const { return values[grid.index(i, j, k)]; }
  /// Throws InputError naming `what` if sizes disagree, spacing is not positive or a value is NaN/inf.
  void validate(const std::string& what) const;
};

/// A signed distance map: negative inside, world units.
using Sdm = Volume;

}  // namespace isotet
