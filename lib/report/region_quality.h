// Quality per region of a multi-label mesh (quality-report --by-region; issue 18): for each label
// of mesh.tet_labels its tets, MiDA, MaDA (lib/numerics/tet_measures.h), volume, and whether the
// region's boundary (the faces between its tets and another label's or none, oriented out of the
// region) is a closed 2-manifold (lib/core/tet_mesh.h surface_topology).
// Input: a TetMesh (#V×3 world units, #T×4) with #T tet_labels (empty: one region, label 0).
// Output: one row per label, ascending. Throws nothing beyond TetMesh's own invariants.
// Cost: O(#T log #T) (faces sorted).
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "lib/core/tet_mesh.h"

namespace isotet {

struct RegionQuality {
  int label = 0;
  std::size_t tets = 0;
  double MiDA = 0, MaDA = 0;  ///< degrees
  double volume = 0;          ///< world units³ (sum of signed tet volumes)
  bool closed_manifold = false;
  int euler_characteristic = 0;  ///< of the region's boundary
};

std::vector<RegionQuality> region_quality(const TetMesh& mesh);

/// The rows as a text table: label, tets, MiDA, MaDA, volume, closed, Euler.
std::string format_region_quality_table(const std::string& name, const std::vector<RegionQuality>& rows);

}  // namespace isotet
