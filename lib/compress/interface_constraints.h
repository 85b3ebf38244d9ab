// Interface constraints: the BoundaryConstraints (compress.h) that move a multi-label mesh's
// vertices onto the interfaces between its regions (issue 18). With Φ_l the signed distance of
// label l (lib/numerics/label_fields.h) and R(v) the labels of the tets around vertex v, a vertex is
//   interior of one region (|R| = 1, off the outer boundary): free, as without constraints;
//   on the outer boundary of one region (|R| = 1): unconstrained, onto Φ = 0 of compress's SDM
//     (the union's) as without labels;
//   on an interface (|R| = 2, off the outer boundary): onto Φ_a − Φ_b = 0;
//   on a junction (|R| ≥ 3, or |R| ≥ 2 on the outer boundary: the background counts as a region):
//     onto the intersection of Φ_a − Φ_r = 0 for every other r ∈ R (a = the smallest label) and
//     Φ_a = 0 on the outer boundary: a junction curve (2 equations) or point (3).
// The fidelity term of compress for a constrained vertex is w·Σ f²/h² (`residual`, with its exact
// gradient; Σ f² ≈ 4·distance² on an interface), so the continuation rounds (w up to 1000) and the
// sliding solve pull it onto its interface or junction as they pull boundary vertices onto Φ = 0.
// It is not snapped afterwards (`project` keeps it where it is): snapping crushed the tets around
// junctions (MiDA 18.5° -> 10.5° on a 3-label box; docs/decisions.md#labels-no-snap); it is held in
// the relaxation. Worst-tet smoothing moves it with `slide`: along its interface or junction curve
// at its present offsets f (Gauss–Newton onto f = f(start), minimum-norm steps; a junction point
// stays; docs/decisions.md#smoothing-constrained-vertices). An evaluation costs |R| B-spline
// evaluations per constrained vertex; a slide a few evaluations.
// Input: fields (shared, kept alive by the constraints); classify() needs mesh.tet_labels (#T) holding
// fields' labels. Throws InputError from classify for missing labels or a label the fields lack.
// Cost: classify O(#T log #T); see above per evaluation.
#pragma once
#include <cstddef>
#include <memory>

#include "lib/compress/compress.h"
#include "lib/core/progress.h"
#include "lib/numerics/label_fields.h"

namespace isotet {

/// Counts of the last classify() call, for logs and tests.
struct InterfaceClassification {
  std::size_t interface_vertices = 0;  ///< |R| = 2, off the outer boundary
  std::size_t junction_vertices = 0;   ///< |R| ≥ 3, or |R| ≥ 2 on the outer boundary
};

/// The constraints; `counts` (optional) receives the classification's counts.
std::shared_ptr<const BoundaryConstraints> interface_constraints(std::shared_ptr<const LabelFields> fields,
                                                                 const LogFn& log = nullptr,
                                                                 std::shared_ptr<InterfaceClassification> counts = nullptr);

}  // namespace isotet
