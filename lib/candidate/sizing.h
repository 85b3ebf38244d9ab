// Error-bounded sizing of the candidate's boundary layer (issue 20): the spacing a surface point
// needs so that (a) the chord error of boundary triangles of edge h on a surface of largest
// |principal curvature| κ, the sagitta κ·h²/8, stays ≤ E, and (b) a thin part or a narrow gap of
// width T gets at least k tets across, h ≤ T/k:
//     h_req = min( sqrt(8E/κ), T_in/k, T_out/k ),
// κ = max(|κ1|, |κ2|) (saddles count by their larger |κ|, like a sphere of that curvature);
// T_in = 2 × the medial distance inward along the normal (the part's thickness), T_out the same
// outward (the gap's width). A tet's local finest level is then the coarsest level l in
// [min_level, levels] with h_l = h0·2^−l ≤ h_req (levels when even that is too coarse): the rule
// changes level only where the bound asks for it.
// Medial distance (the local feature size from the SDM): along the ray p + t·d from a surface
// point, s·Φ (s = −1 inward, +1 outward) grows like t until the ray meets the medial axis (the
// SDM's ridge); the first step where s·Φ < t − step marks it. Cost: t_max/step SDM evaluations.
// Units: world throughout; κ in 1/world. Pure functions: no state, no allocation, no throwing.
#pragma once
#include <Eigen/Core>
#include <functional>

namespace isotet {

/// Default k of h ≤ T/k: thin parts and gaps get at least this many finest edges across.
constexpr double kThicknessTets = 2.0;

/// min(sqrt(8E/κ), t_in/k, t_out/k) for thicknesses t_in, t_out (+inf: unbounded); +inf when
/// nothing bounds it (κ = 0 and infinite thicknesses). Precondition: E > 0, k > 0.
double required_spacing(double kappa_max, double thickness_in, double thickness_out, double max_error,
                        double thickness_tets = kThicknessTets);

/// Coarsest level l in [min_level, levels] with h0·2^−l ≤ h_req; `levels` if none is fine enough.
int level_for_spacing(double h0, double h_req, int min_level, int levels);

/// Medial distance from surface point p along the unit direction d: the t (a multiple of step,
/// less step/2) where sign·Φ(p + t·d) first falls below t − step; t_max if it never does within t_max.
/// sign = −1 marches inside (Φ < 0), +1 outside.
double medial_distance(const std::function<double(const Eigen::Vector3d&)>& phi, const Eigen::Vector3d& p,
                       const Eigen::Vector3d& d, int sign, double step, double t_max);

}  // namespace isotet
