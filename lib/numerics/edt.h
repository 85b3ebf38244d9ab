// Exact Euclidean distance transforms on regular grids with anisotropic spacing, and the
// zero-crossing distance Φ_zc of a binary mask (METHOD.md "Binary mask → SDM", step 1).
//
// Method: Felzenszwalb & Huttenlocher, "Distance transforms of sampled functions" (Theory of
// Computing 8, 2012): the squared distance is separable, d²(p) = min_q Σ_a s_a²(p_a − q_a)², and
// each 1-D pass is the lower envelope of parabolas, O(n) per line. The first pass (along i) is a
// two-sweep scan of a binary feature line. Lines of each pass run in parallel (OpenMP); every
// line is computed independently, so results do not depend on the thread count.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace isotet {

/// Squared distances and nearest features of an exact EDT.
struct EdtResult {
  /// Per voxel (i fastest): squared distance, in squared units of `spacing`, to the nearest
  /// feature voxel centre; +inf when the grid has no feature voxel.
  std::vector<double> squared_distance;
  /// Per voxel: linear index (Grid::index convention) of one nearest feature voxel; -1 if none.
  /// Ties are broken deterministically (the smallest coordinate on the last pass axis wins).
  std::vector<std::int32_t> nearest;
};

/// Exact squared EDT of the voxels with feature[n] != 0.
/// feature: size[0]*size[1]*size[2] flags, i fastest. spacing: distance between voxel centres
/// along i, j, k (> 0). Throws InputError on a size mismatch or bad spacing, ResourceError if the
/// grid has more than 2^31-1 voxels or the arrays exceed the memory limit.
EdtResult squared_edt(const std::vector<std::uint8_t>& feature, const std::array<int, 3>& size,
                      const Eigen::Vector3d& spacing);

/// Zero-crossing voxels of a binary mask: voxels with at least one 6-neighbour of the other
/// label (voxels beyond the grid count as outside, so an object touching the border is closed
/// there). inside: per-voxel flags, i fastest.
std::vector<std::uint8_t> zero_crossing_voxels(const std::vector<std::uint8_t>& inside,
                                               const std::array<int, 3>& size);

/// Φ_zc and what the later steps need from it.
struct ZeroCrossingDistance {
  /// Φ_zc per voxel: Euclidean distance (units of spacing) to the nearest zero-crossing voxel
  /// centre, negative inside, 0 on the zero-crossing voxels themselves (METHOD.md step 1).
  std::vector<double> phi;
  /// Nearest zero-crossing voxel of each voxel (linear index).
  std::vector<std::int32_t> nearest;
};

/// Φ_zc of a binary mask (see above). Throws InputError when the mask has no zero-crossing voxel.
ZeroCrossingDistance zero_crossing_distance(const std::vector<std::uint8_t>& inside,
                                            const std::array<int, 3>& size,
                                            const Eigen::Vector3d& spacing);

}  // namespace isotet
