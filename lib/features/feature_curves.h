// Feature curves and corners (issue 17): the sharp edges of a surface, the rims of its holes and,
// for a volume object cut by the grid's box, the rim where the object meets the box faces.
//  Surface (feature_curves_of_surface): vertices at the same position are welded first. An edge is
//  a feature when its two faces' unit normals deviate by more than `feature_angle` degrees (CGAL's
//  detect_features convention: 0 = coplanar, 180 = folded flat; a face pair traversing the edge the
//  same way has one normal flipped first), when it has one face (the rim of a hole, which the
//  winding number of sdm_from_mesh closes with a cap) or 3+ faces (non-manifold: a feature whose
//  end vertices are corners). Zero-area triangles are ignored.
//  Volume (feature_curves_of_sdm): the object Φ < 0 meets the sample box [0, n−1]³ of the grid.
//  Marching squares on each of the six box faces (linear interpolation of Φ along sample edges, a
//  saddle split by the cell's mean) gives the rim; the parts of the twelve box edges with Φ < 0 are
//  creases too. Rim pieces of neighbouring faces share their point on the box edge exactly.
//  Both: feature edges are chained into polylines. A corner is a vertex where ≠ 2 feature edges
//  meet, or where a polyline turns (angle between its consecutive segments) by more than
//  `corner_angle` degrees; polylines run from corner to corner, loops without one stay closed.
//  Surface patches: input triangles connected across non-feature edges (triangle_patch).
// Inputs: world units. Outputs: polylines in world units (a closed one does not repeat its first
// point), corners. Throws InputError (feature_angle or corner_angle outside (0, 180), a NaN vertex
// or bad index, an invalid SDM), never for non-manifold or inconsistently oriented input.
// Cost: O(#triangles log #triangles) (edge sort); volume O(samples on the box faces).
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"

namespace isotet {

struct FeatureCurveOptions {
  double feature_angle = 60.0;  ///< degrees of normal deviation above which an edge is sharp, in (0, 180)
  double corner_angle = 60.0;   ///< degrees a polyline may turn at a vertex before it is a corner, in (0, 180)
  std::string name = "input";   ///< prefix of error messages (the input file name)
};

struct FeatureCurve {
  std::vector<Eigen::Vector3d> points;  ///< world units, in order; ≥ 2 (open) or ≥ 3 (closed)
  bool closed = false;                  ///< a loop: the last point joins the first
  /// Surface input: welded vertex index of each point (into FeatureCurves::welded_vertices); empty for a volume.
  std::vector<int> vertices;
};

struct FeatureCurves {
  std::vector<FeatureCurve> curves;
  std::vector<Eigen::Vector3d> corners;  ///< world units
  std::vector<int> corner_vertices;      ///< surface input: welded vertex index of each corner
  std::size_t sharp_edges = 0;           ///< surface: edges with two faces beyond feature_angle
  std::size_t hole_edges = 0;            ///< surface: edges with one face (hole rims)
  std::size_t nonmanifold_edges = 0;     ///< surface: edges with 3+ faces
  /// Surface input: positions after welding, and per input triangle its patch (−1 for a zero-area triangle).
  std::vector<Eigen::Vector3d> welded_vertices;
  std::vector<int> triangle_patch;
  int patch_count = 0;
  bool empty() const { return curves.empty() && corners.empty(); }
};

/// Feature curves of a triangle surface (world units).
FeatureCurves feature_curves_of_surface(const TriMesh& mesh, const FeatureCurveOptions& options = {});
/// Rim of the object Φ < 0 of `sdm` where it is cut by the grid's box (empty if it does not touch it).
FeatureCurves feature_curves_of_sdm(const Sdm& sdm, const FeatureCurveOptions& options = {});

}  // namespace isotet
