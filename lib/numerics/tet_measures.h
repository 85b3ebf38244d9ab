// Per-tet shape measures: the six interior dihedral angles, aspect ratio and radius–edge ratio,
// exactly as METHOD.md ("Reported mesh metrics") defines them; quality-report aggregates them.
//
// Contract shared by every measure here:
// - Inputs are the four corners a, b, c, d of one tet, world units, in any order: every
//   measure is invariant under vertex permutation, rotation, translation, and (dihedral angles,
//   aspect ratio and radius–edge ratio are dimensionless) uniform scaling.
// - Inverted tets (six_signed_volume ≤ 0) are measured from |volume|: a mirrored tet has the
//   same angles and ratios as the original. Callers count inversions separately from
//   `six_signed_volume` (quality.h: QualityReport::n_inverted).
// - Degenerate tets (six_signed_volume exactly 0): aspect ratio and radius–edge ratio are +inf;
//   each dihedral angle is 0° or 180° (180° where the two face normals agree, 0° where they
//   oppose or a face has zero area), so the tet's min dihedral is 0° and, with at least three
//   non-degenerate faces, its max is 180°.
// Ideal values (regular tet): dihedral acos(1/3) = 70.5288°, AR sqrt(3/2) = 1.2247,
// RE sqrt(6)/4 = 0.6124. Larger AR and RE are worse; both are ≥ their regular-tet values.
#pragma once
#include <Eigen/Core>
#include <array>

namespace isotet {

struct TetMeasures {
  /// Interior dihedral angle at each edge, degrees in [0, 180], in the order of kTetEdges
  /// (lib/core/tet_mesh.h): edges 01, 02, 03, 12, 13, 23. Angle between the two faces meeting at
  /// the edge: θ = 180° − angle(n_i, n_j) for the faces' outward normals.
  std::array<double, 6> dihedral_deg{};
  double min_dihedral_deg = 0;  ///< min of dihedral_deg
  double max_dihedral_deg = 0;  ///< max of dihedral_deg
  /// Longest edge / shortest altitude; altitude_i = 3·|V| / area of the face opposite vertex i.
  double aspect_ratio = 0;
  /// Circumradius / shortest edge.
  double radius_edge = 0;
  /// det[b−a, c−a, d−a] = 6·signed volume, world units³; ≤ 0 means inverted or degenerate.
  double six_signed_volume = 0;
};

/// All measures of the tet (a, b, c, d). Never throws; NaN/inf corners give NaN/inf results.
/// min/max_dihedral_deg, aspect_ratio, radius_edge and six_signed_volume are tet_shape's values.
TetMeasures tet_measures(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                         const Eigen::Vector3d& d);

/// The measures a quality report aggregates, without the six individual angles (cheaper than
/// tet_measures: the extreme angles are located by their cosines and only those edges get the
/// atan2 evaluation). Bit-identical to min/max of TetMeasures::dihedral_deg (edges whose cosine
/// is within 1e-12 of the extreme are all evaluated, so slivers are not mis-selected).
struct TetShape {
  double min_dihedral_deg = 0, max_dihedral_deg = 0;  ///< degrees
  double aspect_ratio = 0, radius_edge = 0;
  double six_signed_volume = 0;  ///< det[b−a, c−a, d−a]
};
TetShape tet_shape(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                   const Eigen::Vector3d& d);

/// The six interior dihedral angles (radians, in the order of kTetEdges) of the tet p[0..3] and their
/// exact gradients: gradient[e][c] = ∂θ_e/∂p_c. For edge (a, b) with the other corners c, d and
/// h_x the part of x − a perpendicular to the edge: θ = angle(h_c, h_d); moving c along the unit
/// normal of face abc that points toward d turns θ down at rate 1/|h_c|, and ∂θ/∂a, ∂θ/∂b follow
/// from translation and rotation invariance with the weights s_x = (x − a)·(b − a)/|b − a|²:
/// ∂θ/∂a = −(1 − s_c)∂θ/∂c − (1 − s_d)∂θ/∂d, ∂θ/∂b = −s_c ∂θ/∂c − s_d ∂θ/∂d. Either orientation.
/// Precondition: a non-degenerate tet (six_signed_volume ≠ 0); otherwise the gradients are not finite.
void dihedral_angles_with_gradients(const Eigen::Vector3d p[4], double angle[6], Eigen::Vector3d gradient[6][4]);

/// Aspect ratio and radius–edge ratio of p[0..3] (tet_shape's values) with their gradients with
/// respect to the corners: AR = L·N/S (L the longest edge, N twice the largest face's area, S the
/// six-fold volume) and RE = R/l (R the circumradius, l the shortest edge; the circumcentre o
/// solves [b−a c−a d−a]ᵀ o = ½(|b−a|², ...), whose derivative gives ∂R) exactly. Each is a max/min
/// over edges or faces: the gradient is that of the extreme one (a one-sided derivative at ties).
/// Precondition: a positively oriented tet.
void ratios_with_gradients(const Eigen::Vector3d p[4], double& aspect_ratio, Eigen::Vector3d aspect_gradient[4],
                           double& radius_edge, Eigen::Vector3d radius_edge_gradient[4]);

}  // namespace isotet
