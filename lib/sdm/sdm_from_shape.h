// Analytic signed distance maps of simple solids: sdm-from-shape (test inputs, the paper's torus).
//
// shape_distance gives the exact Euclidean signed distance (negative inside, world units):
// sphere |p − c| − r; box (Quilez' exact box SDF); capsule (distance to its axis segment − r);
// torus around z (√((√(x² + y²) − R)² + z²) − r); ellipsoid: the true distance to the closest
// point, found by bisection on the monotone 1-D root problem of Eberly, "Distance from a Point to
// an Ellipse, an Ellipsoid, or a Hyperellipsoid" (Geometric Tools, 2013), with its special cases
// for points on the symmetry planes — not the algebraic |p/a| − 1 approximation.
// sdm_from_shape samples it on an axis-aligned grid of cubic voxels over the shape's bounding box
// plus `padding` voxels (origin = box min − padding·h, sample (i,j,k) at origin + h·(i,j,k)).
#pragma once
#include <Eigen/Core>
#include <string>

#include "lib/core/progress.h"
#include "lib/core/volume.h"

namespace isotet {

enum class ShapeKind { Sphere, Box, Capsule, Torus, Ellipsoid };

/// Parses "sphere", "box", "capsule", "torus", "ellipsoid"; throws InputError otherwise.
ShapeKind shape_kind_from_name(const std::string& name);

struct Shape {
  ShapeKind kind = ShapeKind::Sphere;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< world units
  double radius = 1.0;                               ///< sphere, capsule: radius
  Eigen::Vector3d size = Eigen::Vector3d::Ones();    ///< box: full edge lengths along x, y, z
  double length = 1.0;                               ///< capsule: axis segment length along z (without the caps)
  double major = 1.0;                                ///< torus around z: distance centre → tube centre
  double minor = 0.4;                                ///< torus: tube radius, < major
  Eigen::Vector3d radii{1.0, 0.6, 0.4};              ///< ellipsoid: semi-axes along x, y, z
};

/// Throws InputError "<kind>: ..." on non-positive or non-finite dimensions or minor >= major.
void validate_shape(const Shape& shape);

/// Exact signed distance from p to the shape's surface, negative inside. Precondition: valid shape.
double shape_distance(const Shape& shape, const Eigen::Vector3d& p);

/// Axis-aligned bounding box (min, max) of the solid.
std::pair<Eigen::Vector3d, Eigen::Vector3d> shape_bounds(const Shape& shape);

struct SdmFromShapeOptions {
  double voxel_size = 0.02;  ///< h, world units, > 0
  int padding = 16;          ///< voxels beyond the bounding box on each side, >= 0
                             ///< Why 16: docs/decisions.md#sdm-padding.
  ProgressFn progress;       ///< stage "distance"
};

/// Float32 SDM of the shape. Throws InputError (bad shape or options) and ResourceError (grid over
/// the memory limit, checked before allocating, with the size it would need).
Sdm sdm_from_shape(const Shape& shape, const SdmFromShapeOptions& options = {});

}  // namespace isotet
