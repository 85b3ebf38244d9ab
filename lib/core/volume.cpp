#include "lib/core/volume.h"

#include <Eigen/LU>
#include <cmath>

#include "lib/core/error.h"

namespace isotet {

const char* scalar_type_name(ScalarType type) {
  switch (type) {
    case ScalarType::UInt8: return "uint8";
    case ScalarType::Int8: return "int8";
    case ScalarType::UInt16: return "uint16";
    case ScalarType::Int16: return "int16";
    case ScalarType::UInt32: return "uint32";
    case ScalarType::Int32: return "int32";
    case ScalarType::Float32: return "float32";
    case ScalarType::Float64: return "float64";
  }
  return "unknown";
}

Eigen::Vector3d Grid::continuous_index(const Eigen::Vector3d& world_point) const {
  return index_to_world().inverse() * (world_point - origin);
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> Grid::world_bounds() const {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p = world((corner & 1) ? size[0] - 1 : 0, (corner & 2) ? size[1] - 1 : 0,
                                    (corner & 4) ? size[2] - 1 : 0);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return {lo, hi};
}

void Volume::validate(const std::string& what) const {
  for (int axis = 0; axis < 3; ++axis)
    if (grid.size[axis] <= 0) throw InputError(what + ": volume has an empty axis");
  if (values.size() != grid.sample_count())
    throw InputError(what + ": " + std::to_string(values.size()) + " samples for a grid of " +
                     std::to_string(grid.sample_count()));
  if (!(grid.spacing.array() > 0).all() || !grid.spacing.allFinite())
    throw InputError(what + ": spacing must be positive and finite");
  if (!grid.origin.allFinite() || !grid.directions.allFinite())
    throw InputError(what + ": origin or directions are not finite");
  for (std::size_t n = 0; n < values.size(); ++n)
    if (!std::isfinite(values[n]))
      throw InputError(what + ": sample " + std::to_string(n) + " is NaN or infinite");
}

}  // namespace isotet
