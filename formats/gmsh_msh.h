// Gmsh MSH 4.1 (.msh), ASCII and binary: tetrahedral meshes for FEM solvers (Gmsh, meshio,
// FEniCS/dolfinx via meshio, GetDP, Elmer...). Format reference: gmsh.info/doc/texinfo,
// "MSH file format" (version 4.1).
#pragma once
#include <ostream>
#include <string>

#include "lib/core/tet_mesh.h"

namespace isotet::formats {

/// Writes `mesh` (validated first) as MSH 4.1, binary (data-size 8, little-endian, as Gmsh
/// writes it on x86) when `binary`, else ASCII with 17 significant digits.
/// Layout:
/// - $PhysicalNames (when tet_labels is not empty or a triangle label is named): one 3D physical
///   group per distinct label, named as below; its physical tag is the label itself when every
///   label is > 0, else 1..K in increasing label order (physical tags must be positive).
/// - $Entities: the surface entities of the triangles (below), then one volume entity per distinct
///   label (tags 1..K in increasing label order, with the bounding box of its tets and that label's
///   physical tag), or a single volume entity 1 without physical tag when there are no labels.
/// - $Nodes: one block (classified on volume entity 1), node tags 1..#V = vertex index + 1.
/// - $Elements: one block of type-4 (4-node tetrahedron) elements per entity; the tets are written
///   grouped by label (stable: file order = original order within a label), element tags 1..#T
///   in file order. Gmsh's tetrahedron node order matches isotet's (positive orientation).
/// - $ElementData per cell_data field and $NodeData per point_data field (1 component, time 0),
///   in file order with tags 1..N, as meshio expects (the triangles' entries in an $ElementData are
///   NaN: meshio needs a value for every element).
/// - Names: a 3D physical group is named by tet_label_names (else "region_<label>"); a 2D one by
///   triangle_label_names (else unnamed).
/// - Triangles (interfaces, boundary faces): one surface entity per distinct triangle label (tags 1..S
///   in increasing label order, physical tag = the label when every label is > 0, else 1..S; one
///   entity without physical tag when triangle_labels is empty), type-2 elements after the tets
///   (element tags #T+1..), grouped by label. vertex_labels are not written.
void write_gmsh_msh(std::ostream& out, const TetMesh& mesh, bool binary);

/// Reads MSH 4.1, ASCII or binary (data-size 4 or 8, little-endian). Type-4 elements become tets
/// (in file order) and type-2 elements triangles; every other element type is skipped. A tet's
/// label comes from its volume entity's first physical tag, or from the name "region_<int>" of
/// that physical group when it has one; an entity without physical tag gives its entity tag.
/// tet_labels stay empty when no volume entity has a physical tag and all tets share one entity.
/// A triangle's label is its surface entity's physical tag (or the entity tag without one). Physical
/// names fill tet_label_names (3D, except the default "region_<label>") and triangle_label_names (2D).
/// 1-component $ElementData on tets and $NodeData become cell_data / point_data (last view of a
/// name wins). Sections the reader does not know are skipped.
/// Throws FormatError "<name>:LINE: ..." (ASCII) or "<name>: ..." for malformed, truncated or
/// inconsistent files (unknown node tag, counts larger than the bytes present, version != 4.1).
TetMesh read_gmsh_msh(const std::string& bytes, const std::string& name);

}  // namespace isotet::formats
