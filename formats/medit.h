// Medit / INRIA .mesh (ASCII, MeshVersionFormatted 1 or 2): Vertices, Tetrahedra, Triangles with
// references; read by Gmsh, MMG and CGAL.
//
// Reading: keywords are case-insensitive and whitespace separated (anywhere on a line), '#'
// starts a comment, "End" (or the end of the file) stops. Dimension must be 3. Sections isotet
// does not use (Edges, Corners, Ridges, Required*, Normals, Tangents, NormalAtVertices,
// Quadrilaterals, Hexahedra, Prisms, Pyramids, P2/Q2 elements...) are read past by their counts
// and entry sizes; any other keyword is a FormatError. Indices are 1-based in the file.
// Throws FormatError "<name>:<line>: ..." on unknown keywords, truncation, non-numbers, NaN/inf,
// indices out of range, counts larger than the bytes left (refused before allocating).
#pragma once
#include <ostream>
#include <string>

#include "lib/core/tet_mesh.h"

namespace isotet::formats {

/// Vertex refs -> vertex_labels, tet refs -> tet_labels, triangles + refs -> triangles/triangle_labels.
/// A ref column that is all zero leaves the corresponding label vector empty.
TetMesh read_medit(const std::string& bytes, const std::string& name);
/// MeshVersionFormatted 2, Dimension 3, Vertices (%.17g, ref = vertex label or 0), Triangles (if
/// any), Tetrahedra (ref = tet label or 0), End. cell_data/point_data are not written.
void write_medit(std::ostream& out, const TetMesh& mesh);

}  // namespace isotet::formats
