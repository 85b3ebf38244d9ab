// Choosing the candidate's tets from a conforming lattice mesh, and the topological clean-up of
// its boundary (Molino et al. 2003, "selecting a topologically robust subset").
//
// The pool is a conforming tet mesh covering the object with a margin (the refined lattice), with
// Φ (signed distance, negative inside, world units) at its vertices.
//  1. keep_possibly_inside: keep a tet when a vertex is inside (Φ < 0) or when the tet may cross
//     the zero level set; drop the tets certain to be outside. Certainty uses the distance bound
//     |Φ(x) − Φ(v)| ≤ |x − v|: if some vertex v has Φ(v) ≥ reach(v), the largest distance from v to
//     the tet's other vertices, the whole tet lies in a ball around v free of the surface. So a tet
//     is kept iff min Φ < 0 or Φ(v) < reach(v) at all four vertices. (This is the "some node has Φ
//     smaller than the tet's longest edge" rule made tight: that rule keeps every tet whose vertex
//     is within one edge of the surface, which on a graded lattice keeps coarse tets far outside.)
//  2. enforce_boundary_topology: grow the kept set, to a fixed point, until its boundary (faces
//     used by one kept tet) satisfies
//       (i)   a closed manifold: every boundary edge in exactly two boundary faces and the boundary
//             faces around every boundary vertex forming one disc,
//       (ii)  no kept tet with all four vertices on the boundary,
//       (iii) no interior edge (an edge of a kept tet on no boundary face) joining two boundary
//             vertices.
//     Rules, applied to every violation found in a pass, then the pass repeats:
//       non-manifold edge             -> add every pool tet around the edge;
//       non-manifold vertex           -> add every pool tet around the vertex;
//       tet with 4 boundary vertices  -> add every pool tet around its vertex of least Φ;
//       interior boundary-boundary edge -> add every pool tet around its endpoint of least Φ.
//     Before each pass, thin cavities are filled: a pocket of dropped tets that no path of dropped
//     tets links to the pool's outer boundary, with max Φ over its vertices below 4 times its
//     longest edge (a lattice artefact in a fold of the surface: its faces would be an inner boundary that
//     compression could only crush; a real void of the object is wider and stays).
//     Adding the tets around a vertex makes it interior, so the boundary moves out by one ring
//     there; the vertex of least Φ is the one best placed to become interior (the boundary should
//     end up just outside the surface). Ties go to the smaller vertex index. When a chosen vertex
//     has no pool tet left to add, the next candidate (the other endpoint / next vertex by Φ) is
//     used. The kept set only grows, so the loop ends.
// Only additions are used, never removals: a removal can undo an earlier fix and cycle; with
// additions alone every pass takes at least one more tet from a finite pool.
#pragma once
#include <cstddef>
#include <vector>

#include "lib/core/progress.h"
#include "lib/core/tet_mesh.h"

namespace isotet {

/// keep[t] = 1 when some vertex of tet t has Φ < 0, or Φ(v) < reach(v) at all four vertices.
/// phi: #V values at mesh.vertices (world units).
std::vector<char> keep_possibly_inside(const TetMesh& mesh, const std::vector<double>& phi);

struct BoundaryCleanupStats {
  std::size_t added = 0;   ///< tets added by the clean-up
  int rounds = 0;          ///< passes until no violation was left
  std::size_t fixed_nonmanifold_edges = 0, fixed_nonmanifold_vertices = 0;
  std::size_t fixed_four_boundary_node_tets = 0, fixed_interior_boundary_edges = 0;
  std::size_t filled_cavity_tets = 0;  ///< tets of thin enclosed pockets added back
  std::vector<char> on_boundary;       ///< #V: 1 for a vertex of a boundary face of the final kept set
};

/// Where the passes after the first look for violations and thin pockets: Local, only around the
/// tets the pass before added (and the violations it found), which is complete since nothing else
/// changed; Everywhere, the whole pool every pass (the same result, slower: the reference the
/// local passes are tested against).
enum class CleanupSearch { Local, Everywhere };

/// Grows `keep` (#T flags over mesh.tets) until (i)–(iii) hold; see the header comment.
/// Preconditions: mesh.tets is conforming; keep has at least one kept tet.
/// Throws NumericalError if a violation sits on the pool's own outer boundary, where no tet is
/// left to add (the pool must extend beyond the kept set).
BoundaryCleanupStats enforce_boundary_topology(const TetMesh& mesh, const std::vector<double>& phi,
                                               std::vector<char>& keep, const ProgressFn& progress = nullptr,
                                               CleanupSearch passes = CleanupSearch::Local);

/// The cavity filling step of enforce_boundary_topology on its own; returns the tets added.
std::size_t fill_thin_cavities(const TetMesh& mesh, const std::vector<double>& phi, std::vector<char>& keep);

/// Violation counts of a kept set, for tests and reports (all zero after enforce_boundary_topology).
struct BoundaryViolations {
  std::size_t nonmanifold_edges = 0, nonmanifold_vertices = 0, four_boundary_node_tets = 0,
              interior_boundary_edges = 0;
  std::size_t total() const {
    return nonmanifold_edges + nonmanifold_vertices + four_boundary_node_tets + interior_boundary_edges;
  }
};
BoundaryViolations boundary_violations(const TetMesh& mesh);

}  // namespace isotet
