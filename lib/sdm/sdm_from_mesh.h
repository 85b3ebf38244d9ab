// sdm-from-mesh: the signed distance map of a triangle surface (scan, CAD export, tet boundary).
// Output: a Float32 Sdm, Φ < 0 inside (METHOD.md conventions), on cubic voxels h over the mesh's box
// plus `padding` voxels a side, sample (i, j, k) at origin + h·(i, j, k): it overlays the mesh.
//  1. Band: the samples within band·h of the surface, exact, found one of two ways (`band_method`;
//     Auto picks the cheaper from the triangles' sizes and count; the same distances):
//   1a. scatter_band (triangles not much smaller than a voxel): each triangle visits the samples of
//     its box grown by band·h, keeping per sample the smallest exact distance (bounding-sphere and
//     plane tests skip a triangle that cannot beat the best so far); threads own slabs of k-planes.
//   1b. exact_band (many triangles per voxel): points ≤ h apart on every triangle mark their nearest
//     sample (each surface point within 1.45 h of a mark); an EDT (Felzenszwalb & Huttenlocher 2012) of
//     the marks selects candidates within (band + 1.5) h, each a BVH query (lib/numerics/bvh.h) bounded
//     by band·h, the EDT and the closest triangles of the previous sample in its row and previous row.
//  2. Propagate: a feature EDT over the band gives each other sample its nearest band sample s, and the
//     exact distance to the nearest closest triangle of s and of its 6 neighbours' nearest band samples:
//     an upper bound, within one voxel of exact (tests; docs/decisions.md#sdm-mesh-propagate); unless `exact`.
//  3. Sign: winding number w > 0.5 (lib/numerics/winding_number.h, fast tree), negated for a mesh of
//     negative signed volume (clockwise input works too). A block of samples in a ball the surface
//     provably misses takes one sample's sign (blocks 16³ down to 2³); a sample left copies a
//     6-neighbour's when their distance lower bounds sum over h (a few Jacobi passes); the rest is
//     evaluated one by one. Exact for watertight, outward-oriented input. Holes: the sign follows
//     w's 0.5 "soap film" (small holes close; near a rim the copy can carry a sign a voxel or two);
//     back-to-back duplicate faces cancel, same-side duplicates and nested shells stay inside, a
//     few flipped faces disturb the sign only within about their own size.
// Deterministic for any thread count. Errors: at sdm_from_mesh. Cost: the band's distance work plus
// linear-time EDTs; memory 17 bytes per sample (output double, EDT float, triangle id, sign), on huge pages.
#pragma once
#include <string>

#include "lib/core/progress.h"
#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"

namespace isotet {

struct SdmFromMeshOptions {
  double voxel_size = 0.0;  ///< h, world units; 0 = from `resolution`
  int resolution = 128;     ///< cells along the longest bounding-box axis, when voxel_size is 0
  int padding = 16;         ///< voxels added beyond the bounding box on each side (≥ band + 2 keeps the band inside)
                            ///< Why 16: docs/decisions.md#sdm-padding.
  double band = 4.0;        ///< voxels, >= 1: distances are exact within band·h of the surface
  bool exact = false;       ///< exact distances everywhere (slower: one BVH query per sample)
  /// How step 1 finds the band: Auto picks the cheaper of the two for the mesh (same distances).
  enum class Band { Auto, Search, Scatter } band_method = Band::Auto;
  std::string name = "mesh";  ///< prefix of error messages (the input file name)
  ProgressFn progress;      ///< stages "bvh", "distance band", "distance propagate", "sign", "sign near surface"
};

/// SDM of `mesh` (vertices: world units; triangles counter-clockwise from outside). Degenerate,
/// duplicate and unreferenced elements are tolerated.
/// Throws InputError (no vertices, no triangles, an index out of range, a NaN/inf vertex, a mesh with
/// zero extent and no voxel size, bad options) and ResourceError (grid larger than the memory limit,
/// checked before allocating, with the size it would need).
Sdm sdm_from_mesh(const TriMesh& mesh, const SdmFromMeshOptions& options = {});

}  // namespace isotet
