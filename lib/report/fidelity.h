// Surface fidelity (METHOD.md "Fidelity"): how close a mesh boundary B is to a reference surface S.
// Each surface is sampled at 9 points per triangle, the centroids of its 3×3 subdivision
// (face_samples); each sample's distance is the exact point–triangle distance to the other
// surface (TriangleBvh, lib/numerics/bvh.h). Per direction: max, p99.9 and mean; Hausdorff = the
// larger max; all in world units and relative to S's bounding-box diagonal. Volume error: the
// mesh's volume against S's enclosed volume (divergence theorem) or a given reference volume (a
// mask's voxel volume). For a mask or an SDM the reference is the SDM's zero level
// (sdm_zero_level), with the voxel size reported beside.
// p99.9 is the nearest-rank quantile: the ⌈0.999·n⌉-th smallest of the n distances.
// Also the topology of both surfaces (components, Euler characteristic) and whether they agree.
// Deterministic: distances computed in parallel, reduced in sample order (compensated mean).
// Throws InputError if either surface has no triangles; FormatError if one fails TriMesh::validate.
// Cost: a BVH per surface (O(n log n)) and one closest-point query per sample (9 per triangle).
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <vector>

#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"

namespace isotet {

/// One direction of the sampled distance, world units.
struct OneSidedDistance {
  std::size_t samples = 0;
  double max = 0, p999 = 0, mean = 0;
  /// Where the largest distance is: the sample (on the measured surface; the first in sample
  /// order of equal ones) and its closest point on the other surface. Where a gap is bridged or a
  /// thin part cut off, these show the place, and `max` how far off it is.
  Eigen::Vector3d max_at = Eigen::Vector3d::Zero(), max_closest = Eigen::Vector3d::Zero();
};

struct FidelityOptions {
  /// Reference volume, world units³; NaN = the volume S encloses (Σ over its triangles of
  /// det[a, b, c]/6; meaningful for a closed, outward-oriented S).
  double reference_volume = NAN;
  /// Voxel size reported beside the figures (the SDM's for a mask reference), world units; 0 = none.
  double voxel_size = 0;
};

struct SurfaceFidelity {
  bool computed = false;
  OneSidedDistance mesh_to_reference;  ///< B's samples against S
  OneSidedDistance reference_to_mesh;  ///< S's samples against B
  double hausdorff = 0;                ///< max of the two maxima, world units
  double diagonal = 0;                 ///< S's bounding-box diagonal, world units (divides the *_rel figures)
  double mesh_volume = 0;              ///< the mesh's volume (as given by the caller), world units³
  double reference_volume = 0;         ///< FidelityOptions::reference_volume or S's enclosed volume
  double volume_error = 0;             ///< (mesh_volume − reference_volume) / |reference_volume|
  double voxel_size = 0;               ///< FidelityOptions::voxel_size
  /// Topology (core surface_topology): edge-connected components and Euler characteristic of S and
  /// of B; topology_kept when both agree (same components and genus). A mismatch means a gap or a
  /// thin part the mesh's spacing did not resolve (joined or cut).
  int reference_components = 0, reference_euler = 0, mesh_components = 0, mesh_euler = 0;
  bool topology_kept = false;
  double rel(double x) const { return diagonal > 0 ? x / diagonal : 0.0; }
};

/// 9 samples per triangle: the centroids of the 9 triangles of its 3×3 subdivision, triangle by
/// triangle in order. For corners a, b, c these are (u a + v b + w c)/9 with (u, v, w) in order
/// (7,1,1), (1,7,1), (1,1,7), (4,4,1), (4,1,4), (1,4,4) (the 6 upright ones), (5,2,2), (2,5,2),
/// (2,2,5) (the 3 inverted ones).
std::vector<Eigen::Vector3d> face_samples(const TriMesh& surface);

/// Nearest-rank quantile q ∈ (0, 1] of `values` (reordered in place); 0 for no values.
double nearest_rank_quantile(std::vector<double>& values, double q);

/// Volume enclosed by a closed, outward-oriented surface (signed).
double enclosed_volume(const TriMesh& surface);

/// The two-sided figures between the mesh boundary `boundary` (its volume `mesh_volume`) and `reference`.
SurfaceFidelity surface_fidelity(const TriMesh& boundary, double mesh_volume, const TriMesh& reference,
                                 const FidelityOptions& options = {});

/// The zero level of an SDM as a closed surface: marching tetrahedra (lib/numerics/marching_cubes.h)
/// at the SDM's own resolution (crossings clamped 1e-6 of an edge from its ends). An object cut by
/// the grid's border (a border sample < 0) is closed by caps on the voxel box, half a spacing beyond
/// the border samples (the zero level of max(Φ, box distance) on the grid grown by one sample), so
/// it encloses the voxels there as a mask's reference volume counts them. Throws InputError for an
/// invalid SDM.
TriMesh sdm_zero_level(const Sdm& sdm);

}  // namespace isotet
