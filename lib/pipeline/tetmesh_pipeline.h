// tetmesh: the whole isotet chain in one call: input → SDM → graded BCC candidate → compression,
// with the quality report of the result.
//  1. SDM: sdm_from_mesh for a surface (`voxel_size`, else `resolution` cells on the longest axis),
//     sdm_from_mask for a mask / label / scalar volume (`label` / `threshold`; volume_is_mask tells
//     it from an SDM, which is used as given).
//  2. Candidate (lib/candidate/candidate_bcc.h): with `max_error` (or `max_error_voxels`) its
//     error-bounded layer, one build. With `target_tets` N: up to `size_trials` builds until within
//     ±`size_tolerance` of N (the closest kept), rescaling by (T/N)^(1/e) with e from a log-log secant:
//     by default the coarse spacing h of a uniform boundary layer (first guess #tets ≈ 12·V/h_f³ from
//     the inside volume V, e = 2.5 first: docs/decisions.md#pipeline-size-exponent); with
//     `error_sizing` the error bound E (first guess from the same h via error_bound_spacing, e = 1.25).
//     A label volume's trials are counted after the interface clean-up (its edge splits add tets).
//  3. Compression (lib/compress/compress.h) with `measure`; an object meeting the grid border gets
//     the SDM grown to cover the candidate (+3 samples, candidate_bcc's extension): TetmeshResult::sdm.
//  4. Quality (lib/report/quality.h): |Φ| at boundary vertices and (`fidelity`) lib/report/fidelity.h
//     against the input surface, or the SDM's zero level for a mask / SDM (reference volume: the voxels).
//  Features (`features`; meshed onto only with `keep_features`): curves and corners of the surface or
//  of the SDM's box cut (lib/features/); compress then keeps them and the patches exactly (closed
//  manifold surfaces and cut volumes). Without keep_features the mesh is the one without features.
// Inputs: world units; the mesh overlays the input. Output: TetMesh (#V×3, #T×4, positively oriented),
// the SDM used, counts and timings per stage. Throws what the stages throw (InputError, ResourceError,
// NumericalError, FormatError) prefixed by `name`; InputError for bad options (negative target,
// size_trials < 1, ...). Cost: the stages' own, the candidate built up to `size_trials` times.
#pragma once
#include <cstddef>
#include <optional>
#include <string>

#include "lib/candidate/candidate_bcc.h"
#include "lib/candidate/region_labels.h"
#include "lib/compress/compress.h"
#include "lib/features/feature_curves.h"
#include "lib/numerics/covariance_measures.h"
#include "lib/core/progress.h"
#include "lib/report/quality.h"
#include "lib/core/tet_mesh.h"
#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"
#include "lib/sdm/sdm_from_labels.h"

namespace isotet {

struct TetmeshOptions {
  std::size_t target_tets = 0;      ///< about this many tets in the result; 0 = candidate_bcc's default size
  int size_trials = 6;              ///< candidate builds at most when target_tets is set, ≥ 1
  double size_tolerance = 0.05;     ///< accept a trial within this relative distance of target_tets
  double spacing = 0.0;             ///< coarse lattice spacing h, world units (ignored with target_tets); 0 = default
  int levels = 2;                   ///< red refinement levels near the surface (candidate_bcc)
  double curvature_threshold = 0.0; ///< candidate_bcc's curvature rule (0: boundary layer at the finest level)
  double max_error = 0.0;           ///< > 0: candidate_bcc's error-bounded layer (world units; sets the spacing)
  double max_error_voxels = 0.0;    ///< > 0: the same in SDM voxels (the smallest spacing); not with max_error
  /// With target_tets: search the error bound E (true) or a uniform boundary layer's spacing (false).
  /// Off by default: on the dragon at 50K its candidate builds took 6.96 s against 0.49 s, for MiDA
  /// 22.5° against 20.1° (docs/decisions.md#pipeline-error-sizing-off).
  bool error_sizing = false;
  // Surface input:
  double voxel_size = 0.0;          ///< SDM voxel, world units; 0 = from `resolution`
  int resolution = 0;               ///< SDM cells along the longest axis; 0 = 128, or from target_tets
  // Volume input:
  std::optional<double> label;      ///< mask: object = voxels equal to this value
  std::optional<double> threshold;  ///< mask: object = voxels ≥ this value (CT: -500 for the body)
  bool largest_component = false;   ///< mask: only the largest 6-connected component (sdm_from_mask)
  /// Label volume (tetmesh_from_labels): which labels become regions, merges, the background.
  LabelSelection regions;
  // Compression:
  CovarianceMeasure measure = CovarianceMeasure::Eig;  ///< regulariser (eig, log, tr)
  double gamma = 0.5;               ///< weight of Σ r, dimensionless, > 0 (CompressOptions::gamma)
  bool quality = true;              ///< compute the quality report at the end
  bool fidelity = true;             ///< with it, the distances to the input surface / zero level
  bool features = true;             ///< detect feature curves and corners (TetmeshResult::features)
  /// Mesh onto them: corners, curves and patches kept exactly (BoundaryConstraints); boundary faces
  /// the constraints would flatten release a vertex. Off by default: the screwdriver (features
  /// smaller than the tets) and the CT body (rims meeting the box at small angles) stay under 25°
  /// (MiDA 14.5°, 10.9°; docs/decisions.md#pipeline-sharp-off).
  bool keep_features = false;
  /// With keep_features, surface input, the uniform layer: refine the candidate's boundary layer this
  /// many levels more around the feature curves and corners (CandidateBccOptions::feature_levels).
  /// 0 by default: it halves the crease error but costs MiDA (docs/decisions.md#features-finer-near-curves).
  int feature_levels = 0;
  FeatureCurveOptions feature_options;  ///< feature and corner angles (its name is set from `name`)
  std::string name = "input";       ///< the input's file name, starting error messages
  ProgressFn progress;              ///< every stage's progress, stage names prefixed "sdm: ", "candidate: ", ...
  LogFn log;                        ///< one line per stage (sizes, timings); null = silent
};

struct TetmeshResult {
  TetMesh mesh;                     ///< the compressed mesh
  Sdm sdm;                          ///< the SDM used (world units, negative inside)
  std::string input_kind;           ///< "surface", "mask" or "sdm"
  double spacing = 0.0;             ///< coarse lattice spacing h used, world units
  double max_error = 0.0;           ///< the error bound E used (world units; 0 without the error-bounded layer)
  std::size_t candidate_tets = 0;   ///< tets of the chosen candidate (label volume: after its interface clean-up)
  int candidate_trials = 0;         ///< candidate builds (1 without target_tets)
  CompressResult compress;          ///< compression statistics (its mesh moved into `mesh`)
  QualityReport quality;            ///< when options.quality
  FeatureCurves features;           ///< when options.features (empty when the input has none)
  RegionLabelsResult regions;       ///< tetmesh_from_labels: the regions of the candidate (labels, tets, clean-up)
  std::vector<std::size_t> region_voxels;  ///< tetmesh_from_labels: voxels per label, in regions.labels' order
  double sdm_seconds = 0, candidate_seconds = 0, compress_seconds = 0, quality_seconds = 0, features_seconds = 0;  ///< wall clock
};

/// True if a volume is to be read as a mask (→ sdm_from_mask) rather than an SDM: an integer
/// sample type, or a label / threshold given in the options.
bool volume_is_mask(const Volume& volume, const TetmeshOptions& options);

/// Steps 2-4 from an SDM (step 1 done by the caller or by the two functions below).
TetmeshResult tetmesh_from_sdm(Sdm sdm, const TetmeshOptions& options = {});
/// Steps 1-4 from a surface (world units, counter-clockwise from outside).
TetmeshResult tetmesh_from_surface(const TriMesh& surface, const TetmeshOptions& options = {});
/// Steps 1-4 from a volume: a mask when volume_is_mask, else an SDM.
TetmeshResult tetmesh_from_volume(const Volume& volume, const TetmeshOptions& options = {});

/// A label volume into one conforming mesh of its regions (issue 18): step 1 is sdm_from_labels
/// (options.regions; per label on its box + 4 voxels) and sdm_from_mask of the union of the selected
/// labels; step 2's candidate covers the union, built on max(Φ_union, −(Φ_second − Φ_first)/2) so
/// that its boundary layer follows the interfaces too (docs/decisions.md#labels-interface-refinement),
/// and assign_region_labels gives each tet its label (lib/candidate/region_labels.h; it splits edges,
/// so the candidate grows); step 3 compresses with interface_constraints
/// (lib/compress/interface_constraints.h): the outer boundary onto the union's Φ = 0, interfaces
/// pulled towards Φ_a = Φ_b, junctions towards their curves and points (held there, not snapped).
/// Output: mesh.tet_labels = the labels. The sizing search counts the candidate before the splits. A label
/// left without a tet (thinner than the tets) is listed in result.regions.empty_labels.
/// Features are not detected (options.features, keep_features ignored). Throws what sdm_from_labels
/// throws (an absent label: InputError naming it) and the other steps' errors.
TetmeshResult tetmesh_from_labels(const Volume& labels, const TetmeshOptions& options = {});

}  // namespace isotet
