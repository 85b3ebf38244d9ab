// Spatial order of a tet mesh: a renumbering of vertices and tets that keeps neighbours close in
// memory, so that per-tet loops gather their corners (and per-vertex loops their tets' gradients)
// from nearby cache lines (compress's evaluations: 19 % less wall time per evaluation on the
// 517K-tet dragon candidate, docs/decisions.md#compress-spatial-order).
// Method: vertices by their Morton (Z-order) code, 21 bits per axis over the bounding box; tets
// by their renumbered corners sorted ascending, compared lexicographically. Both keys depend on
// positions and connectivity only (ties between vertices of the same code go by old index), so any
// numbering of the same mesh maps to the same order: the order is canonical.
// Input: a mesh with finite vertices (#V ≥ 0) and valid tets. Output: new→old maps and the mesh
// renumbered with them (a tet's corners keep their local order, so orientation is kept; tet and
// vertex labels follow; triangles, fields and names are dropped). Throws nothing.
// Cost: O(#V log #V + #T log #T), 8 bytes per vertex + 20 per tet besides the copy.
#pragma once
#include <cstdint>
#include <vector>

#include "lib/core/tet_mesh.h"

namespace isotet {

struct SpatialOrder {
  std::vector<int> old_vertex;  ///< #V: new index → old index
  std::vector<int> old_tet;     ///< #T: new index → old index
  std::vector<int> new_vertex;  ///< #V: old index → new index
};

/// 63-bit Morton code of integer cell coordinates (each < 2^21): bit 3k+a is bit k of axis a.
std::uint64_t morton_code(std::uint32_t x, std::uint32_t y, std::uint32_t z);

SpatialOrder spatial_order(const TetMesh& mesh);

/// `mesh` renumbered by `order`: vertex i is mesh.vertices[old_vertex[i]], tet j is
/// mesh.tets[old_tet[j]] with its corners mapped through new_vertex.
TetMesh reordered(const TetMesh& mesh, const SpatialOrder& order);

}  // namespace isotet
