// VTK XML UnstructuredGrid (.vtu): tetrahedral meshes for ParaView/VisIt/meshio, with the region
// labels and every cell/point field. Format reference: "VTK File Formats", XML section
// (docs.vtk.org/en/latest/design_documents/VTKFileFormats.html).
#pragma once
#include <ostream>

#include "lib/core/tet_mesh.h"

namespace isotet::formats {

/// Writes `mesh` (validated first) as a VTKFile version 1.0, byte_order LittleEndian,
/// header_type UInt64, one Piece, every DataArray format="binary": inline base64 of
/// [UInt64 byte count][little-endian values] encoded as one stream (what VTK and meshio write and
/// read for uncompressed binary). Arrays:
/// - Points: Float64, 3 components (#V).
/// - Cells: "connectivity" Int64 (4 #T, tets as stored, same orientation as VTK_TETRA),
///   "offsets" Int64 (4, 8, ..., 4 #T: end of each cell), "types" UInt8 (#T times 10 = VTK_TETRA).
/// - CellData: "region" Int32 from tet_labels (when present, marked as the active Scalars), then
///   each cell_data field as Float64 under its name.
/// - PointData: "vertex_labels" Int32 (when present), then each point_data field as Float64.
/// - FieldData (with tet_label_names): one Int32 array per named label, named by it, holding the label.
/// Names are XML-escaped. Triangles are not written. Throws FormatError from validation.
void write_vtu(std::ostream& out, const TetMesh& mesh);

}  // namespace isotet::formats
