// tetmesh --labels outputs (issue 18): the --names table, the interface triangles written with the
// mesh, one surface per region for --surface.
#pragma once
#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "formats/registry.h"
#include "lib/core/error.h"
#include "lib/core/region_interfaces.h"
#include "lib/core/tet_mesh.h"
#include "lib/core/volume.h"
#include "lib/sdm/sdm_from_labels.h"

namespace isotet::tools {

/// Before any work: markers that would not fit an int (the largest selected label, or the
/// volume's largest value for "all", and the background). (--surface - is refused by tetmesh.)
inline void check_region_outputs(const Volume& volume, const LabelSelection& selection, const std::string& name) {
  double largest = selection.background;
  if (selection.labels.empty()) {
    for (double v : volume.values) largest = std::max(largest, v);
  } else {
    for (int l : selection.labels) largest = std::max(largest, double(l));
  }
  try {
    interface_marker_base(largest < 2147483647.0 ? int(std::max(largest, 0.0)) : 2147483647);
  } catch (const InputError& e) {
    throw InputError(name + ": " + e.what());
  }
}

/// The mesh's region names (those of `names` for labels it has), its interface triangles, and one
/// stderr line (even under -q) listing the named labels not meshed, the background excepted.
inline void add_region_outputs(TetMesh& mesh, int background, const std::map<int, std::string>& names,
                               const std::string& names_file) {
  std::vector<int> present = mesh.tet_labels;
  std::sort(present.begin(), present.end());
  present.erase(std::unique(present.begin(), present.end()), present.end());
  std::string missing;
  int missing_count = 0;
  for (const auto& [label, name] : names) {
    if (std::binary_search(present.begin(), present.end(), label))
      mesh.tet_label_names[label] = name;
    else if (label != background)
      missing += (missing_count++ ? ", " : "") + std::to_string(label) + " (" + name + ")";
  }
  if (missing_count)
    std::fprintf(stderr, "tetmesh: %s: warning: %d named label%s not meshed: %s\n", names_file.c_str(), missing_count,
                 missing_count > 1 ? "s" : "", missing.c_str());
  add_interface_triangles(mesh, background);
}

}  // namespace isotet::tools
