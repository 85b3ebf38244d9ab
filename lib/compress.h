// Compression (METHOD.md "Compression"; the paper's Eq. 1): move a candidate mesh's boundary
// onto the zero level set of a signed distance map while a covariance quality measure keeps
// every tet well shaped.
//
// Method. Minimise over all vertex positions x
//     F(x) = w Σ_{boundary s} (Φ(x_s) / h)² + γ Σ_T r(x_T),      F = +∞ if any tet inverts,
// where Φ is the cubic B-spline of the SDM (lib/bspline.h), h the candidate's lattice spacing
// (options.spacing, or the median longest edge of the tets touching the boundary: the BCC
// spacing at the surface; Φ/h is dimensionless, so one γ works at every resolution) and r one of r_eig, r_log, r_tr
// (lib/covariance_measures.h). Interior vertices feel only r; boundary vertices feel both.
//  0. Inward phase (extra, not Eq. 1; interior_margin > 0): one L-BFGS solve of F (w = 1) plus
//     interior_weight · Σ_{interior v} max(0, Φ(x_v)/h + interior_margin)², so candidate interior
//     vertices lying outside or just inside the surface move inward before the boundary comes.
//  1. Continuation: `rounds` L-BFGS solves with the fidelity weight w = 1, 10, 100, ... (each
//     starting from the previous result): early rounds let quality lead the boundary in, late
//     rounds pin it to the surface.
//  1b. Sliding (extra, not Eq. 1; slide and relax_power ≠ 1): one more solve at slide_fidelity
//     times the last weight with γ Σ r^relax_power, which weighs the worst tets more and lets the
//     boundary slide along the surface to relieve them.
//  2. Projection: each boundary vertex takes Newton steps x ← x − Φ ∇Φ/|∇Φ|² onto Φ = 0; a
//     vertex's step is halved (all vertices in parallel, deterministically; after 14 halvings it
//     is cancelled) while one of its tets would invert or lose more than 80% of its volume.
//  3. Relaxation: one L-BFGS solve of γ Σ r^relax_power (extra: Eq. 1's Σ r when 1) with the boundary vertices fixed, improving the
//     interior around the projected boundary. If step 2 had to cut steps back, steps 2–3 are
//     repeated (3 times at most), since the relaxation may have made room.
//  4. Worst-tet smoothing (extra, not Eq. 1; smooth_worst_tets): Σ r and the reported aspect
//     ratio rank tets differently, so after step 3 the tets of largest AR are often not those of
//     largest r; a monotone local search on AR and the dihedral angles themselves moves the
//     vertices of the worst tets, boundary vertices sliding on Φ = 0 (lib/worst_tet_smoothing.h).
// L-BFGS is our own (two-loop recursion, memory 8) with an Armijo backtracking line search:
// LBFGS++'s backtracking search does back off on +∞, but it offers no per-iteration hook
// (progress: iteration, F, max |Φ|, MiDA), throws when the search fails while leaving x at the
// last rejected trial point, and has no step cap. Ours caps every trial step so no vertex moves
// more than h/2, halves on +∞ (inversion) or insufficient decrease, and keeps the last accepted
// point. Convergence: relative decrease of F below `tolerance` over 5 consecutive iterations,
// or `max_iterations` per solve.
// Evaluation: OpenMP over tets into per-tet value/gradient buffers, then a per-vertex gather in
// a fixed incidence order, and block sums in block order: bit-identical results for any thread
// count, no allocation per evaluation.
//
// Inputs: candidate (#V vertices, world units; #T positively oriented tets, e.g. candidate-bcc);
// sdm (world units, negative inside) whose grid box contains every boundary vertex, up to the
// longest edge at that vertex (beyond the box Φ is extrapolated: value at the box + distance).
// Output: the same connectivity, labels and face list with moved vertices (cell/point fields
// are dropped: they no longer describe the mesh).
// Throws InputError: gamma ≤ 0 or not finite, rounds < 1, max_iterations < 1, tolerance < 0,
// spacing < 0, a mesh with no tets or an inverted/degenerate tet, an SDM that fails validation
// or does not cover the mesh (a boundary vertex farther outside the grid box than its longest
// edge); FormatError from mesh.validate (bad indices, NaN coordinates);
// ResourceError if the working memory (about 200 bytes per tet + 550 per vertex + 8 per SDM
// sample) exceeds memory_limit_bytes(). NumericalError if the result has an inverted tet (never
// expected: every accepted step and every projection is checked).
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "lib/covariance_measures.h"
#include "lib/progress.h"
#include "lib/tet_mesh.h"
#include "lib/volume.h"
#include "lib/worst_tet_smoothing.h"

namespace isotet {

struct CompressOptions {
  CovarianceMeasure measure = CovarianceMeasure::Eig;  ///< regulariser r (the paper's figures use eig)
  /// Weight of Σ r relative to Σ (Φ/h)², dimensionless, > 0. Tuned on BCC spheres and tori
  /// (tests/lib/compress_test.cpp, bench_compress): thanks to the continuation the final MiDA
  /// moves by < 1° for γ in 0.1..10 on the test shapes; γ = 10 was 4° worse on a coarse
  /// candidate-bcc torus. 0.5 (was 1): on the dragon at 538,542 tets (h 0.0085161) r_eig ended at
  /// MiDA 11.4° with γ 1 — an interior vertex held outside a groove narrower than the finest
  /// tets — and at 24.3° with γ 0.5 (24.3° with 0.25); the other paper cases within ±0.8°
  /// (dragon 500K 27.3 → 27.5°, torus 58K 28.7 → 28.0°, brain 79K 33.5 → 33.3°; MaAR 3.02 → 2.99,
  /// 3.34 → 3.16), r_log dragon 538K 25.6 → 25.4°, 500K 24.0 → 25.2°.
  double gamma = 0.5;
  double spacing = 0.0;       ///< h, world units; 0 = median longest edge of the tets with a boundary face
  int rounds = 4;             ///< continuation rounds (fidelity weight ×10 per round), ≥ 1
  int max_iterations = 300;   ///< L-BFGS iterations per solve (each round, and the relaxation)
  /// Stop a solve when F drops by less than tolerance·F for 5 iterations. 1e-4 (was 1e-5): MiDA
  /// within 0.05° on candidate-bcc spheres and tori at 0.55–0.75× the evaluations; on a 587K-tet
  /// dragon 1e-5 ran every round into max_iterations (F still falling by 3e-5 per iteration).
  double tolerance = 1e-4;
  /// Step 0 (an extra phase, not Eq. 1): interior vertices are pushed this many h inside the
  /// surface, by a penalty interior_weight · Σ max(0, Φ/h + margin)² added to F; 0 = skip
  /// (default: 0.5 changed MiDA by < 0.1° on candidate-bcc tori, at 30% more time).
  double interior_margin = 0.0;
  double interior_weight = 10.0;  ///< weight of that penalty, dimensionless
  bool project_boundary = true;  ///< steps 2 and 3 above
  /// Steps 1b and 3 minimise γ Σ r^relax_power (> 1 weighs the worst tets more; 1 = Σ r). On
  /// candidate-bcc tori MiDA 20.1° (1) → 21.9° (2), 23.3° (4), 24.5° (8) in step 3 alone; with step
  /// 1b at 4: 26.1°; sphere 21.9° → 31.9°.
  double relax_power = 4.0;
  /// Step 1b (extra): before projecting, one more solve at the last fidelity weight with γ Σ r^relax_power.
  bool slide = true;
  /// Step 1b's fidelity weight, as a multiple of the last round's (> 0): above 1 the boundary
  /// stays closer to the surface while it slides.
  /// Measured (candidate-bcc, tolerance 1e-4): 1 → 10 took the max |Φ| before projection from
  /// 0.11/0.14/1.75 to 0.013/0.022/0.73 voxel (sphere/torus/brain), final MiDA 32.65/26.51/2.18° →
  /// 32.67/27.09/6.11°.
  double slide_fidelity = 10.0;
  int slide_iterations = 0;   ///< iteration limit of step 1b; 0 = max_iterations
  /// Step 4 (extra): local smoothing of the worst tets by aspect ratio and dihedral angle
  /// (lib/worst_tet_smoothing.h), boundary vertices sliding on Φ = 0; needs project_boundary.
  bool smooth_worst_tets = true;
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
  double spacing() const;  ///< h, world units
  std::size_t boundary_vertices() const;
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace isotet
