// Crease distance (issue 17): how far a mesh's boundary is from the input's feature curves.
// Each polyline is sampled at arc-length steps of at most `sample_spacing` (both ends and every
// vertex included); each sample's distance to the boundary surface is exact point–triangle
// (closest point over a BVH, lib/numerics/bvh.h). Corners are measured the same way.
// Inputs: polylines (world units; closed[i] joins the last point to the first), corner points, the
// boundary surface (e.g. boundary_surface(mesh)). Outputs: world units; divide by a voxel or a
// bounding-box diagonal for relative figures. Throws InputError (sample_spacing ≤ 0 or not finite,
// closed.size() ≠ polylines.size(), an empty surface with curves to measure, or a budget of more
// than max_samples samples, refused before allocating, with the count it would need).
// Cost: O(samples · log #triangles), in parallel (OpenMP; the figures do not depend on the thread count).
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "lib/core/tri_mesh.h"

namespace isotet {

struct CreaseDistanceOptions {
  double sample_spacing = 0.0;     ///< world units, > 0: the largest arc length between samples
  std::size_t max_samples = 50000000;  ///< refuse more samples than this
};

struct CreaseDistance {
  std::size_t samples = 0;     ///< points sampled on the curves
  double mean = 0, max = 0;    ///< over the samples, world units
  std::size_t corners = 0;
  double corner_mean = 0, corner_max = 0;  ///< over the corners, world units
};

CreaseDistance crease_distance(const std::vector<std::vector<Eigen::Vector3d>>& polylines, const std::vector<bool>& closed,
                               const std::vector<Eigen::Vector3d>& corners, const TriMesh& boundary,
                               const CreaseDistanceOptions& options);

}  // namespace isotet
