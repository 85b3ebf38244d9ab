// VTK legacy files (.vtk): UNSTRUCTURED_GRID of tets and POLYDATA of triangles,
// ASCII and BINARY (big-endian, as the format requires), CELL_DATA/POINT_DATA scalars.
//
// Reading accepts: POINTS of any numeric type; CELLS in the classic layout ("CELLS n size", then
// per cell "k i0 .. ik-1") and in the VTK 5.1 layout ("CELLS n+1 m", OFFSETS and CONNECTIVITY
// arrays, as ParaView 5.10+ and meshio write); POLYDATA POLYGONS/TRIANGLE_STRIPS (VERTICES and
// LINES are read past); CELL_DATA/POINT_DATA with SCALARS (+ LOOKUP_TABLE) and FIELD arrays with
// one component (other attributes — VECTORS, NORMALS, TENSORS, multi-component arrays, lookup
// tables, METADATA blocks — are read past by their sizes). Array names are %XX-decoded.
// Binary payloads are converted with memcpy + byte swap straight into the result arrays (a
// 1M-tet, 176K-vertex binary file parses in about 0.1 s), ASCII numbers with std::from_chars.
// Errors are FormatError "<name>:<line>: ..." for header lines and ASCII values, "<name>: ..."
// for values inside binary payloads: unknown keywords or data types, counts that disagree with
// the data, truncated data, declared counts larger than the bytes left (refused before
// allocating), indices out of range, NaN/inf coordinates, unsupported cell types.
#pragma once
#include <Eigen/Core>
#include <ostream>
#include <string>
#include <vector>

#include "lib/core/tet_mesh.h"
#include "lib/core/tri_mesh.h"

namespace isotet::formats {

/// Reads an UNSTRUCTURED_GRID of tetrahedra (VTK type 10); triangles (type 5) become the
/// mesh.triangles face list, any other cell type is a FormatError naming the cell and its type.
/// A cell scalar named "region", "tet_labels", "ref" or "medit:ref" (integer values) fills
/// tet_labels (and triangle_labels for the triangle cells); a point scalar named "vertex_label",
/// "vertex_labels", "ref" or "medit:ref" fills vertex_labels. All other one-component scalars go
/// to cell_data (tet cells only) / point_data as doubles. A dataset-level "FIELD region_names" (as
/// written below) fills tet_label_names. `name` is used in FormatError messages.
TetMesh read_vtk_tet_mesh(const std::string& bytes, const std::string& name);
/// Reads POLYDATA POLYGONS (triangulating polygons as fans) and TRIANGLE_STRIPS, or an
/// UNSTRUCTURED_GRID of triangles/polygons (vertex and line cells are ignored).
TriMesh read_vtk_surface(const std::string& bytes, const std::string& name);

/// Version 3.0, classic CELLS layout (read by ParaView, VTK and meshio): POINTS double,
/// CELLS/CELL_TYPES 10, with tet_label_names a dataset-level "FIELD region_names" of one int
/// array per named label (array name = the region's name, %XX-encoded; value = its label: ParaView
/// lists them under Field Data, meshio reads them as field_data {name: [label]}; a string array
/// would stop meshio's reader), CELL_DATA "region" int (when tet_labels is set) then each cell_data field
/// as SCALARS double, POINT_DATA "vertex_label" int then each point_data field. The triangles
/// face list (interfaces) is not written: CELL_DATA stays one value per tet, as scripts indexing
/// `region` by tet and quality-report expect. Throws InputError when label/field sizes disagree with the mesh.
void write_vtk_tet_mesh(std::ostream& out, const TetMesh& mesh, bool binary);
/// POLYDATA with POINTS double and POLYGONS of triangles.
void write_vtk_surface(std::ostream& out, const TriMesh& surface, bool binary);

/// ASCII POLYDATA for viewing feature curves: POINTS double (every polyline's points, then the
/// markers), VERTICES (one per marker, e.g. corners), LINES (one per polyline; a closed one
/// repeats its first point at the end), CELL_DATA int "kind": 2 marker, 0 open, 1 closed polyline.
/// Throws InputError when closed.size() ≠ polylines.size() or a polyline has fewer than 2 points.
void write_vtk_polylines(std::ostream& out, const std::vector<std::vector<Eigen::Vector3d>>& polylines,
                         const std::vector<bool>& closed, const std::vector<Eigen::Vector3d>& markers);

}  // namespace isotet::formats
