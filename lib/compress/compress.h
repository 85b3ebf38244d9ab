// Compression (METHOD.md "Compression"; the paper's Eq. 1): move a candidate mesh's boundary
// onto Φ = 0 of a signed distance map while a covariance quality measure keeps every tet well shaped.
// Minimises F(x) = w Σ_{boundary s} (Φ(x_s) / h)² + γ Σ_T r(x_T) over all vertex positions x
// (+∞ if any tet inverts): Φ the SDM's cubic B-spline (lib/numerics/bspline.h), h the lattice
// spacing (options.spacing, or the median longest edge of the tets touching the boundary: Φ/h is
// dimensionless, so one γ works at every resolution), r = r_eig, r_log or r_tr (covariance_measures.h).
//  0. Inward phase (extra, not Eq. 1; interior_margin > 0): one solve of F (w = 1) plus the interior_margin penalty.
//  1. Continuation: `rounds` solves at w = 1, 10, 100, ...: quality leads, late rounds pin the boundary.
//  1b. Sliding (extra; slide, relax_power ≠ 1): one solve at slide_fidelity × the last w with
//     γ Σ r^relax_power, so the boundary slides along the surface to relieve the worst tets.
//  2. Projection: Newton steps x ← x − Φ ∇Φ/|∇Φ|² per boundary vertex, halved (in parallel; cancelled
//     after 14 halvings) while one of its tets would invert or lose more than 80% of its volume.
//  3. Relaxation: one solve of γ Σ r^relax_power, boundary fixed; steps 2-3 repeat (3 times at most)
//     while step 2 cut steps back. 4. Worst-tet smoothing (extra; worst_tet_smoothing.h).
// L-BFGS: our own (docs/decisions.md#compress-own-lbfgs), memory 8, Armijo, moves ≤ h/2 per trial step,
// started from a per-vertex metric (precondition); a solve ends after 5 iterations of relative decrease
// below `tolerance` or at its iteration limit; active_threshold > 0: only vertices of large gradient move.
// Input: candidate (#V×3 world units; #T×4 positively oriented, e.g. candidate-bcc); sdm (world
// units, negative inside) whose box holds every boundary vertex up to its longest edge there.
// Output: the same connectivity, labels and faces, vertices moved (cell/point fields dropped); the work
// runs in Z order (lib/core/spatial_order.h), so the result does not depend on the input's numbering.
// Throws InputError (an option outside its field's range, no tets, an inverted/degenerate tet, an
// SDM invalid or not covering the mesh), FormatError (mesh.validate), ResourceError (memory below),
// NumericalError (an inverted result: never expected, every accepted step is checked).
// Cost: O(#T) per evaluation (OpenMP, bit-identical for any thread count, no allocation); memory
// about 240 bytes per tet + 650 per vertex + 8 per SDM sample, checked against memory_limit_bytes().
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lib/numerics/covariance_measures.h"
#include "lib/core/progress.h"
#include "lib/core/tet_mesh.h"
#include "lib/core/volume.h"
#include "lib/compress/worst_tet_smoothing.h"

namespace isotet {

/// Per-boundary-vertex constraints (issue 17: sharp features), supplied by the caller (the pipeline
/// builds them from lib/features). A constrained vertex's fidelity term in F is w·|x − project(x)|²/h²
/// instead of w·(Φ/h)²; step 2 moves it to project(v, p) instead of onto Φ = 0 (same cut-backs, so
/// no tet inverts); step 4 leaves it where it is.
struct BoundaryConstraints {
  /// Called once, with the candidate: per vertex 0 (unconstrained: Φ = 0 as without constraints)
  /// or 1 (constrained: on its patch, curve or corner).
  std::function<std::vector<signed char>(const TetMesh& current)> classify;
  /// Where constrained vertex v at position p belongs (its corner, closest curve or patch point).
  std::function<Eigen::Vector3d(int v, const Eigen::Vector3d& p)> project;
  /// Optional: applied to an unconstrained vertex after its projection onto Φ = 0 (steps 2 and 4),
  /// e.g. clamping into the box that cuts a volume's object. Null: none.
  std::function<Eigen::Vector3d(const Eigen::Vector3d& p)> confine;
  /// False: only boundary vertices can be constrained (features). True (label interfaces,
  /// lib/compress/interface_constraints.h): classify may also mark interior vertices; they then get
  /// the fidelity term, the projection and the fixing of boundary vertices (steps 1-4) with their
  /// own project(); |x − project(x)| stands for their |Φ| in the figures.
  bool interior_vertices = false;
  /// Optional: the fidelity term's squared distance instead of |x − project(v, x)|²: a smooth
  /// residual r(v, x) (world units², e.g. Σ of squared level-set equations) whose exact gradient it
  /// writes, so that L-BFGS sees a consistent objective; null: |x − project(x)|².
  std::function<double(int v, const Eigen::Vector3d& p, Eigen::Vector3d& gradient)> residual;
  /// Optional: where step 4 (worst-tet smoothing) puts constrained vertex v, now at `from`, when it
  /// asks for `to`: writes the position into `to` and returns true, or false (it may not go there).
  /// Null: project(v, to) (along its curve, on its patch; a corner stays).
  std::function<bool(int v, const Eigen::Vector3d& from, Eigen::Vector3d& to)> slide;
};

struct CompressOptions {
  CovarianceMeasure measure = CovarianceMeasure::Eig;  ///< regulariser r (the paper's figures use eig)
  /// Weight of Σ r relative to Σ (Φ/h)², dimensionless, > 0 and finite.
  /// Why 0.5: docs/decisions.md#compress-gamma.
  double gamma = 0.5;
  double spacing = 0.0;       ///< h, world units, ≥ 0; 0 = median longest edge of the tets with a boundary face
  int rounds = 4;             ///< continuation rounds (fidelity weight ×10 per round), ≥ 1
  int max_iterations = 300;   ///< L-BFGS iterations per solve (each round, and the relaxation), ≥ 1
  /// Stop a solve when F drops by less than tolerance·F for 5 iterations; ≥ 0.
  /// Why 1e-4: docs/decisions.md#compress-tolerance.
  double tolerance = 1e-4;
  /// Step 0 (an extra phase, not Eq. 1): interior vertices are pushed this many h inside the
  /// surface, by a penalty interior_weight · Σ max(0, Φ/h + margin)² added to F; 0 = skip.
  /// Why off: docs/decisions.md#compress-interior-margin.
  double interior_margin = 0.0;
  double interior_weight = 10.0;  ///< weight of that penalty, dimensionless
  bool project_boundary = true;  ///< steps 2 and 3 above
  /// Steps 1b and 3 minimise γ Σ r^relax_power (> 1 weighs the worst tets more; 1 = Σ r).
  /// Why 4: docs/decisions.md#compress-relax-power.
  double relax_power = 4.0;
  /// Step 1b (extra): before projecting, one more solve at the last fidelity weight with γ Σ r^relax_power.
  bool slide = true;
  /// Step 1b's fidelity weight, as a multiple of the last round's (> 0): above 1 the boundary
  /// stays closer to the surface while it slides.
  /// Why 10: docs/decisions.md#compress-slide-fidelity.
  double slide_fidelity = 10.0;
  /// Iteration limit of step 1b, ≥ 0; 0 = max_iterations. Why 30: docs/decisions.md#compress-step-memory.
  int slide_iterations = 30;
  /// The same when `constraints` constrain a vertex (features, label interfaces: their vertices reach
  /// their curves and interfaces in this solve), ≥ 0; 0 = max_iterations.
  /// Why 100: docs/decisions.md#compress-step-memory.
  int constrained_slide_iterations = 100;
  /// Step 4 (extra): local smoothing of the worst tets by aspect ratio and dihedral angle
  /// (lib/compress/worst_tet_smoothing.h), boundary vertices sliding on Φ = 0; needs project_boundary.
  /// Why: docs/decisions.md#compress-worst-tet-smoothing.
  bool smooth_worst_tets = true;
  /// Joint rounds of step 4 at most (0: one vertex at a time only; worst_tet_smoothing.h).
  /// Why: docs/decisions.md#compress-joint-smoothing.
  int joint_rounds = 6;
  /// Step 4 moves constrained vertices too, along their curves, patches and interfaces
  /// (BoundaryConstraints::slide); false: they stay where steps 1-3 put them.
  /// Why: docs/decisions.md#smoothing-constrained-vertices.
  bool smooth_constrained = true;
  /// Feature constraints (null: none, the behaviour without features exactly).
  std::shared_ptr<const BoundaryConstraints> constraints;
  /// Active set (speed; not in the paper): each solve moves only the vertices whose |∂F/∂x_v|
  /// exceeds active_threshold × the largest, plus active_rings rings of tets around them, and
  /// re-chooses them from a whole evaluation until a pass gains nothing (the same stopping rule as a
  /// whole solve). In [0, 1); 0 = off (whole solves, the same bits as before). Off by default: at
  /// 0.01 the 474K-tet dragon took 18 % less CPU but lost 1.0° of MiDA (the sliding solve's passes
  /// use up its iteration cap). Measurements: docs/decisions.md#compress-active-set.
  double active_threshold = 0.0;
  int active_rings = 2;       ///< rings of tets added around the active vertices, ≥ 0
  /// Above this fraction of the vertices (in [0, 1]) an active set saves little: the solve goes on whole.
  double active_max_fraction = 0.5;
  /// L-BFGS' start H0 = τ M⁻¹ with a per-vertex metric M (the tets' curvature weights and the
  /// boundary's Gauss–Newton normal stiffness) instead of a scalar; whole solves only.
  /// Why: docs/decisions.md#compress-preconditioner.
  bool precondition = true;
  std::string mesh_name = "candidate mesh";  ///< names the mesh in error messages (e.g. its file)
  std::string sdm_name = "SDM";              ///< names the SDM in error messages
  ProgressFn progress;        ///< stage "compress", fraction of the solves done; null = silent
  LogFn log;                  ///< one line per L-BFGS iteration (phase, iteration, F, max/mean |Φ| in voxels), one
                              ///< per solve (CompressPhase figures, with MiDA/MaDA) and one per projection; null = silent
};

/// Figures of one L-BFGS solve (a continuation round, the sliding solve, a relaxation) at its end.
struct CompressPhase {
  std::string name;                 ///< "round 1/4 (w 1)", "sliding", "relaxation 1", ...
  int iterations = 0;               ///< accepted L-BFGS steps
  int evaluations = 0;              ///< objective+gradient evaluations (accepted and rejected trials)
  double seconds = 0;               ///< wall time of the solve
  int active_passes = 0;            ///< L-BFGS runs on an active set (0: whole solves only)
  double tet_evaluations = 0;       ///< tets evaluated in the solve / #T (= evaluations without an active set)
  double objective = 0;             ///< F at the end, with that solve's weights
  double max_abs_phi_voxels = 0;    ///< max |Φ| at boundary vertices / the SDM's smallest spacing
  double mean_abs_phi_voxels = 0;   ///< mean of the same
  double min_dihedral_deg = 0;      ///< MiDA at the end of the solve
  double max_dihedral_deg = 0;      ///< MaDA at the end of the solve
};

struct CompressResult {
  TetMesh mesh;                       ///< compressed mesh
  int iterations = 0;                 ///< L-BFGS iterations over all solves
  int evaluations = 0;                ///< objective+gradient evaluations over all solves
  double objective = 0;               ///< final F with w = 1: Σ (Φ/h)² + γ Σ r
  double quality_sum = 0;             ///< Σ_T r
  double spacing = 0;                 ///< h used, world units
  std::size_t boundary_vertices = 0;
  double max_abs_phi_voxels = 0;      ///< max |Φ| at boundary vertices / the SDM's smallest spacing
  double mean_abs_phi_voxels = 0;     ///< mean of the same
  double min_dihedral_deg = 0;        ///< MiDA of the result
  double max_dihedral_deg = 0;        ///< MaDA of the result
  std::size_t projection_limited = 0; ///< boundary vertices whose projection step was cut back
  std::size_t constrained_vertices = 0; ///< boundary vertices projected by options.constraints
  std::size_t constrained_limited = 0;  ///< of those, cut back in the last constrained projection
  std::vector<CompressPhase> phases;  ///< one entry per L-BFGS solve, in order
  WorstTetSmoothingResult smoothing;  ///< step 4 (all zero when it did not run)
};

CompressResult compress(const TetMesh& candidate, const Sdm& sdm, const CompressOptions& options = {});

/// The objective F of compress at a fidelity weight w (default 1), exposed for tests and
/// benchmarks. The constructor checks its inputs as compress does (same throws).
class CompressObjective {
 public:
  CompressObjective(const TetMesh& candidate, const Sdm& sdm, const CompressOptions& options = {});
  ~CompressObjective();
  /// F at positions x (3·#V: x, y, z of vertex 0, then vertex 1, ...), +∞ if a tet is inverted
  /// or flat; otherwise writes ∇F into `gradient` (sized 3·#V by the caller). Not thread-safe
  /// (it is parallel inside); no allocation.
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd& gradient);
  void set_fidelity_weight(double weight);
  /// Active set (increasing vertex indices; null = all): evaluate then returns F minus the terms of
  /// the tets with no corner in it and of the vertices outside it, and writes ∇F only at its vertices.
  void set_active(const std::vector<int>* vertices);
  double spacing() const;  ///< h, world units
  std::size_t boundary_vertices() const;
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace isotet
