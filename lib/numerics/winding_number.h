// Generalised winding number of a triangle soup: the inside/outside test of sdm-from-mesh.
//
// w(p) = (1 / 4π) Σ_t Ω_t(p), Ω_t the signed solid angle of triangle t seen from p
// (van Oosterom & Strackee 1983), Jacobson, Kavan & Sorkine-Hornung 2013, "Robust inside-outside
// segmentation using generalized winding numbers". Inside is w > 0.5.
// - Watertight, consistently oriented (counter-clockwise from outside) surface: w is exactly 1
//   inside and 0 outside (an integer count for nested or self-overlapping parts), so the sign is exact.
// - Open surfaces (holes): w is smooth across a hole and passes 0.5 on a "soap film" spanning it,
//   so small holes are closed as one would expect; a point right behind a large hole gets w near 0.5.
// - Back-to-back duplicate faces (zero-thickness sheets) cancel exactly; same-orientation duplicates
//   count twice (w ≈ 2 inside a doubled closed surface, still > 0.5); degenerate faces add 0.
// - Inverted (clockwise) input gives w ≈ -1 inside: everything reads as outside.
//
// FastWindingNumber evaluates w with the tree approximation of Barill, Dickson, Schmidt, Levin &
// Jacobson 2018, "Fast winding numbers for soups and clouds": every BVH node stores the first- and
// second-order moments of its area-weighted normals (dipole + quadrupole terms about its
// area-weighted centroid); a node whose bounding sphere (radius r) is farther than beta·r from p
// contributes its expansion, nearer nodes are opened down to exact solid angles at the leaves.
// With beta = 2 the error stays far below the 0.5 that would flip a watertight sign
// (figures: docs/decisions.md#numerics-winding-beta). Cost: O(nodes) to build, about O(log n) a query.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "lib/numerics/bvh.h"
#include "lib/core/tri_mesh.h"

namespace isotet {

/// Signed solid angle of triangle (a, b, c) seen from p, in [-2π, 2π]; positive when p sees the
/// counter-clockwise side (p behind the face, relative to its normal (b-a)×(c-a)).
double triangle_solid_angle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Eigen::Vector3d& c);

/// Exact w(p) by summing all triangles: O(number of triangles). For tests and small meshes.
double winding_number_exact(const TriMesh& mesh, const Eigen::Vector3d& p);

class FastWindingNumber {
 public:
  /// Precomputes the node moments over `bvh` (which must outlive this object). O(nodes).
  explicit FastWindingNumber(const TriangleBvh& bvh, double beta = 2.0);
  /// Approximate w(p). Thread-safe.
  double operator()(const Eigen::Vector3d& p) const;

 private:
  struct Moments {
    Eigen::Vector3d centre;   // area-weighted centroid of the node's triangles
    Eigen::Vector3d normal;   // Σ area·n (area vector)
    Eigen::Matrix3d second;   // Σ area · n ⊗ (centroid_t − centre)
    double area = 0;          // Σ area
    double radius = 0;        // bounds |x − centre| over the node's triangles
  };
  const TriangleBvh& bvh_;
  double beta_;
  std::vector<Moments> moments_;
};

}  // namespace isotet
