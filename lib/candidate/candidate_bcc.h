// candidate_bcc: the graded BCC candidate mesh of an SDM (Molino, Bridson, Teran, Fedkiw,
// "A crystalline, red green strategy for meshing highly deformable objects with tetrahedra",
// IMR 2003; METHOD.md "Candidate mesh"). Compression (compress) then pulls its boundary onto Φ = 0.
//
// Method, as a list of steps:
//  1. BCC lattice of spacing h over the SDM's world bounding box (plus a margin of 5 cells): nodes
//     at the integer points and cube centres, on exact integer coordinates (bcc_lattice.h). Only
//     the coarse tets within 4h of the object are built (the rest could never be kept).
//  2. Red-green refinement (red_green_refine.h) with a boundary layer: a tet of level l is
//     red-refined when it comes within `boundary_layer` finest spacings of the surface and l is
//     below the local finest level l*. "Comes within m" is decided with the distance bound
//     |Φ(x) − Φ(v)| ≤ |x − v|: the tet is certainly farther than m from Φ = 0 when some vertex v
//     has |Φ(v)| ≥ m + reach(v) (reach = farthest other vertex), and refined otherwise. The local
//     finest level l* is `levels` everywhere when `uniform` or curvature_threshold = 0 (the
//     default: every tet that touches the surface, and a layer around it, is at the finest level,
//     so green closure tets and coarse tets sit only in the interior or are dropped outside);
//     with curvature_threshold K > 0, l* is the smallest level ≥ layer_min_level with κ·h_l* ≤ K (at
//     most `levels`),
//     κ the largest principal curvature |H| + sqrt(H² − K_G) of the level set at the centroid
//     projected onto the surface (surface_curvatures below), and the layer width m is measured in
//     h_l*: locally uniform boundary layers whose level follows the curvature. With max_error E
//     > 0 instead (lib/candidate/sizing.h): l* is the coarsest level with h_l* ≤ min(sqrt(8E/κ),
//     T/k), the sagitta bound and k tets across a thin part or gap of width T. Green closure
//     makes the mesh conforming with neighbour levels within one.
//  3. Keep the tets that are inside (`keep` rule, default a vertex with Φ < 0: the candidate
//     boundary then lies at most one finest edge outside the surface; boundary_cleanup.h).
//  4. Clean-up (boundary_cleanup.h): grow the kept set until its boundary is a closed manifold,
//     no tet has four boundary vertices and no interior edge joins two boundary vertices. It runs
//     on the kept tets and the pool tets within 3 vertex rings of them (the full pool if that runs
//     out of tets to add), which gives the full pool's result except for a thin enclosed pocket
//     deeper than 3 rings (left open instead of filled).
//  5. Outside refinement (refine_outside_interior, on): the clean-up only adds tets, so where a
//     groove or gap of the object is narrower than the boundary tets it bridges it, and the
//     bridge's interior vertices lie outside the surface; compression then crushes the tets
//     around them. Each such vertex on tets coarser than `levels` asks the tets holding it for
//     one more level, and steps 2-4 run again (at most twice more). Only graded boundary layers
//     have such tets: the default uniform layer is already at `levels` and builds once. On the
//     graded dragon (levels 4, layer levels 3..4, K 2) this took the compressed MiDA from 3.0° to
//     25.5° and the boundary's genus back to that of the uniform layer. The later builds continue
//     the first (RedGreenRefinement refines only the tets holding the requests, and closes only
//     around them; the clean-up's passes after its first look only where they changed something),
//     so on that dragon the two extra builds cost 0.30-0.38 s each against 0.7-0.9 s for the first.
// Measured (tetmesh --tets N, so 2 levels and compress defaults; METHOD.md figures): torus (voxel
// 0.02, 68,848 tets) MiDA 28.9°, MaDA 112.7°; dragon (res3 at 256 cells, 499,656) 27.7° / 133.5°;
// brain (1 mm, 70,246) 33.5° / 114.2°.
// The curvature rule refines most of a scanned surface (the voxel-scale Hessian of its SDM is
// noisy) and puts green tets on the boundary at level changes, so it is off by default.
// Φ between samples is trilinear; beyond the grid it is max(Φ at the nearest grid point, 0) plus
// the distance to the grid box, so an object cut by the grid border is closed at that border.
//
// Inputs: sdm — a signed distance map, negative inside, world units (any grid directions).
// Output: a conforming, positively oriented TetMesh in world units (vertices #V×3, tets #T×4) with
//   cell_data "level" (refinement level, 0 = coarse), "green" (1 for a green closure tet, 0 for a
//   red lattice tet) and "green_pattern" (0 red; 1, 2, 3 = split edges of the green tet's parent).
// Deterministic: the same SDM and options give the same mesh for any thread count.
// Throws InputError (SDM with no negative sample, NaN/inf samples, bad options), ResourceError (a
// lattice or refinement that would not fit in memory: checked before allocating), NumericalError
// (clean-up impossible at the lattice's outer boundary — should not happen with the margin).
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
  /// level is the smallest l with κ_max·h_l ≤ this (dimensionless; κ_max the largest |principal curvature|)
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
  double boundary_layer = 2.0;  ///< refine tets within this many (local) finest spacings inside the surface, ≥ 0
  double outside_layer = 0.0;   ///< and within this many outside, ≥ 0 (0: the tets that may reach the surface, which
                                ///< already hold every star the clean-up adds on the dragon, brain, sphere, torus)
  CandidateKeep keep = CandidateKeep::VertexInside;  ///< step 3's rule
  /// Step 5: where the clean-up leaves an interior vertex outside the surface on tets coarser than
  /// `levels` (it added tets across a groove or gap narrower than them; compression would crush
  /// them), refine the tets holding that vertex one level more and build again (at most two more
  /// builds). Only graded boundary layers (curvature_threshold > 0) have such tets.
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
