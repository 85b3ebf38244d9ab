// Bounding volume hierarchy over triangles: closest point queries for signed distance maps
// (sdm-from-mesh) and surface fidelity (quality-report --ref-surface, Hausdorff distance).
//
// Method: binary tree over triangle centroids, built top-down with a binned surface area
// heuristic (16 bins along the widest centroid axis; median split when SAH finds no split or
// below depth 48, so the depth stays bounded), leaves of at most 4 triangles, node boxes in float
// rounded outwards. The build is iterative (explicit work lists), O(n log n): the top levels on
// one thread until there are ~64 independent subtrees, which are then built in parallel (OpenMP)
// and appended in a fixed order, so the tree does not depend on the thread count. The query is a
// depth-first traversal with an explicit stack, nearer child first, over a four-wide copy of the
// tree (pairs of levels merged, four box tests at a time in float), pruning every box (and every
// triangle whose bounding sphere, supporting plane or bounding disc in that plane is) farther than
// the best hit so far. Blocks of nearby queries (grid samples) can share one walk: leaves_near
// lists the leaves a box of points can need, closest_among searches only those.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "lib/core/tri_mesh.h"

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

  /// Leaves gathered once for a small box of query points (a block of grid samples), so that
  /// each point's search scans a short list instead of walking the tree from the root: the boxes
  /// (float, four per chunk, padding = empty box) and the leaf slots.
  struct LeafList {
    std::vector<Eigen::Array4f> lo[3], hi[3];  // [axis][chunk]: four leaves per chunk
    std::vector<int> first, count;             // per leaf
    void clear();
    int size() const { return int(first.size()); }
  };
  /// Sets `leaves` to every leaf whose box is nearer than sqrt(max_squared_distance) to the box
  /// [lo, hi]: every leaf that closest() could reach for a point in [lo, hi] with that bound.
  void leaves_near(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double max_squared_distance,
                   LeafList& leaves) const;
  /// closest(p, max_squared_distance) searching only `leaves`: the same distance when p lies in
  /// the box the list was gathered for and the bound is at most the list's (ties go to the first
  /// triangle in list order).
  Hit closest_among(const Eigen::Vector3d& p, const LeafList& leaves, double max_squared_distance) const;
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
  // Triangle corners in leaf order (a, b, c per slot), so leaf tests read contiguous memory.
  std::vector<Eigen::Vector3d> corners_;
  // Bounding sphere per slot (centre, radius): rejects most leaf triangles without the exact test.
  std::vector<Eigen::Vector4d> spheres_;
  // Plane per slot (unit normal, offset; zero for a degenerate triangle): |n·p + offset| bounds the
  // distance to the triangle from below, which rejects most of the triangles near the closest one.
  std::vector<Eigen::Vector4d> planes_;
  // Traversal copy of the tree, four children per node (the binary tree with every other level
  // collapsed): the four boxes as float coordinate columns rounded outwards, so one node is two
  // 64-byte lines and its four box distances are one 4-wide float computation. Half the levels of
  // the binary tree, and a query reads half as many lines.
  struct alignas(64) Wide {
    Eigen::Array4f lo[3], hi[3];  // [axis][child]; unused children: lo = +inf, hi = -inf
    int index[4];              // child wide node (count 0) or first leaf slot
    int count[4];              // 0: inner, > 0: leaf triangle count, -1: unused
  };
  void build_wide();
  // Tests the triangles of leaf slots [first, first + count) against p, updating best.
  void test_leaf(const Eigen::Vector3d& p, int first, int count, Hit& best, double& best_distance) const;
  std::vector<Wide> wide_;  // empty when the whole tree is one leaf
  double extent_ = 0;       // largest |coordinate| of the root box: bounds float rounding in queries
  int depth_ = 0;
};

}  // namespace isotet
