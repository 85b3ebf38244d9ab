#include "lib/numerics/label_fields.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "lib/core/error.h"
#include "lib/numerics/bspline.h"

namespace isotet {

LabelFields::LabelFields(const std::vector<int>& labels, const std::vector<const Sdm*>& sdms) : labels_(labels) {
  if (labels.empty()) throw InputError("label fields: no region");
  if (labels.size() != sdms.size()) throw InputError("label fields: as many labels as SDMs are needed");
  std::set<int> seen;
  min_spacing_ = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (!seen.insert(labels[i]).second)
      throw InputError("label fields: label " + std::to_string(labels[i]) + " appears twice");
    const Sdm& sdm = *sdms[i];
    sdm.validate("label " + std::to_string(labels[i]));
    splines_.push_back(std::make_unique<BsplineVolume>(sdm));
    // The grid's world box: the bounds of its 8 corners (any direction matrix).
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d u((c & 1) ? sdm.grid.size[0] - 1 : 0, (c & 2) ? sdm.grid.size[1] - 1 : 0,
                              (c & 4) ? sdm.grid.size[2] - 1 : 0);
      const Eigen::Vector3d w = sdm.grid.world(u);
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
    }
    // The least sample on the grid's faces: beyond the box Φ ≥ that + the distance to the box.
    double face_min = std::numeric_limits<double>::infinity();
    const auto& n = sdm.grid.size;
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i)
          if (i == 0 || j == 0 || k == 0 || i == n[0] - 1 || j == n[1] - 1 || k == n[2] - 1)
            face_min = std::min(face_min, sdm.at(i, j, k));
    face_min_.push_back(face_min);
    box_lo_.push_back(lo);
    box_hi_.push_back(hi);
    min_spacing_ = std::min(min_spacing_, sdm.grid.min_spacing());
  }
}

LabelFields::~LabelFields() = default;
LabelFields::LabelFields(LabelFields&&) noexcept = default;
LabelFields& LabelFields::operator=(LabelFields&&) noexcept = default;

int LabelFields::region_of_label(int label) const {
  const auto it = std::find(labels_.begin(), labels_.end(), label);
  return it == labels_.end() ? -1 : int(it - labels_.begin());
}

double LabelFields::value(int region, const Eigen::Vector3d& world) const {
  return splines_[std::size_t(region)]->value(world);
}

double LabelFields::value_and_gradient(int region, const Eigen::Vector3d& world, Eigen::Vector3d& gradient) const {
  return splines_[std::size_t(region)]->value_and_gradient(world, gradient);
}

int LabelFields::nearest(const Eigen::Vector3d& world, double* depth) const {
  // Outside a region's box its Φ is at least the distance to the box plus the least sample on the
  // box's faces: regions whose bound exceeds the second best so far cannot change the answer.
  const double inf = std::numeric_limits<double>::infinity();
  double best = inf, second = inf;
  int best_region = -1;
  for (std::size_t r = 0; r < splines_.size(); ++r) {
    const Eigen::Vector3d outside = (box_lo_[r] - world).cwiseMax(world - box_hi_[r]).cwiseMax(0.0);
    if (outside.norm() + face_min_[r] > second) continue;
    const double v = splines_[r]->value(world);
    if (v < best) {
      second = best;
      best = v;
      best_region = int(r);
    } else if (v < second) {
      second = v;
    }
  }
  if (best_region < 0) {  // every box farther than +inf: impossible for finite points; take region 0
    best_region = 0;
    best = splines_[0]->value(world);
  }
  if (depth) *depth = second - best;
  return best_region;
}

}  // namespace isotet
