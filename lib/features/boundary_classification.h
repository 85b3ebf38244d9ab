// Boundary classification (issue 17, step 3): each boundary vertex of a tet mesh becomes a corner,
// a curve vertex or a patch vertex, given the feature curves of its input (feature_curves.h).
//  1. Corners: each feature corner takes its nearest boundary vertex.
//  2. Curves: each polyline is resampled every h (h = median boundary edge length) and each
//     sample takes its nearest boundary vertex (a curve's ends: its corners' vertices); consecutive
//     ones are joined by a shortest path on the boundary edge graph, an edge e costing
//     |e|·(1 + 10·(d/h)²), d = distance of its midpoint to the polyline, so the chain follows the
//     curve. Vertices already on another chain are not crossed (only corners are shared).
//  3. Patches: boundary triangles connected across edges that are not chain edges form regions;
//     the patch vertices of a region are its vertices off the chains. With the input surface and
//     its triangle patches, each region takes the input patch most of its vertices are nearest to.
//     A curve whose chain cannot be found (no free boundary path near it, e.g. a rim within one
//     edge of another chain) is skipped: listed in skipped_curves, its vertices patch ones.
//  4. release_flattening_constraints (issue 17, item 3: a candidate that can carry the features):
//     each boundary face is moved where the constraints put its vertices (corner, closest point on
//     the curve, on the patch); where its smallest angle is below `min_angle_deg` and below the
//     face's own (a patch vertex beyond a staircase chain lands on the curve; features closer than
//     one edge share a face), one constrained vertex is released (a patch one, else a curve one, a
//     corner last; the one whose release opens the face most), until no such face is left; a
//     released vertex keeps the Φ = 0 fidelity of a mesh without features.
// ProjectOntoPatch: the closest point on one input patch (BVH per patch); closest_point_on_polyline.
// Inputs: world units. Throws InputError (a mesh without boundary while features are given).
// Cost: O(#corners·#B + #samples·#B) nearest-vertex scans (#B boundary vertices) plus one bounded
// Dijkstra per sample step; regions O(#boundary faces).
#pragma once
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <vector>

#include "lib/core/tet_mesh.h"
#include "lib/core/tri_mesh.h"
#include "lib/features/feature_curves.h"

namespace isotet {

struct BoundaryClassification {
  enum Kind : signed char { Interior = -1, Patch = 0, Curve = 1, Corner = 2 };
  std::vector<signed char> kind;  ///< per mesh vertex
  /// Per mesh vertex: its region (Patch), curve index (Curve), corner index (Corner); −1 inside.
  std::vector<int> owner;
  std::vector<std::vector<int>> curve_chains;  ///< per feature curve: mesh vertices in order (closed: not repeated)
  std::vector<int> corner_vertex;              ///< per feature corner: its mesh vertex
  int regions = 0;                             ///< boundary regions between the chains
  std::vector<int> region_patch;               ///< per region: the input patch (−1 without an input surface)
  double spacing = 0;                          ///< h used, world units
  std::vector<int> skipped_curves;             ///< curves whose chain was not found (their chain is empty)
};

/// Classifies the boundary vertices of `mesh` against `features`. `surface` (optional): the input
/// surface whose triangle patches (features.triangle_patch) name the regions' patches.
BoundaryClassification classify_boundary(const TetMesh& mesh, const FeatureCurves& features,
                                         const TriMesh* surface = nullptr);

/// What release_flattening_constraints did.
struct FeatureRelease {
  std::size_t flat_faces = 0;         ///< boundary faces found flattened by the constraints (first pass)
  std::size_t released_vertices = 0;  ///< constrained vertices released (constrained[v] set to 0)
  int passes = 0;                     ///< passes until no face was flattened (or the cap, 16)
};

/// Where the constraints put a constrained vertex v from position p (world units).
using ConstraintProjection = std::function<Eigen::Vector3d(int v, const Eigen::Vector3d& p)>;

/// Step 4 above. `constrained`: per mesh vertex, nonzero = projected by `project` (updated in place:
/// released vertices become 0); unconstrained vertices are taken where they are. min_angle_deg in
/// (0, 60). Throws InputError for a `constrained` of the wrong size or an angle out of range.
FeatureRelease release_flattening_constraints(const TetMesh& mesh, const BoundaryClassification& classes,
                                              const ConstraintProjection& project, double min_angle_deg,
                                              std::vector<signed char>& constrained);

/// Closest point to p on polyline `points` (closed: with the segment from the last point to the first).
Eigen::Vector3d closest_point_on_polyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& points,
                                          bool closed);

/// Exact projection onto one patch of a surface: the closest point on that patch's triangles.
class PatchProjector {
 public:
  /// `triangle_patch`: per triangle of `surface` its patch (−1: in none), e.g. FeatureCurves::triangle_patch.
  PatchProjector(const TriMesh& surface, const std::vector<int>& triangle_patch);
  ~PatchProjector();
  int patches() const;
  /// Closest point to p on patch `patch`'s triangles. Throws InputError for a patch out of range.
  Eigen::Vector3d closest(const Eigen::Vector3d& p, int patch) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace isotet
