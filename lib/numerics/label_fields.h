// Label fields: the signed distance Φ_l of each region of a label volume, evaluated anywhere, and
// the region nearest a point (the smallest Φ). What the candidate's region step and the compression
// onto interfaces share (METHOD.md "Compression"; the interface of labels a and b is Φ_a = Φ_b).
// Input: per region its label and SDM (world units, negative inside), typically on the label's
// bounding box plus a margin (lib/sdm/sdm_from_labels.h). Each SDM becomes a cubic B-spline
// (lib/numerics/bspline.h); beyond its grid Φ is the value at the nearest grid point plus the
// distance to the grid box, so a region is "far" outside its crop and the nearest-region rule holds
// as long as the crops reach a few voxels beyond each label.
// Throws InputError for no region, a repeated label, or an SDM that fails validate().
// Cost: one B-spline prefilter per region (O(crop samples)); value() is one spline evaluation;
// nearest() evaluates only the regions whose box is within the best value found (box lower bound).
#pragma once
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "lib/core/volume.h"

namespace isotet {

class BsplineVolume;

class LabelFields {
 public:
  /// labels[i] is the label of sdms[i]; both the same length, labels distinct.
  LabelFields(const std::vector<int>& labels, const std::vector<const Sdm*>& sdms);
  ~LabelFields();
  LabelFields(LabelFields&&) noexcept;
  LabelFields& operator=(LabelFields&&) noexcept;

  int regions() const { return int(labels_.size()); }
  int label(int region) const { return labels_[std::size_t(region)]; }
  /// The region index of a label, −1 if none.
  int region_of_label(int label) const;
  /// Φ of one region at a world point (world units). Thread-safe.
  double value(int region, const Eigen::Vector3d& world) const;
  double value_and_gradient(int region, const Eigen::Vector3d& world, Eigen::Vector3d& gradient) const;
  /// The region with the smallest Φ at `world` (ties: the smaller index) and, in `depth`, the gap
  /// between the second smallest Φ and the smallest (≥ 0: how clearly the point is in that region;
  /// +inf with one region). Thread-safe.
  int nearest(const Eigen::Vector3d& world, double* depth = nullptr) const;
  /// The smallest spacing of the regions' grids (world units).
  double min_spacing() const { return min_spacing_; }

 private:
  std::vector<int> labels_;
  std::vector<std::unique_ptr<BsplineVolume>> splines_;
  std::vector<Eigen::Vector3d> box_lo_, box_hi_;  // world axis-aligned box of each grid
  std::vector<double> face_min_;                  // least sample on each grid's faces
  double min_spacing_ = 0.0;
};

}  // namespace isotet
