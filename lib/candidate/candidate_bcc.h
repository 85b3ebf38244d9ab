// candidate_bcc: the graded BCC candidate mesh of an SDM (Molino, Bridson, Teran, Fedkiw, "A
// crystalline, red green strategy for meshing highly deformable objects with tetrahedra", IMR 2003;
// METHOD.md "Candidate mesh"). Compression (compress) then pulls its boundary onto Φ = 0.
//  1. BCC lattice of spacing h over the SDM's world box plus 5 cells, on exact integer coordinates
//     (bcc_lattice.h); only the coarse tets within 4h of the object are built.
//  2. Red-green refinement (red_green_refine.h): a tet below the local finest level l* is refined
//     unless certainly farther than m = `boundary_layer` finest spacings from Φ = 0 (a vertex v with
//     |Φ(v)| ≥ m + reach(v), by |Φ(x) − Φ(v)| ≤ |x − v|). l* = `levels` when `uniform` or K =
//     curvature_threshold = 0 (default: green and coarse tets only inside); else the least level ≥
//     layer_min_level with κ·h_l* ≤ K (≤ `levels`), κ = max |principal curvature| at the centroid
//     projected onto Φ = 0 (surface_curvatures), m in h_l*; with max_error E > 0 (lib/candidate/
//     sizing.h) the coarsest l with h_l ≤ min(sqrt(8E/κ), T/k); with feature_levels f > 0 (uniform
//     layer) l* = levels − f, and `levels` for tets whose box, padded by one h_l*, holds a
//     feature point. Green closure: conforming, levels ±1.
//  3. Keep the tets inside (`keep`; default a vertex with Φ < 0: boundary ≤ one finest edge outside).
//  4. Clean-up (boundary_cleanup.h) on the kept tets and the pool within 3 vertex rings (the full pool
//     if that runs out): the full pool's result but for thin pockets deeper than 3 rings (left open).
//  5. Outside refinement (refine_outside_interior): an interior vertex left outside where the clean-up
//     bridged a groove narrower than the tets has its tets refined one level; steps 2-4 again (≤ 2×).
// Φ: trilinear; beyond the grid max(Φ at the nearest grid point, 0) + the distance to the box.
// Input: sdm (negative inside, world units, any grid directions). Output: a conforming, positively
// oriented TetMesh (#V×3, #T×4, world units), cell_data "level" (0 = coarse), "green" (1 green
// closure tet, 0 red), "green_pattern" (0 red; 1-3 split edges of the parent). Deterministic for any
// thread count. Throws InputError (no negative sample, NaN/inf samples, bad options), ResourceError
// (over the memory limit, checked before allocating), NumericalError (clean-up impossible at the
// lattice's outer boundary). Cost: grows with the refined pool; step-5 builds continue the first.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "lib/core/progress.h"
#include "lib/core/tet_mesh.h"
#include "lib/core/volume.h"

namespace isotet {

/// Which tets of the refined lattice form the candidate (before the clean-up).
enum class CandidateKeep {
  VertexInside,    ///< a vertex has Φ < 0 (boundary ≤ one edge outside the surface)
  CentroidInside,  ///< Φ < 0 at the centroid (trilinear Φ; boundary straddles the surface)
  PossiblyInside,  ///< a vertex inside, or the tet may cross Φ = 0 (keep_possibly_inside: up to ~2 edges out)
};

struct CandidateBccOptions {
  double spacing = 0.0;   ///< coarse lattice spacing h, world units; 0 = use `cells`
  int cells = 0;          ///< coarse cells along the longest axis of the SDM box when spacing is 0;
                          ///< both 0: h = 2^levels * 2 * smallest voxel spacing (finest tets ~2 voxels)
  int levels = 2;         ///< red refinement levels near the surface, 0..10
  /// 0: the boundary layer is at the finest level everywhere; > 0: a surface tet's local finest
  /// level is the smallest l with κ_max·h_l ≤ this (dimensionless; κ_max the largest |principal curvature|).
  /// Why 0: docs/decisions.md#candidate-curvature-off.
  double curvature_threshold = 0.0;
  /// > 0: the error-bounded rule of lib/candidate/sizing.h instead (world units): a surface tet's
  /// local finest level is the coarsest l ≥ layer_min_level with h_l ≤ min(sqrt(8E/κ_max), T/k)
  /// (sagitta κ_max·h²/8 ≤ E; T the part's thickness or the gap's width from the SDM's medial
  /// distance), at most `levels`. Without `spacing`/`cells`, h = h_f·2^levels with h_f the 1 %
  /// quantile of sqrt(8E/κ_max) over the SDM's samples within half a voxel of Φ = 0, not below
  /// half a voxel (thin parts refine locally, up to `levels`). Overrides curvature_threshold.
  double max_error = 0.0;
  double thickness_tets = 2.0;  ///< k of h ≤ T/k with max_error (> 0)
  bool uniform = false;   ///< boundary layer at `levels` everywhere (= curvature_threshold 0)
  int layer_min_level = 0;  ///< with curvature_threshold > 0: the boundary layer is never coarser than this level
  /// Refine tets within this many (local) finest spacings inside the surface, ≥ 0.
  /// Why 3: docs/decisions.md#candidate-boundary-layer.
  double boundary_layer = 3.0;
  double outside_layer = 0.0;   ///< and within this many outside, ≥ 0 (0: the tets that may reach the surface).
                                ///< Why 0: docs/decisions.md#candidate-outside-layer.
  /// > 0 (uniform boundary layer only: curvature_threshold 0, no max_error): the boundary layer is
  /// at level `levels − feature_levels`, and at `levels` only in the tets within one layer spacing
  /// of a `feature_points` point (issue 17: sharp features closer together than the layer's tets).
  int feature_levels = 0;
  std::vector<Eigen::Vector3d> feature_points;  ///< world units: points sampled on the feature curves
  CandidateKeep keep = CandidateKeep::VertexInside;  ///< step 3's rule
  /// Step 5: where the clean-up leaves an interior vertex outside the surface on tets coarser than
  /// `levels` (it added tets across a groove or gap narrower than them; compression would crush
  /// them), refine the tets holding that vertex one level more and build again (at most two more
  /// builds). Only graded boundary layers (curvature_threshold > 0) have such tets.
  /// Why: docs/decisions.md#candidate-outside-refinement.
  bool refine_outside_interior = true;
  std::string name = "SDM";  ///< the SDM's file name, to start error messages with
  ProgressFn progress;    ///< stages "lattice", "refine", "clean-up"
  LogFn log;              ///< one line per step with counts
};

struct CandidateBccResult {
  TetMesh mesh;                        ///< the candidate (see the header comment)
  double spacing = 0.0;                ///< coarse spacing h, world units
  double finest_spacing = 0.0;         ///< h / 2^levels
  int levels = 0;
  Eigen::Vector3d lattice_origin = Eigen::Vector3d::Zero();  ///< world position of integer point (0,0,0)
  double lattice_unit = 0.0;           ///< world length of one integer step, h / 2^(levels+1)
  std::size_t pool_tets = 0;           ///< tets of the refined lattice before selection
  std::size_t kept_by_rule = 0;        ///< tets kept by step 3
  std::size_t added_by_cleanup = 0;    ///< tets added by step 4
  int cleanup_rounds = 0;
  std::size_t refined_by_rule = 0, refined_by_closure = 0;  ///< red refinements of step 2
  int outside_refinement_builds = 0;   ///< extra builds of step 5
  std::size_t outside_interior_refined = 0;  ///< interior vertices outside the surface that step 5 refined around
  std::size_t outside_interior_left = 0;     ///< interior vertices outside the surface in the output (Φ > 0, trilinear)
  std::size_t red_tets = 0, green_tets = 0;  ///< in the output
  std::array<std::size_t, 4> green_by_pattern{0, 0, 0, 0};  ///< output green tets whose parent had 1, 2, 3 split edges
  std::vector<std::size_t> tets_per_level;  ///< output tets per level, #levels+1
  double error_spacing = 0.0;          ///< with max_error: h_f, the 1 % quantile of sqrt(8E/κ_max) (before the voxel floor)
  std::size_t boundary_vertices = 0;   ///< vertices on the candidate's boundary
  double boundary_phi_max = 0.0;       ///< max Φ at boundary vertices / finest_spacing (trilinear Φ)
  double boundary_phi_min = 0.0;       ///< min Φ at boundary vertices / finest_spacing
  double boundary_phi_mean = 0.0;      ///< mean |Φ| at boundary vertices / finest_spacing
  std::size_t green_boundary_tets = 0; ///< green tets with a vertex on the boundary
  std::size_t coarse_boundary_tets = 0;///< tets below the finest level with a vertex on the boundary
  double seconds_lattice = 0, seconds_refine = 0, seconds_select = 0, seconds_cleanup = 0,
         seconds_output = 0;           ///< wall clock of steps 1, 2, 3 (with Φ at the nodes), 4, output
};

/// Curvatures of the level set of a B-spline SDM through the point nearest `world` on Φ = 0
/// (one Newton step x − Φ∇Φ/|∇Φ|²), from the spline's gradient g and Hessian: the shape operator
/// restricted to the tangent plane, S = Tᵀ H T / |g| (T an orthonormal tangent basis), has the
/// principal curvatures as eigenvalues. Positive on a convex surface (negative inside), 1/world units.
struct SurfaceCurvatures {
  double mean = 0;       ///< H = (κ1 + κ2) / 2
  double gaussian = 0;   ///< K = κ1 κ2
  double max_abs = 0;    ///< max(|κ1|, |κ2|) = |H| + sqrt(H² − K)
};
class BsplineVolume;
SurfaceCurvatures surface_curvatures(const BsplineVolume& spline, const Eigen::Vector3d& world);

CandidateBccResult candidate_bcc(const Sdm& sdm, const CandidateBccOptions& options = {});

/// The finest spacing h_f candidate_bcc derives from options.max_error (> 0, else InputError): the
/// 1 % quantile of sqrt(8E/κ_max) over the SDM's samples within half a voxel of Φ = 0
/// (+inf when nothing bounds it), before the half-voxel floor. Cost: a B-spline prefilter and one
/// evaluation per sampled surface voxel (at most ~100,000).
double error_bound_spacing(const Sdm& sdm, const CandidateBccOptions& options);

}  // namespace isotet
