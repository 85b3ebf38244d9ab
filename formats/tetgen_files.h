// TetGen's own file formats (.node/.ele, optional .face), read and written without linking
// TetGen (AGPL-3+). 0- or 1-based indices, attributes, boundary markers, '#' comments.
//
// Orientation, determined empirically with the Debian tetgen 1.5.0 binary (`tetgen -pq1.2a0.1`
// on a cube .poly, and `tetgen` on a .node of 50 random points): every tet in its .ele output
// has det[v1-v0, v2-v0, v3-v0] > 0, which is isotet's convention, so tets are read and written
// with their vertex order unchanged. (The boundary triangles of its .face output are ordered
// with their right-hand normal pointing INTO the domain; they are kept as given.)
//
// File shapes (one record per line; '#' starts a comment anywhere; blank lines ignored):
//   .node  "<#points> 3 <#attributes> <0|1 markers>"  then "index x y z [attributes] [marker]"
//   .ele   "<#tets> <4|10> <#attributes>"              then "index n1 n2 n3 n4 [n5..n10] [attributes]"
//   .face  "<#faces> <0|1 markers>"                    then "index a b c [marker] [t1 t2]" (t1 t2: -nn)
// Indices are consecutive from the first node index (0 or 1), which also applies to .ele/.face.
// Node attributes and .ele attributes after the first are read past (not kept); second-order
// nodes n5..n10 are range-checked and dropped.
#pragma once
#include <string>

#include "lib/core/tet_mesh.h"

namespace isotet::formats {

/// `path`: "x.node", "x.ele" or "x" (base). Reads x.node and x.ele, and x.face if present.
/// The first .ele attribute becomes tet_labels (rounded to int); the .node marker column becomes
/// vertex_labels; .face markers become triangle_labels.
/// Index base is taken from the .node file's first index (0 or 1) as TetGen does.
/// Throws IoError (a file missing or unreadable) and FormatError "<file>:<line>: ..." (bad header,
/// counts that disagree with the records, an index out of range, NaN/inf, a count larger than
/// the file could hold, refused before allocating).
TetMesh read_tetgen(const std::string& path);
/// Writes base.node, base.ele (and base.face when mesh.triangles is not empty), 0-based, with
/// %.17g coordinates, tet_labels as the one .ele attribute and vertex_labels as node markers.
/// Each file goes through AtomicOutput and all are committed only after all are written.
/// `path` may end in .node or .ele or be the base. cell_data/point_data are not written. A
/// base.face left from an earlier mesh is removed when this mesh has no triangles (read_tetgen
/// would otherwise pair it with the new files).
void write_tetgen(const std::string& path, const TetMesh& mesh);
/// Base name without a .node/.ele/.face extension.
std::string tetgen_base(const std::string& path);

}  // namespace isotet::formats
