// sdm-from-labels: one signed distance map per tissue of a label volume (a segmentation:
// TotalSegmentator's organs, a brain's grey/white matter), the input of a multi-region mesh.
// Steps:
//  1. Labels: the selection (`labels`, default every non-background value), merges (`2,3:2` turns
//     labels 2 and 3 into 2) and the background value give the label map; a requested label absent
//     from the volume is an error naming it.
//  2. Per label, its bounding box in voxels plus `margin` voxels (clamped to the volume): the label's
//     SDM is sdm_from_mask (sub-voxel fit, METHOD.md "Binary mask → SDM") on that crop only, so the
//     cost grows with the labels' boxes, not labels × volume. Beyond its box a label's Φ is at least
//     the margin (world units: margin × the smallest spacing), which is all a mesher needs to tell
//     which label is nearest.
// Interfaces between labels a and b are where Φ_a = Φ_b (both ≈ 0 on a shared face).
// Input: an integer-valued volume (any integer sample type, or floats holding whole numbers).
// Output: per selected label its voxel count and SDM (world units, negative inside) on the crop's
// grid (same spacing and directions as the input; origin moved to the crop's first voxel).
// Throws InputError "<name>: ..." for a non-integer volume, a bad selection string, an absent label,
// no label left to mesh, bad sdm_from_mask options; ResourceError over the memory limit.
// Cost: Σ over labels of sdm_from_mask on the label's box; one pass over the volume for the boxes.
#pragma once
#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "lib/core/progress.h"
#include "lib/core/volume.h"
#include "lib/sdm/sdm_from_mask.h"

namespace isotet {

/// Which labels of a label volume become regions.
struct LabelSelection {
  std::vector<int> labels;                              ///< empty = every label present but the background
  std::vector<std::pair<std::vector<int>, int>> merges; ///< each: these labels become that one (before selection)
  int background = 0;                                   ///< the value that is no region
};

/// Parses `labels` ("all", "1,2,5", "1-5,7") and `merge` ("" or "2,3:2;8,9:8": groups separated by
/// ';', each "from,...:to"). Throws InputError naming the text on a syntax error, a negative or
/// reversed range, or a label merged twice.
LabelSelection parse_label_selection(const std::string& labels, const std::string& merge = "", int background = 0);

/// The label a voxel carries after the selection's merges (its own value where no merge names it).
class MergedLabels {
 public:
  explicit MergedLabels(const LabelSelection& selection);
  int operator()(double value) const;

 private:
  std::map<int, int> merged_to_;
};

struct SdmFromLabelsOptions {
  LabelSelection selection;
  int margin = 3;                 ///< voxels added around each label's box, ≥ 2 (Φ beyond it ≥ margin voxels)
  SdmFromMaskOptions mask;        ///< fit options of each label's SDM (label/threshold/name are set here)
  std::string name = "labels";    ///< the volume's file name, starting error messages
  ProgressFn progress;            ///< stage "labels": fraction of the labels done
  LogFn log;                      ///< one line per label (voxels, box, seconds)
};

/// One region: a selected label and its SDM.
struct LabelRegion {
  int label = 0;
  std::size_t voxels = 0;                ///< voxels carrying it after the merges
  std::array<int, 3> box_first{0, 0, 0}; ///< first voxel of the crop in the input grid
  Sdm sdm;                               ///< on the crop's grid, world units, negative inside
};

struct SdmFromLabelsResult {
  std::vector<LabelRegion> regions;  ///< in increasing label order
};

SdmFromLabelsResult sdm_from_labels(const Volume& labels, const SdmFromLabelsOptions& options = {});

}  // namespace isotet
