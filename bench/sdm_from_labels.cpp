// bench_sdm_from_labels: per-label SDMs of the multi-label segmentations in ../shared/data
// (lib/sdm/sdm_from_labels.h): labels, voxels, crop sizes, seconds per label and in all, and the
// cost against one full-volume fit of the union (the bound issue 18 sets: far below labels × that).
//   bench_sdm_from_labels [label-volume.nii.gz ...]   (default: both TotalSegmentator examples)
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "formats/registry.h"
#include "lib/sdm/sdm_from_labels.h"
#include "lib/sdm/sdm_from_mask.h"

using namespace isotet;

namespace {
double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> files(argv + 1, argv + argc);
  if (files.empty())
    files = {ISOTET_SHARED_DATA_DIR "/ct/totalsegmentator/example_seg.nii.gz",
             ISOTET_SHARED_DATA_DIR "/ct/totalsegmentator/example_seg_dicom.nii.gz"};
  for (const std::string& file : files) {
    Volume v;
    try {
      v = formats::read_volume(file);
    } catch (const std::exception& e) {
      std::printf("%s: skipped (%s)\n", file.c_str(), e.what());
      continue;
    }
    std::printf("== %s: %dx%dx%d voxels of %.3gx%.3gx%.3g\n", file.c_str(), v.grid.size[0], v.grid.size[1],
                v.grid.size[2], v.grid.spacing[0], v.grid.spacing[1], v.grid.spacing[2]);
    SdmFromLabelsOptions o;
    o.name = file;
    std::size_t crop_samples = 0;
    auto start = std::chrono::steady_clock::now();
    const SdmFromLabelsResult r = sdm_from_labels(v, o);
    const double labels_seconds = seconds_since(start);
    std::printf("label   voxels      crop\n");
    for (const LabelRegion& region : r.regions) {
      crop_samples += region.sdm.grid.sample_count();
      std::printf("%5d %8zu %4dx%4dx%4d\n", region.label, region.voxels, region.sdm.grid.size[0],
                  region.sdm.grid.size[1], region.sdm.grid.size[2]);
    }
    start = std::chrono::steady_clock::now();
    SdmFromMaskOptions union_options;
    union_options.name = file;
    sdm_from_mask(v, union_options);  // every non-zero voxel: the union
    const double union_seconds = seconds_since(start);
    std::printf("%zu labels: %.2f s (crops %.2fx the volume's samples); one fit of the union %.2f s; "
                "ratio %.2f (labels x union would be %zu)\n",
                r.regions.size(), labels_seconds, double(crop_samples) / double(v.grid.sample_count()),
                union_seconds, labels_seconds / union_seconds, r.regions.size());
  }
  return 0;
}
