// Region interfaces of a labelled tet mesh (issue 18): the triangles between two regions and
// between a region and the outside, each once with its pair of labels, and each region's closed
// boundary as a surface of its own.
// Input: a conforming mesh (#V×3 world units, #T×4 positively oriented) with tet_labels (#T);
// `outside`: the label on the far side of a face used by one tet (the label volume's background).
// A tet labelled `outside` counts as outside.
// Pairs: (a, b), a < b, either two regions or a region and `outside`. Each triangle is oriented
// (right-hand normal) out of its region when the other side is the outside, else out of a.
// Markers (one int per pair, the same in every format: msh physical tag, Medit ref, TetGen .face
// marker): a·base + b, base the smallest power of ten above every label and `outside`. Labels ≤ 9
// and outside 0: interface 1|2 = 12, boundary of 5 = 5; labels ≤ 99: interface 5|12 = 512.
// Throws InputError for a face in three or more tets, tet_labels missing, a negative label or
// markers beyond 2^31 − 1 (labels above 21474).
// Cost: O(#T log #T) (the 4·#T faces sorted once).
#pragma once
#include <array>
#include <string>
#include <vector>

#include "lib/core/tet_mesh.h"
#include "lib/core/tri_mesh.h"

namespace isotet {

struct InterfaceTriangles {
  std::vector<std::array<int, 3>> triangles;  ///< vertex indices into the mesh, oriented as above
  std::vector<std::array<int, 2>> pairs;      ///< per triangle (a, b), a < b
  int base = 10;                              ///< marker = a·base + b
};

/// The interface and outer boundary triangles, sorted by pair, then by tet and local face.
InterfaceTriangles interface_triangles(const TetMesh& mesh, int outside);

/// The power of ten above every value in 0..largest (largest ≥ 0); InputError when a marker
/// largest·base + largest would not fit an int.
int interface_marker_base(int largest);

/// "interface_a_b" for two regions, "boundary_L" for region L and the outside.
std::string interface_name(const std::array<int, 2>& pair, int outside);

/// Sets mesh.triangles to interface_triangles, triangle_labels to their markers and
/// triangle_label_names to interface_name per marker (replacing what was there).
void add_interface_triangles(TetMesh& mesh, int outside);

/// One region's closed boundary: its faces towards other regions and the outside, oriented out of
/// the region, as a standalone surface (only the vertices it uses, numbered in order of first use).
struct RegionSurface {
  int label = 0;
  TriMesh surface;
};
/// Every region's surface, in increasing label order (the union holds each interface triangle twice,
/// once per side, with opposite orientations).
std::vector<RegionSurface> region_surfaces(const TetMesh& mesh, int outside);

}  // namespace isotet
