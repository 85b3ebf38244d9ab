// Mesh quality report: the numbers every isotet stage is judged by (quality-report), exactly as
// METHOD.md "Reported mesh metrics" defines them.
// Per tet, tet_measures (lib/numerics/tet_measures.h) gives the six interior dihedral angles, the
// aspect ratio (longest edge / shortest altitude) and the radius–edge ratio (circumradius /
// shortest edge). The report aggregates them over all tets:
//   MiDA / MaDA = min / max of all six dihedral angles of all tets, degrees;
//   MaAR / AvAR = max / mean aspect ratio;  MaRE / AvRE = max / mean radius–edge ratio.
// Inverted tets (signed volume det[v1−v0, v2−v0, v3−v0] ≤ 0) are counted in n_inverted and
// measured from |volume| like any other (a mirrored tet has the same angles and ratios). A
// degenerate tet (volume exactly 0) has AR = RE = +inf, so MaAR, AvAR, MaRE, AvRE become +inf,
// and contributes dihedral angles of 0° and 180°.
// Also: a histogram of each tet's minimum dihedral angle, the boundary (faces used by one tet)
// and its topology, the enclosed volume (sum of signed tet volumes), and optionally surface
// fidelity against an SDM and the two-sided distances to a reference surface (lib/report/fidelity.h).
// Deterministic (OpenMP): fixed blocks of kQualityBlock tets, each reduced sequentially
// (Neumaier-compensated sums) and combined in block order; |Φ| and distances per sample in
// parallel, summed in sample order: bit-identical whatever the thread count.
// Inputs: mesh.vertices (#V, world units), mesh.tets (#T × 4 indices, positively oriented when
// valid). Precondition: mesh.validate() passes (formats::read_tet_mesh ensures it).
// Throws InputError if the mesh has no tets, if options.histogram_bins is not in 1..1800, if a
// given SDM fails Volume::validate() or the reference surface has no triangles; FormatError if the
// reference fails TriMesh::validate().
// Cost: O(#T) for the measures and the boundary; the Hausdorff distance adds a BVH (O(n log n))
// over each surface and one closest-point query per sample.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "lib/core/progress.h"
#include "lib/core/tet_mesh.h"
#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"
#include "lib/report/fidelity.h"

namespace isotet {

/// Tets per block of the deterministic parallel reduction.
constexpr std::size_t kQualityBlock = 4096;

struct QualityOptions {
  /// Histogram of per-tet minimum dihedral angle: this many equal bins over [0°, 180°]
  /// (18 → 10° bins).
  int histogram_bins = 18;
  /// Optional signed distance map (world units, negative inside): when set, |Φ| is evaluated at
  /// every boundary vertex through the cubic B-spline of the SDM (lib/numerics/bspline.h). Not owned.
  const Sdm* sdm = nullptr;
  /// Optional reference surface (world units): when set, the fidelity figures of
  /// lib/report/fidelity.h between the mesh boundary and it are measured. Not owned.
  const TriMesh* reference = nullptr;
  /// The reference's volume and voxel size for those figures (FidelityOptions; NaN = the volume the
  /// reference encloses; a mask's voxel volume and its SDM's voxel for a mask input).
  FidelityOptions reference_options;
  ProgressFn progress;  ///< stages "measures", "boundary", "fidelity", "hausdorff"; null = silent
};

/// |Φ| of the SDM at the boundary vertices (computed only when QualityOptions::sdm is set).
struct SdmFidelity {
  bool computed = false;
  std::size_t samples = 0;         ///< boundary vertices evaluated
  double max_abs_phi = 0;          ///< world units
  double mean_abs_phi = 0;         ///< world units
  double max_abs_phi_voxels = 0;   ///< max_abs_phi / the SDM grid's smallest spacing
  double mean_abs_phi_voxels = 0;  ///< mean_abs_phi / the SDM grid's smallest spacing
};

struct QualityReport {
  std::size_t n_vertices = 0;
  std::size_t n_tets = 0;
  std::size_t n_inverted = 0;  ///< tets with signed volume ≤ 0
  double MiDA = 0, MaDA = 0;   ///< degrees
  double MaAR = 0, AvAR = 0;
  double MaRE = 0, AvRE = 0;
  /// histogram_bins counts; bin k holds tets whose min dihedral lies in [k·w, (k+1)·w), w = 180° /
  /// histogram_bins, the last bin also holding 180°. An angle within 1e-9° below a bin edge is
  /// counted in the upper bin, so exact values such as 60° or 90° do not fall a bin low by rounding.
  std::vector<std::size_t> min_dihedral_histogram;
  double histogram_bin_deg = 10;  ///< w
  std::size_t boundary_triangles = 0;
  SurfaceTopology boundary;  ///< of boundary_faces(mesh)
  double volume = 0;         ///< mesh_volume(mesh): sum of signed tet volumes, world units³
  SdmFidelity fidelity;
  SurfaceFidelity distance;  ///< against QualityOptions::reference (lib/report/fidelity.h)
};

QualityReport compute_quality(const TetMesh& mesh, const QualityOptions& options = {});

/// Bin of a minimum dihedral angle (degrees) in a histogram of `bins` bins over [0°, 180°], with
/// the rule documented at QualityReport::min_dihedral_histogram.
int dihedral_histogram_bin(double angle_deg, int bins);

/// Per-tet fields for --annotate: appends (or replaces) cell_data "min_dihedral" (degrees),
/// "aspect_ratio", "radius_edge" (tet_measures) and "r_eig", "r_log" (lib/numerics/covariance_measures.h;
/// +inf for flat tets), each #T values.
void annotate_quality(TetMesh& mesh);

/// Human-readable report: one row per quantity, one column per report headed by its name
/// (a single report reads as a labelled list). Angles and ratios "%.4f", volume and distances
/// "%.6g", +inf as "inf", rows for fidelity / distances only when some report has them ("-" for
/// the others), then one row per histogram bin. Deterministic. Precondition: names.size() ==
/// reports.size() and all reports have the same histogram bins.
std::string format_quality_table(const std::vector<std::string>& names, const std::vector<QualityReport>& reports);

/// One JSON object on one line, no trailing newline. Keys: file, n_vertices, n_tets, n_inverted,
/// MiDA, MaDA, MaAR, AvAR, MaRE, AvRE, boundary_triangles, boundary_closed_manifold, euler,
/// components, boundary_edges, nonmanifold_edges, nonmanifold_vertices, volume,
/// histogram_bin_deg, min_dihedral_histogram (array of counts); with an SDM also phi_max,
/// phi_mean, phi_max_voxels, phi_mean_voxels; with a reference also hausdorff,
/// hausdorff_mesh_to_ref, hausdorff_ref_to_mesh, mean_distance (the mean of the two means),
/// mean_distance_mesh_to_ref, mean_distance_ref_to_mesh, p999_mesh_to_ref, p999_ref_to_mesh,
/// reference_diagonal, the same six distances divided by it (keys ending _rel), reference_volume,
/// volume_error (relative), reference_components, reference_euler, topology_kept and, when set,
/// reference_voxel. Numbers are "%.17g" (round-trip exact); +inf is written as null.
std::string format_quality_json(const std::string& name, const QualityReport& report);

}  // namespace isotet
