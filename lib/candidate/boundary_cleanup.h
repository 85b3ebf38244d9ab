// Choosing the candidate's tets from a conforming lattice mesh, and the topological clean-up of
// its boundary (Molino et al. 2003, "selecting a topologically robust subset").
// Input: the pool, a conforming tet mesh covering the object with a margin (the refined lattice),
// and Φ at its vertices (#V; signed distance, negative inside, world units). Output: keep flags (#T).
//  1. keep_possibly_inside: keep a tet iff min Φ < 0 or Φ(v) < reach(v) at all four vertices
//     (reach(v): the largest distance from v to the tet's other vertices). By |Φ(x) − Φ(v)| ≤ |x − v|,
//     Φ(v) ≥ reach(v) puts the whole tet in a ball around v free of the surface. (The rule "some
//     vertex has Φ below the longest edge" made tight: that one keeps coarse tets far outside.)
//  2. enforce_boundary_topology: grow the kept set, to a fixed point, until its boundary (faces
//     used by one kept tet) is (i) a closed manifold (every boundary edge in two boundary faces, the
//     boundary faces around each boundary vertex one disc), has (ii) no kept tet with all four
//     vertices on it and (iii) no interior edge (on no boundary face) joining two of its vertices.
//     Each pass applies to every violation found:
//       non-manifold edge or vertex     -> add every pool tet around it;
//       tet with 4 boundary vertices    -> add every pool tet around its vertex of least Φ;
//       interior boundary-boundary edge -> add every pool tet around its endpoint of least Φ.
//     That vertex is best placed to become interior (the boundary moves out one ring there and
//     should end just outside the surface); ties: smaller index; with no pool tet left, the next by
//     Φ. Before each pass, thin cavities are filled: pockets of dropped tets that no dropped path
//     links to the pool's outer boundary, with max Φ below 4 times their longest edge (lattice
//     artefacts in surface folds, inner boundaries compression could only crush; real voids are wider).
// Additions only, never removals (a removal can undo an earlier fix and cycle): each pass takes at
// least one more tet from a finite pool, so the loop ends. Errors: at enforce_boundary_topology.
// Cost: the first pass O(n log n) in the pool's tets (faces and edges counted by sorting); later
// passes only around what the pass before added (CleanupSearch::Local).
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
