// The one door to TetGen (Hang Si, WIAS; AGPL-3+): tetrahedralise a closed triangle surface for
// comparison meshes. Built only with the CMake option ISOTET_WITH_TETGEN (target isotet_tetgen),
// so the rest of isotet stays under its own licence. TetGen's *file formats* (.node/.ele) are
// read and written in formats/tetgen_files without linking TetGen.
#pragma once
#include <string>

#include "lib/core/tet_mesh.h"
#include "lib/core/tri_mesh.h"

namespace isotet {

/// Typed form of TetGen's switch string (TetGen manual §4.2). Defaults give "-pq1.2Q".
struct TetgenOptions {
  bool quality = true;               ///< q: refine for quality
  double max_radius_edge = 1.2;      ///< q<r>: radius–edge bound (TetGen's default 2.0)
  double min_dihedral_deg = 0.0;     ///< q<r>/<d>: dihedral bound in degrees; 0 = TetGen's default
  double max_volume = 0.0;           ///< a<v>: maximum tet volume, world units³; 0 = none
  bool preserve_surface = false;     ///< Y: no Steiner points on the input surface
  std::string extra_switches;        ///< appended verbatim, for experts (e.g. "T1e-10")

  /// The switch string handed to tetrahedralize(), e.g. "pq1.2/15Q".
  std::string switches() const;
};

/// Meshes the volume bounded by `surface` (closed, not self-intersecting, world units).
/// Returns positively oriented tets (TetGen's orientation is isotet's) with the boundary
/// triangles in mesh.triangles. Throws InputError for TetGen's input errors (self-intersection,
/// too-small features, close facets) and NumericalError for its internal errors, with TetGen's
/// code and meaning in the message.
TetMesh tetgen_tetrahedralize(const TriMesh& surface, const TetgenOptions& options = {});

}  // namespace isotet
