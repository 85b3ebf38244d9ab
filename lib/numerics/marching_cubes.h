// Iso-surface of a scalar volume (the zero level set of an SDM) as a closed triangle surface:
// the input TetGen needs for comparison meshes (bench/paper).
//
// Method: marching tetrahedra over the Kuhn (Freudenthal) split of every grid cell into 6 tets
// along its main diagonal — a conforming triangulation of the whole grid, so the surface has no
// cracks and no ambiguous cases (unlike table-driven marching cubes). Per tet with vertices of
// both signs (inside: value < iso; outside: value ≥ iso) one triangle (1 or 3 inside) or two
// (2 inside) join the crossing points of its edges, placed by linear interpolation and shared
// between tets through a per-edge vertex key (so the output is an indexed, watertight mesh for a
// level set that stays inside the grid). Each triangle is oriented counter-clockwise seen from
// outside (its normal points from the inside vertices' centroid to the outside vertices').
// The crossing parameter t along an edge is clamped to [clamp, 1 − clamp] so that no two
// surface vertices coincide where the level set passes through a sample.
// `stride` s > 1 samples every s-th grid point along each axis (a coarser surface).
// Vertices are in world units (grid.world), numbered in order of first use. Deterministic; serial
// (linear: crossing edges are looked up in two rolling layers of per-grid-point slots, no hashing).
#pragma once
#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"

namespace isotet {

struct IsoSurfaceOptions {
  double iso = 0.0;      ///< level, in the volume's units
  int stride = 1;        ///< use every stride-th sample along each axis, ≥ 1
  double clamp = 0.02;   ///< crossing parameter kept in [clamp, 1 − clamp], 0 ≤ clamp < 0.5
};

/// Throws InputError for an invalid volume (Volume::validate), bad options, or a grid with
/// fewer than 2 samples (after the stride) along an axis.
TriMesh iso_surface(const Volume& volume, const IsoSurfaceOptions& options = {});

}  // namespace isotet
