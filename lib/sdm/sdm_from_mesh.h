// Signed distance map of a triangle surface (scan, CAD export, tet boundary): sdm-from-mesh.
//
// Output: an Sdm (Float32) on an axis-aligned grid of cubic voxels covering the mesh's bounding
// box plus `padding` voxels on each side; sample (i, j, k) sits at origin + h·(i, j, k), so the
// SDM overlays the input mesh in world units. Φ < 0 inside (METHOD.md conventions).
//
// Method (the function body follows these steps). The band is the set of samples within band·h
// of the surface; step 1 finds it, exactly, in one of two ways (same distances: `band_method`,
// Auto picks the cheaper for the mesh from its triangle sizes and count):
//  1a. scatter_band (triangles not much smaller than a voxel): every triangle visits the samples
//     of its bounding box grown by band·h and keeps, per sample, the smallest exact distance
//     (bounding-sphere and plane tests skip a triangle that cannot beat the sample's best so far);
//     threads own slabs of k-planes (no BVH query, no candidate EDT).
//  1b. exact_band (many triangles per voxel): points spaced ≤ h on every triangle mark their
//     nearest grid sample (each surface point is within 1.45 h of a marked sample); an EDT
//     (Felzenszwalb & Huttenlocher 2012, separable, exact, linear time) of the marked samples
//     selects the candidates (within (band + 1.5) h of a marked sample), and each gets a BVH
//     closest-point query (lib/numerics/bvh.h) bounded by band·h, by the EDT bound and by the distances to
//     the closest triangles of the previous sample in its row and in the previous row.
//  Both give exact unsigned distances and closest-triangle ids for the band samples.
//  2. propagate (outside the band): a feature EDT over the band samples gives each other sample
//     its nearest band sample s; its distance is the exact distance to the nearest of the closest
//     triangles of s and of its 6 neighbours' nearest band samples.
//     That is an upper bound of the true distance (it is a distance to a real triangle) and, in
//     the tests, within 0.3 voxel of exact on coarse meshes with band 2 (the tests enforce one voxel).
//     With `exact`, a BVH query (1b without the band bound) runs for every sample instead.
//  3. sign: generalised winding number w (lib/numerics/winding_number.h, fast tree evaluation), inside
//     where w > 0.5; w is negated first when the mesh's signed volume is negative (a mesh
//     oriented clockwise seen from outside, as some exporters write, works too). Few evaluations:
//     a block of samples inside a ball around one of its samples that the surface provably does
//     not enter (distance lower bounds from steps 1-2) takes that sample's sign (octree of blocks
//     from 16³ down to 2³); a sample left over copies the sign of a 6-neighbour when the segment
//     between them provably misses the surface (the sum of their distance lower bounds exceeds h;
//     a few Jacobi passes); the rest is evaluated one by one.
//     Exact sign for a watertight, outward-oriented input (then w is 0 or 1 and every copy is
//     along a segment that does not cross the surface).
//     Open surfaces (holes): w is smooth across a hole and the sign follows the w = 0.5 "soap film"
//     spanning it, so small holes close naturally; within ~2 voxels of the mesh the neighbour copy
//     can carry a sign a voxel or two around a hole's rim instead. Back-to-back duplicate faces
//     (zero-thickness sheets) cancel; same-side duplicates and nested shells count more than once
//     (still inside). A few flipped faces only disturb the sign within about their own size.
// Deterministic: OpenMP loops write disjoint samples; results do not depend on the thread count.
// Memory: 17 bytes per sample (output double, EDT float, triangle id, sign), on huge pages where
// Linux allows (first touches of 4 KiB pages are costly on virtual machines).
#pragma once
#include <string>

#include "lib/core/progress.h"
#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"

namespace isotet {

struct SdmFromMeshOptions {
  double voxel_size = 0.0;  ///< h, world units; 0 = from `resolution`
  int resolution = 128;     ///< cells along the longest bounding-box axis, when voxel_size is 0
  int padding = 16;         ///< voxels added beyond the bounding box on each side (≥ band + 2 keeps the band inside;
                            ///< 16 = ample room for the candidate, whose boundary lies within ~1.3 finest edges outside)
  double band = 4.0;        ///< voxels, >= 1: distances are exact within band·h of the surface
  bool exact = false;       ///< exact distances everywhere (slower: one BVH query per sample)
  /// How step 3 finds the band: Auto picks the cheaper of the two for the mesh (same distances).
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
