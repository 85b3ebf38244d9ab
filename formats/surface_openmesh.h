// Triangle surfaces through OpenMesh (libopenmesh-dev): PLY (ASCII, binary little/big endian),
// OBJ, OFF (ASCII only; "OFF BINARY" is refused), STL (ASCII and binary).
//
// Reading uses OpenMesh's reader modules with an isotet importer that records the file's
// vertices and faces as they are, with no half-edge connectivity. So, unlike
// OpenMesh::IO::read_mesh into a TriMesh/PolyMesh (which duplicates vertices where a scan is
// non-manifold: the dragon res4 grows from 5205 to 8517 vertices), every vertex keeps its index
// and every face is kept: the vertex and face counts match the file. STL has no shared vertices;
// OpenMesh's STL reader merges corners at identical positions.
// Polygons are fan-triangulated (v0, vi, vi+1). Fan triangles that repeat a vertex index (zero
// area, e.g. a PLY face "3 7 7 9") are dropped; this is the one case where triangles are lost.
//
// Before OpenMesh sees the bytes, the declared counts are checked against the data present (a PLY
// header declaring 10^12 vertices is refused at once, without allocating): PLY bodies are walked
// element by element (binary: exact byte layout; ASCII: token counts, every token numeric),
// OFF is validated line by line (counts, numbers, indices in range, >= 3 corners per face) and
// handed to OpenMesh in canonical form (comments and colour/normal values dropped), binary STL
// needs 50 bytes per triangle. The PLY header must be printable ASCII with "format ... 1.0":
// OpenMesh's header parser hangs on some malformed headers (found by fuzzing).
// Named files and stdin take the same path: the bytes already read are given to OpenMesh's
// reader module as a stream (no second read of the file, no temp file).
// OpenMesh's console messages (omerr/omlog/omout) are disabled: the library never prints.
//
// Throws FormatError "<name>: ..." for malformed or truncated files (e.g. "<name>: cannot read as
// PLY (malformed or truncated)"), for faces that refer to a vertex outside 0..#V-1 or have fewer
// than 3 vertices, and for counts that disagree with what was read; IoError when a writer fails.
#pragma once
#include <string>

#include "formats/input_file.h"
#include "lib/core/tri_mesh.h"

namespace isotet::formats {

/// `extension`: "ply", "obj", "off", "stl" (decides the reader; for stdin, from sniff_format).
/// Returns vertices in file order (units as stored; float precision, since OpenMesh's readers
/// parse coordinates into float) and the fan-triangulated faces in file order.
TriMesh read_openmesh_surface(const InputFile& input, const std::string& extension);

/// Writes `surface` (validated first) as `extension`: binary little-endian PLY (vertex x y z as
/// float32, faces as "list uchar int"; OpenMesh's writer), binary STL (float32, per-face normals;
/// OpenMesh's writer), ASCII OBJ and OFF (written directly, coordinates with 17 significant digits
/// so other tools get the doubles exactly; isotet reads them back in float). Goes through
/// AtomicOutput (path "-" = stdout). Throws InputError for another extension, IoError on failure.
void write_openmesh_surface(const std::string& path, const TriMesh& surface, const std::string& extension);

}  // namespace isotet::formats
