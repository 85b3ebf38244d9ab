// tetmesh: the whole isotet chain in one call (issue 7): input → SDM → graded BCC candidate →
// compression, with the quality report of the result.
//  1. SDM. A surface (TriMesh): sdm_from_mesh (lib/sdm/sdm_from_mesh.h) with `voxel_size`, or else
//     `resolution` cells along the longest axis. A mask / label / scalar volume: sdm_from_mask
//     (lib/sdm/sdm_from_mask.h) with `label` / `threshold`. An SDM: used as given. volume_is_mask
//     tells the last two apart (integer sample type, or a label/threshold given → mask).
//  2. Candidate: candidate_bcc (lib/candidate/candidate_bcc.h). With `max_error` (or
//     `max_error_voxels`): its error-bounded boundary layer, one build. With `target_tets` = N > 0
//     and `error_sizing`: the E whose graded mesh has about N tets — E₀ from the
//     uniform first guess of h below (E₀ = E₁·(h_f/h_f(E₁))², h_f(E) from error_bound_spacing),
//     then trials rescaling E by (T/N)^(1/e), e = 1.25 at first and then the log-log secant
//     (clamped 0.5..2.5), stopping within ±`size_tolerance` (5 %), the closest trial kept.
//     Otherwise (the default) with `target_tets` = N > 0 the coarse
//     spacing h is chosen to give about N tets: a first guess from the inside volume V of the SDM
//     (#tets ≈ 12·V/h_f³, h_f = h/2^levels the finest spacing: the candidate is at the finest level
//     in a layer under the whole surface, coarser only deeper inside), then up to `size_trials`
//     builds, each rescaling h by (T/N)^(1/e), e = 2.5 at first (docs/decisions.md#pipeline-size-exponent)
//     and then the slope of the last two trials in log-log (clamped to 1..3), stopping within
//     ±`size_tolerance`; the trial closest to N is kept. Without a target: `spacing` or
//     candidate_bcc's own default.
//  3. Compression: compress (lib/compress/compress.h) with `measure` against the SDM. When the object
//     meets the grid border (a CT body cut by the field of view) the candidate reaches beyond the
//     grid, so the SDM is grown to cover it (+3 samples) by candidate_bcc's extension max(Φ at the
//     nearest sample, 0) + distance to it, closing the object there. TetmeshResult::sdm is that SDM.
//  4. Quality: compute_quality (lib/report/quality.h) with |Φ| at the boundary vertices and
//     (`fidelity`) lib/report/fidelity.h's figures against the input surface, or for a mask / SDM
//     against the SDM's zero level (before padding; a mask's reference volume = its object voxels).
//  Features (`features`; used for meshing only with `keep_features`): the curves and corners of the
//  surface or of the SDM's box cut (lib/features/feature_curves.h); compress then keeps corners,
//  curves and patches exactly (lib/features/boundary_classification.h; closed manifold surfaces
//  and cut volumes only). Without keep_features the mesh is the one without features, exactly.
// Inputs: world units throughout; the mesh overlays the input. Output: TetMesh (#V×3, #T×4,
// positively oriented), the SDM used, the counts and timings of each stage.
// Throws whatever the stages throw (InputError, ResourceError, NumericalError, FormatError),
// with `name` (the input's file name) starting the messages; InputError for bad options here
// (negative target, size_trials < 1, ...). Cost: the stages' own, the candidate built up to
// `size_trials` times; the grown SDM is checked against the memory limit.
#pragma once
#include <cstddef>
#include <optional>
#include <string>

#include "lib/candidate/candidate_bcc.h"
#include "lib/compress/compress.h"
#include "lib/features/feature_curves.h"
#include "lib/numerics/covariance_measures.h"
#include "lib/core/progress.h"
#include "lib/report/quality.h"
#include "lib/core/tet_mesh.h"
#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"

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
  // Compression:
  CovarianceMeasure measure = CovarianceMeasure::Eig;  ///< regulariser (eig, log, tr)
  double gamma = 0.5;               ///< weight of Σ r, dimensionless, > 0 (CompressOptions::gamma)
  bool quality = true;              ///< compute the quality report at the end
  bool fidelity = true;             ///< with it, the distances to the input surface / zero level
  bool features = true;             ///< detect feature curves and corners (TetmeshResult::features)
  /// Mesh onto them: corners, curves and patches kept exactly (BoundaryConstraints). Off by default
  /// until the candidate splits tets across creases: on the screwdriver and the CT body it flattens
  /// the tets at small curves and spurious corners (MiDA 1.3°, 1.1°; docs/decisions.md#pipeline-sharp-off).
  bool keep_features = false;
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
  std::size_t candidate_tets = 0;   ///< tets of the chosen candidate
  int candidate_trials = 0;         ///< candidate builds (1 without target_tets)
  CompressResult compress;          ///< compression statistics (its mesh moved into `mesh`)
  QualityReport quality;            ///< when options.quality
  FeatureCurves features;           ///< when options.features (empty when the input has none)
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

}  // namespace isotet
