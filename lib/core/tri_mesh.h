// Triangle surfaces: input to sdm-from-mesh, boundary output of tet meshes.
#pragma once
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace isotet {

struct TriMesh {
  std::vector<Eigen::Vector3d> vertices;       ///< world units
  std::vector<std::array<int, 3>> triangles;   ///< indices into vertices, counter-clockwise seen from outside

  /// Throws FormatError prefixed by `what` on an index out of range or a NaN/inf vertex.
  void validate(const std::string& what) const;
};

}  // namespace isotet
