// Worst-tet smoothing: a local, monotone clean-up of the few tets that bound a mesh's MaAR and
// MiDA after compression (compress step 4; an extra, not in the paper).
// Why: the covariance measures (r_eig, r_log) and the reported aspect ratio rank tets differently,
// so after compress's relaxation no weighting of Σ r^p reaches the tets of largest AR; a per-vertex
// search on the reported measures does, and cannot oscillate (docs/decisions.md#compress-worst-tet-smoothing).
// Method (optimisation-based smoothing in the manner of Freitag & Ollivier-Gooch 1997, on the
// METHOD.md measures). A tet's badness is the largest of AR/MaAR, MiDA/min dihedral,
// (180° − MaDA)/(180° − max dihedral) and RE/MaRE, with MaAR, MiDA, MaDA, MaRE the mesh's values at
// the start of the sweep: 1 for a tet that holds one of the four bounds, below 1 for a better one.
// Each sweep takes the tets of badness above `worst_fraction`, worst first, and visits their
// movable vertices in that order. A visit minimises the largest badness over the vertex's star:
// the direction is minus the smallest-norm convex combination of the gradients (central
// differences) of the terms within 1% of that maximum, i.e. the steepest descent of the maximum;
// steps of 1/4, 1/8, ... of the star's shortest edge are tried and the first that lowers the star's
// maximum is kept. So MaAR, MiDA, MaDA and MaRE never get worse and no tet inverts. Sweeps stop
// when one moves no vertex or gains less than `min_gain` on every bound.
// Joint rounds (when the sweeps stall; docs/decisions.md#compress-joint-smoothing): one vertex at a
// time stops where no single move lowers its star's maximum although moving its neighbours with it
// would (a boundary tet whose apex cannot rise until the tets beside it make room). A round takes the
// `joint_max_tets` worst tets of badness above `joint_fraction`, splits their movable corners into
// clusters (vertices joined by a tet), and per
// cluster minimises a soft maximum (sharpness β) of every badness term of its tets by L-BFGS
// (LBFGS++) with exact gradients, all the cluster's vertices at once; the move is kept when the
// cluster's largest badness drops (the same judge as a sweep: no bound worse, no tet inverted).
// Rounds alternate with sweeps until a round keeps no move or gains less than `min_gain`.
// Movable vertices: interior ones; boundary vertices slide only when `project_to_surface` is
// given (searched in the tangent plane of `surface_normal`, each trial projected back onto the
// surface and dropped when the projection fails); constrained (`fixed`) ones only through
// `constrained_move` (curve vertices along their curve, patch and interface vertices on them;
// docs/decisions.md#smoothing-constrained-vertices).
// Input: mesh (#V×3 world units, positively oriented #T×4), boundary flags (#V). Output: the mesh's
// vertices moved in place, and the four bounds before and after. Throws nothing.
// Deterministic: sweeps run sequentially in a fixed order; a round's clusters share no tet and no
// moving vertex, so solving them in parallel gives what solving them in order would. Cost: each
// sweep and round measures every tet, O(#T); a sweep searches the stars of the worst tets' vertices,
// a round ≤ joint_iterations L-BFGS steps over ≤ joint_max_tets clusters' tets.
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <vector>

#include "lib/core/tet_mesh.h"

namespace isotet {

struct WorstTetSmoothingOptions {
  int sweeps = 30;                  ///< at most this many sweeps over the worst tets
  int moves_per_vertex = 8;         ///< accepted steps per vertex visit
  double min_gain = 2e-3;           ///< stop when a sweep improves none of MaAR, MiDA, MaDA, MaRE by this much (relative)
  double worst_fraction = 0.98;     ///< a tet is "worst" when its badness exceeds this (see above)
  /// Maps a moved boundary vertex back onto the surface (e.g. Newton steps on the SDM); returns
  /// false when it cannot. Null: boundary vertices stay where they are.
  std::function<bool(Eigen::Vector3d&)> project_to_surface;
  /// Unit surface normal near a boundary vertex: its moves are searched in the tangent plane
  /// (a normal move would be undone by the projection). Null: moves are searched in 3D.
  std::function<Eigen::Vector3d(const Eigen::Vector3d&)> surface_normal;
  /// Empty, or per vertex: true = a constrained vertex (on a feature, a cut face or a label
  /// interface): it moves only through `constrained_move`, and never without it.
  std::vector<bool> fixed;
  /// Where constrained vertex v, at `from`, lands when the smoothing asks for `to`: writes the
  /// position into `to` (its curve's or patch's point, or the point that keeps its offsets from its
  /// interfaces) and returns true, or returns false (it may not go there). Its moves are searched
  /// in 3D and its joint-round variables span the directions this map keeps (none at a corner:
  /// the vertex stays). Null: constrained vertices stay put.
  std::function<bool(int v, const Eigen::Vector3d& from, Eigen::Vector3d& to)> constrained_move;
  /// Joint rounds after the sweeps stall, at most (0: off; see the header).
  int joint_rounds = 6;
  double joint_fraction = 0.9;   ///< tets of badness above this seed a joint round's clusters
  int joint_max_tets = 100;      ///< at most this many seeds per round, worst first
  int joint_iterations = 40;     ///< L-BFGS iterations per cluster
  double joint_sharpness = 60;   ///< β of the soft maximum
};

struct WorstTetSmoothingResult {
  double max_aspect_ratio_before = 0, max_aspect_ratio_after = 0;
  double min_dihedral_before = 0, min_dihedral_after = 0;  ///< degrees
  double max_dihedral_before = 0, max_dihedral_after = 0;  ///< degrees
  double max_radius_edge_before = 0, max_radius_edge_after = 0;
  std::size_t moves = 0;   ///< accepted vertex steps
  int sweeps = 0;          ///< sweeps run
  int joint_rounds = 0;    ///< joint rounds run
  std::size_t joint_clusters = 0;   ///< clusters solved in them
  std::size_t joint_accepted = 0;   ///< clusters whose joint move was kept
  double seconds = 0;      ///< wall time
};

/// Moves vertices of `mesh` (positively oriented tets) to lower MaAR and raise MiDA, never making
/// MaAR, MiDA, MaDA, MaRE worse nor inverting a tet. `boundary[v]` true marks a boundary vertex.
WorstTetSmoothingResult smooth_worst_tets(TetMesh& mesh, const std::vector<bool>& boundary,
                                          const WorstTetSmoothingOptions& options = {});

}  // namespace isotet
