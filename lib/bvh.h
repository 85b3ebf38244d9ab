// Bounding volume hierarchy over triangles: closest point queries for signed distance maps
// (sdm-from-mesh) and surface fidelity (quality-report --ref-surface, Hausdorff distance).
//
// Method: binary tree over triangle centroids, built top-down with a binned surface area
// heuristic (16 bins along the widest centroid axis; median split when SAH finds no split or
// below depth 48, so the depth stays bounded), leaves of at most 4 triangles. The build is
// iterative (explicit work lists), O(n log n): the top levels on one thread until there are ~64
// independent subtrees, which are then built in parallel (OpenMP) and appended in a fixed order,
// so the tree does not depend on the thread count. The query is a depth-first traversal with an
// explicit stack, nearer child first, pruning every box (and every triangle whose bounding sphere
// or supporting plane is) farther than the best hit so far.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "lib/tri_mesh.h"

namespace isotet {

/// Closest point on a triangle (Ericson, Real-Time Collision Detection §5.1.5). Degenerate
/// triangles (segments, points) are handled: their closest point on the segment/point is returned.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// Squared distance from p to the triangle (a, b, c); = (p - closest_point_on_triangle)².squaredNorm().
double squared_distance_to_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c);

class TriangleBvh {
 public:
  struct Hit {
    double squared_distance = 0;  ///< to the closest point
    Eigen::Vector3d point;        ///< closest point on the surface
    int triangle = -1;            ///< index into the mesh's triangles
  };
  /// Tree node: box of its triangles; a leaf (count > 0) holds triangles order()[first, first+count),
  /// an inner node (count == 0) has children first and first + 1.
  struct Node {
    Eigen::Vector3d lo, hi;
    int first = 0, count = 0;
  };
  /// Builds over `mesh` (kept by reference: it must outlive the BVH). Degenerate triangles are kept
  /// (they are segments or points and still have a closest point). Precondition: indices valid
  /// (TriMesh::validate). An empty mesh gives an empty tree whose queries return triangle -1.
  explicit TriangleBvh(const TriMesh& mesh);
  /// Closest surface point to p; `max_squared_distance` prunes the search (returns triangle -1 if
  /// nothing is closer). Thread-safe: queries can run in parallel. Ties go to the first triangle
  /// met in a fixed traversal order, so results are deterministic.
  Hit closest(const Eigen::Vector3d& p, double max_squared_distance = INFINITY) const;
  const TriMesh& mesh() const { return mesh_; }
  /// The tree, for algorithms that walk it (fast winding numbers). Root is nodes()[0].
  const std::vector<Node>& nodes() const { return nodes_; }
  /// Triangle indices in leaf order.
  const std::vector<int>& order() const { return order_; }
  /// Triangle corners in leaf order: slot i (of order()) has corners()[3i .. 3i+2].
  const std::vector<Eigen::Vector3d>& corners() const { return corners_; }
  /// Length of the longest root-to-leaf path (1 for a single leaf).
  int depth() const { return depth_; }

 private:
  void build();
  const TriMesh& mesh_;
  std::vector<Node> nodes_;
  std::vector<int> order_;
  std::vector<Eigen::Vector3d> centroids_;
  // Triangle corners in leaf order (a, b, c per slot), so leaf tests read contiguous memory.
  std::vector<Eigen::Vector3d> corners_;
  // Bounding sphere per slot (centre, radius): rejects most leaf triangles without the exact test.
  std::vector<Eigen::Vector4d> spheres_;
  // Plane per slot (unit normal, offset; zero for a degenerate triangle): |n·p + offset| bounds the
  // distance to the triangle from below, which rejects most of the triangles near the closest one.
  std::vector<Eigen::Vector4d> planes_;
  // Traversal copy of every inner node: both children's boxes (float, rounded outwards) and what
  // is needed to visit them, in one 64-byte line, so a step reads one line instead of two nodes.
  struct alignas(64) Inner {
    float lo[2][3], hi[2][3];
    int index[2];  // child node index (inner) or first slot (leaf)
    int count[2];  // 0: inner, else leaf triangle count
  };
  std::vector<Inner> inner_;
  int depth_ = 0;
};

}  // namespace isotet
