// Tetrahedral meshes and their boundary: the data every stage after the SDM exchanges.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "lib/core/tri_mesh.h"

namespace isotet {

/// One named scalar per cell or per point (VTK CELL_DATA/POINT_DATA, quality annotations).
struct NamedField {
  std::string name;
  std::vector<double> values;
};

/// Tets are positively oriented when det[v1−v0, v2−v0, v3−v0] > 0 (METHOD.md).
struct TetMesh {
  std::vector<Eigen::Vector3d> vertices;     ///< #V, world units
  std::vector<std::array<int, 4>> tets;      ///< #T indices into vertices
  std::vector<int> tet_labels;               ///< empty or #T region labels (Medit ref, TetGen attribute)
  std::vector<int> vertex_labels;            ///< empty or #V labels (Medit ref, TetGen marker)
  std::vector<std::array<int, 3>> triangles; ///< optional face list carried by Medit/TetGen .face
  std::vector<int> triangle_labels;          ///< empty or #triangles boundary markers
  std::map<int, std::string> tet_label_names;       ///< optional names of tet labels (msh 3D physical names, VTK FIELD region_names)
  std::map<int, std::string> triangle_label_names;  ///< optional names of triangle labels (msh 2D physical names)
  std::vector<NamedField> cell_data;         ///< each #T values
  std::vector<NamedField> point_data;        ///< each #V values

  /// Throws FormatError prefixed by `what` on out-of-range indices, repeated vertices in a tet,
  /// NaN/inf coordinates or field sizes that disagree with the counts.
  void validate(const std::string& what) const;
  const NamedField* find_cell_field(const std::string& name) const;
};

/// Six times the signed volume: det[b−a, c−a, d−a].
inline double six_signed_volume(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
  return (b - a).dot((c - a).cross(d - a));
}
double signed_volume(const TetMesh& mesh, int tet);

/// Local vertex triples of a tet's faces, face f opposite vertex f, each ordered so that its
/// normal (right-hand rule) points out of a positively oriented tet.
constexpr int kTetFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
/// Local vertex pairs of a tet's six edges.
constexpr int kTetEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};

/// Faces used by exactly one tet, oriented outward for positively oriented tets, in a
/// deterministic order (sorted by tet, then local face). A face used by three or more tets
/// is not a boundary face; see boundary_is_closed_manifold for diagnostics.
std::vector<std::array<int, 3>> boundary_faces(const TetMesh& mesh);

/// Sorted, unique vertex indices of boundary_faces.
std::vector<int> boundary_vertices(const std::vector<std::array<int, 3>>& faces);

/// Summary of a boundary surface's topology.
struct SurfaceTopology {
  std::size_t triangles = 0;
  std::size_t vertices = 0;           ///< distinct vertices used by the triangles
  std::size_t edges = 0;
  std::size_t boundary_edges = 0;     ///< edges used by one triangle (holes)
  std::size_t nonmanifold_edges = 0;  ///< edges used by three or more triangles
  std::size_t nonmanifold_vertices = 0;  ///< vertices whose triangle fan is not one disc
  std::size_t inconsistent_edges = 0; ///< edges traversed twice in the same direction
  int euler_characteristic = 0;       ///< V − E + F
  int components = 0;                 ///< edge-connected components of triangles
  /// True when every edge has two triangles traversing it in opposite directions and every
  /// vertex's fan is a single disc: a closed, oriented 2-manifold.
  bool closed_manifold() const {
    return triangles > 0 && boundary_edges == 0 && nonmanifold_edges == 0 && nonmanifold_vertices == 0 &&
           inconsistent_edges == 0;
  }
};
SurfaceTopology surface_topology(const std::vector<std::array<int, 3>>& triangles);

/// Volume enclosed by the mesh: the sum of signed tet volumes.
double mesh_volume(const TetMesh& mesh);

/// The boundary as a standalone surface (only the vertices it uses, renumbered in order).
TriMesh boundary_surface(const TetMesh& mesh);

}  // namespace isotet
