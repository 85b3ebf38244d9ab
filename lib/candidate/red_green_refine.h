// Red-green refinement of a BCC lattice mesh (Molino, Bridson, Teran, Fedkiw 2003, §3): red
// tets are split 1:8 so that they stay BCC tets; green tets close the T-junctions between levels.
//
// Rules (METHOD.md "Candidate mesh"):
//  - Red refinement: 8 children through the edge midpoints, the octahedron cut along the diagonal
//    joining the midpoints of the two axis-aligned edges (bcc::red_children).
//  - An edge is split when a refined red tet has it as an edge. A leaf red tet with
//      1 split edge                       -> 2 green tets (midpoint joined to the opposite edge),
//      2 split edges sharing a face       -> 3 green tets, the face's quad cut along its shorter
//                                            diagonal (ties: the diagonal whose smaller endpoint
//                                            key is smaller, i.e. the smaller vertex id, since
//                                            vertex ids follow key order) — a rule of the face alone,
//                                            so both tets beside the face cut it the same way,
//      3 split edges bounding one face    -> 4 green tets (the face split 1:4, joined to the apex),
//      any other pattern                  -> red-refined instead; repeat until stable.
//  - Neighbour levels differ by at most one: a leaf is red-refined when a half of one of its
//    edges, or an edge joining two midpoints on one of its faces, is itself split.
//  - Green tets are never refined: they exist only in the output; whenever their parent needs
//    more refinement the parent (a red leaf) is red-refined instead.
// The output is conforming (no hanging nodes) and positively oriented. Everything is decided on
// exact integer keys and processed in a fixed order, so the result does not depend on thread count.
#pragma once
#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "lib/candidate/bcc_lattice.h"
#include "lib/core/progress.h"

namespace isotet {

/// Decides whether a red leaf tet should be refined by the sizing rule; called concurrently.
using RefineCriterion = std::function<bool(const bcc::LatticeTet&)>;

/// A conforming red-green mesh on lattice points.
struct RedGreenMesh {
  std::vector<bcc::PointKey> points;        ///< #V lattice points, sorted by key; vertex i = points[i]
  std::vector<std::array<int, 4>> tets;     ///< #T indices into points, positively oriented
  std::vector<int> level;                   ///< #T refinement level (a green tet has its parent's level)
  std::vector<int> green;                   ///< #T 0 for a red tet, else 1..3 = split edges of its parent
  std::size_t refined_by_rule = 0;          ///< red refinements asked by the sizing rule
  std::size_t refined_by_closure = 0;       ///< red refinements forced by the green-closure rules
  int closure_rounds = 0;                   ///< passes of the closure until stable
};

/// Red-green refinement that can be continued: refine() red-refines by a sizing rule, mesh()
/// runs the green closure and emits the conforming mesh; more refine() calls may follow
/// (candidate-bcc's step 5 builds again with a few more tets refined), and the next mesh() closes
/// only around what changed. The mesh after refine(rule), mesh(), refine(rule, more), mesh() is
/// the mesh of one refine with "rule or more": the closure's refinements stay in the tree but do
/// not count as the rule's (the rule is asked only of the children of the rule's refinements),
/// and the closure is a least fixed point, which starting from more refined tets does not change.
class RedGreenRefinement {
 public:
  /// `coarse`: level-0 lattice tets forming a conforming mesh.
  /// Precondition: the lattice coordinates can hold max_level refinements (bcc::BccLattice::levels).
  RedGreenRefinement(std::vector<bcc::LatticeTet> coarse, int max_level);
  ~RedGreenRefinement();
  RedGreenRefinement(RedGreenRefinement&&) noexcept;
  RedGreenRefinement& operator=(RedGreenRefinement&&) noexcept;

  /// Level by level, red-refines every leaf of the rule's refinements below max_level for which
  /// `rule` is true, or `more` (when given). `rule` is asked once per tet over all calls (it must
  /// not change between calls); `more` is asked of every such leaf.
  /// Throws ResourceError (via check_allocation) before a pass that would not fit in memory.
  void refine(const RefineCriterion& rule, const RefineCriterion& more = nullptr, const ProgressFn& progress = nullptr);

  /// The green closure of the current tree, run to a fixed point, and its leaves emitted as red
  /// tets or green children.
  RedGreenMesh mesh(const ProgressFn& progress = nullptr);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Refines `coarse` (level-0 lattice tets forming a conforming mesh): level by level, every leaf
/// of level < max_level for which `refine` is true is red-refined; then the green closure runs to a
/// fixed point and the leaves are emitted as red tets or green children.
/// Precondition: the lattice coordinates can hold max_level refinements (bcc::BccLattice::levels).
/// Throws ResourceError (via check_allocation) before a refinement pass that would not fit in memory.
RedGreenMesh red_green_refine(std::vector<bcc::LatticeTet> coarse, int max_level, const RefineCriterion& refine,
                              const ProgressFn& progress = nullptr);

}  // namespace isotet
