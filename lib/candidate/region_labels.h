// Region labels of a multi-label candidate: each tet of a candidate covering the union of the
// selected labels (candidate_bcc on the union's SDM) gets the label of its region, and the
// interfaces get the Molino et al. 2003 clean-up rules of the outer boundary (boundary_cleanup.h),
// so compression can move every interface vertex onto its interface without crushing a tet.
//  1. Region per tet: the label whose Φ is smallest at the tet's centroid (LabelFields::nearest).
//  2. Clean-up (at most 4 sweeps): per region r (its boundary: the faces between a tet of r and a tet
//     of another label or none) the rules (i) r's boundary is a closed manifold (every edge in 2 of
//     its faces, one disc of faces around each vertex); (ii) no tet whose four vertices are all on
//     region boundaries; (iii) no edge inside r (every tet around it labelled r, on no outer face)
//     joining two vertices on region boundaries. Each sweep: 2a. every (iii) edge is split at its
//     midpoint (each tet around it into two, same label; the new vertex lies inside one region),
//     which also fixes the (ii) tets having such an edge; 2b. what is left of (i) and (ii) is fixed by
//     relabelling every tet around one vertex to the region nearest it (a vertex off the outer
//     boundary first, then the most clearly inside one region: largest gap between its two smallest
//     Φ) and locking those tets, so the passes end. Relabelling alone cannot satisfy (ii)+(iii) on
//     both sides of a BCC staircase interface (docs/decisions.md#labels-edge-splits); hence the splits.
//     The result counts what is left (zero on every input of tetmesh_labels_test.cpp).
// Input: a conforming, positively oriented candidate (#V×3 world units, #T×4); fields: per label Φ.
// Output: mesh.tet_labels (#T label values), vertices/tets grown by the splits (cell_data copied
// from the split tet, point_data 0 at new vertices); the counts. A label thinner than the
// candidate's tets (e.g. one voxel) can end with no tet: listed in `empty_labels`.
// Throws InputError for an empty or non-conforming mesh (a face in three tets).
// Cost: O(#T log #T) per pass (faces and edges sorted); the fields evaluated once per tet and vertex.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "lib/core/progress.h"
#include "lib/core/tet_mesh.h"
#include "lib/numerics/label_fields.h"

namespace isotet {

struct RegionLabelsOptions {
  int max_rounds = 64;          ///< relabelling passes per sweep at most, ≥ 0
  std::string name = "labels";  ///< starts error messages
  LogFn log;                    ///< one line with the counts
};

/// Rule violations of a labelled mesh's regions (all zero after a clean-up that converged).
struct RegionViolations {
  std::size_t nonmanifold_edges = 0;       ///< (i): region boundary edges in 4+ of that region's faces
  std::size_t nonmanifold_vertices = 0;    ///< (i): region boundary vertices with 2+ discs of faces
  std::size_t boundary_vertex_tets = 0;    ///< (ii)
  std::size_t interior_boundary_edges = 0; ///< (iii)
  std::size_t total() const {
    return nonmanifold_edges + nonmanifold_vertices + boundary_vertex_tets + interior_boundary_edges;
  }
};

struct RegionLabelsResult {
  std::vector<int> labels;             ///< the fields' labels, in their order
  std::vector<std::size_t> tets;       ///< tets per label, same order
  std::vector<int> empty_labels;       ///< labels left with no tet
  std::size_t relabelled = 0;          ///< tet relabellings by the clean-up
  std::size_t split_edges = 0;         ///< edges split by the clean-up (rule iii)
  int rounds = 0;                      ///< relabelling passes
  std::size_t interface_faces = 0;     ///< faces between tets of different labels
  RegionViolations remaining;          ///< after the last pass
};

RegionLabelsResult assign_region_labels(TetMesh& candidate, const LabelFields& fields,
                                        const RegionLabelsOptions& options = {});

/// The one log line of a result ("regions: L labels, F interface faces, S edges split, ...").
std::string region_labels_summary(const RegionLabelsResult& result);

/// The violations of rules (i)-(iii) for mesh.tet_labels (#T) of a conforming mesh.
RegionViolations region_violations(const TetMesh& mesh);

}  // namespace isotet
