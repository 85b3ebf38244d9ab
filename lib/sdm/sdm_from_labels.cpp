#include "lib/sdm/sdm_from_labels.h"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet {
namespace {

// One non-negative integer of a selection text, or an InputError quoting the text.
int parse_label(const std::string& token, const std::string& text) {
  std::size_t used = 0;
  long value = -1;
  try {
    value = std::stol(token, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (token.empty() || used != token.size() || value < 0 || value > INT_MAX)
    throw InputError("labels \"" + text + "\": \"" + token + "\" is not a label (a whole number >= 0)");
  return int(value);
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.emplace_back();
  return parts;
}

// "1,2,5" / "1-5,7" into sorted unique labels.
std::vector<int> parse_list(const std::string& list, const std::string& text) {
  std::set<int> labels;
  for (const std::string& item : split(list, ',')) {
    const std::size_t dash = item.find('-', 1);
    if (dash == std::string::npos) {
      labels.insert(parse_label(item, text));
      continue;
    }
    const int first = parse_label(item.substr(0, dash), text), last = parse_label(item.substr(dash + 1), text);
    if (last < first) throw InputError("labels \"" + text + "\": the range " + item + " runs backwards");
    if (std::size_t(last - first) > 100000)
      throw InputError("labels \"" + text + "\": the range " + item + " holds more than 100000 labels");
    for (int l = first; l <= last; ++l) labels.insert(l);
  }
  return {labels.begin(), labels.end()};
}

bool is_whole_number(double v) { return std::isfinite(v) && v == std::floor(v) && std::abs(v) <= INT_MAX; }

}  // namespace

LabelSelection parse_label_selection(const std::string& labels, const std::string& merge, int background) {
  LabelSelection s;
  s.background = background;
  if (labels != "all" && !labels.empty()) s.labels = parse_list(labels, labels);
  std::set<int> merged;
  if (!merge.empty())
    for (const std::string& group : split(merge, ';')) {
      const std::size_t colon = group.find(':');
      if (colon == std::string::npos || group.find(':', colon + 1) != std::string::npos)
        throw InputError("merge \"" + merge + "\": \"" + group + "\" is not FROM,...:TO");
      const std::vector<int> from = parse_list(group.substr(0, colon), merge);
      const int to = parse_label(group.substr(colon + 1), merge);
      for (int l : from)
        if (!merged.insert(l).second)
          throw InputError("merge \"" + merge + "\": label " + std::to_string(l) + " is merged twice");
      s.merges.emplace_back(from, to);
    }
  return s;
}

MergedLabels::MergedLabels(const LabelSelection& selection) {
  for (const auto& [from, to] : selection.merges)
    for (int l : from) merged_to_[l] = to;
}

int MergedLabels::operator()(double value) const {
  const int l = int(value);
  const auto it = merged_to_.find(l);
  return it == merged_to_.end() ? l : it->second;
}

SdmFromLabelsResult sdm_from_labels(const Volume& volume, const SdmFromLabelsOptions& o) {
  const std::string& name = o.name;
  volume.validate(name);
  if (o.margin < 2 || o.margin > 1000) throw InputError(name + ": the label margin must be in [2, 1000] voxels");
  for (double v : volume.values)
    if (!is_whole_number(v))
      throw InputError(name + ": holds non-integer values (e.g. " + std::to_string(v) +
                       "): a label volume needs whole numbers; give a threshold for a scalar volume");

  // Step 1: the label map after the merges, and each label's voxel count and box.
  const MergedLabels mapped(o.selection);
  const auto& size = volume.grid.size;
  struct Box {
    std::size_t voxels = 0;
    std::array<int, 3> lo{INT_MAX, INT_MAX, INT_MAX}, hi{-1, -1, -1};
  };
  std::map<int, Box> boxes;
  for (int k = 0; k < size[2]; ++k)
    for (int j = 0; j < size[1]; ++j)
      for (int i = 0; i < size[0]; ++i) {
        const int l = mapped(volume.at(i, j, k));
        if (l == o.selection.background) continue;
        Box& b = boxes[l];
        ++b.voxels;
        const int ijk[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) b.lo[a] = std::min(b.lo[a], ijk[a]), b.hi[a] = std::max(b.hi[a], ijk[a]);
      }
  std::vector<int> selected = o.selection.labels;
  if (selected.empty())
    for (const auto& entry : boxes) selected.push_back(entry.first);
  for (int l : selected) {
    if (l == o.selection.background)
      throw InputError(name + ": label " + std::to_string(l) + " is the background");
    if (!boxes.count(l)) throw InputError(name + ": label " + std::to_string(l) + " is not in the volume");
  }
  if (selected.empty()) throw InputError(name + ": no label other than the background " +
                                         std::to_string(o.selection.background));

  // Step 2: each label's SDM on its box plus the margin.
  // The crop starts on a multiple of the fit's knot distance (in voxels, per axis, as sdm_from_mask
  // places them), so its B-spline knots sit where a fit over the whole volume would put them.
  std::array<int, 3> knot_step{};
  for (int a = 0; a < 3; ++a)
    knot_step[a] = std::max(1, int(std::lround(o.mask.knot_spacing * volume.grid.min_spacing() / volume.grid.spacing[a])));
  SdmFromLabelsResult result;
  for (std::size_t n = 0; n < selected.size(); ++n) {
    const auto start = std::chrono::steady_clock::now();
    const int label = selected[n];
    const Box& b = boxes[label];
    LabelRegion region;
    region.label = label;
    region.voxels = b.voxels;
    Volume crop;
    crop.type = ScalarType::UInt8;
    std::array<int, 3> last{};
    for (int a = 0; a < 3; ++a) {
      region.box_first[a] = std::max(0, b.lo[a] - o.margin) / knot_step[a] * knot_step[a];
      last[a] = std::min(size[a] - 1, b.hi[a] + o.margin);
      crop.grid.size[a] = last[a] - region.box_first[a] + 1;
    }
    crop.grid.spacing = volume.grid.spacing;
    crop.grid.directions = volume.grid.directions;
    crop.grid.origin = volume.grid.world(region.box_first[0], region.box_first[1], region.box_first[2]);
    check_allocation(double(crop.grid.sample_count()), sizeof(double), name + ": label " + std::to_string(label));
    crop.values.resize(crop.grid.sample_count());
    for (int k = 0; k < crop.grid.size[2]; ++k)
      for (int j = 0; j < crop.grid.size[1]; ++j)
        for (int i = 0; i < crop.grid.size[0]; ++i)
          crop.at(i, j, k) = mapped(volume.at(i + region.box_first[0], j + region.box_first[1],
                                              k + region.box_first[2])) == label;
    SdmFromMaskOptions mo = o.mask;
    mo.label = 1.0;
    mo.threshold.reset();
    mo.name = name + ": label " + std::to_string(label);
    mo.progress = nullptr;
    region.sdm = sdm_from_mask(crop, mo);
    std::ostringstream line;
    line << "label " << label << ": " << b.voxels << " voxels, box " << crop.grid.size[0] << "x"
         << crop.grid.size[1] << "x" << crop.grid.size[2] << ", "
         << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() << " s";
    log_line(o.log, line.str());
    result.regions.push_back(std::move(region));
    report(o.progress, "labels", double(n + 1) / double(selected.size()));
  }
  return result;
}

}  // namespace isotet
