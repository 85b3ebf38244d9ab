#include "lib/pipeline/tetmesh_pipeline.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"
#include "lib/compress/interface_constraints.h"
#include "lib/features/boundary_classification.h"
#include "lib/sdm/sdm_from_mask.h"
#include "lib/sdm/sdm_from_mesh.h"

namespace isotet {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

ProgressFn prefixed(const ProgressFn& progress, const std::string& prefix) {
  if (!progress) return nullptr;
  return [progress, prefix](const std::string& stage, double fraction) { progress(prefix + stage, fraction); };
}

std::string format_line(const char* fmt, double a, double b = 0, double c = 0, double d = 0) {
  char line[256];
  std::snprintf(line, sizeof line, fmt, a, b, c, d);
  return line;
}

void check_options(const TetmeshOptions& options) {
  if (options.size_trials < 1) throw InputError(options.name + ": size_trials must be at least 1");
  if (!(options.size_tolerance > 0.0) || !std::isfinite(options.size_tolerance))
    throw InputError(options.name + ": size_tolerance must be positive");
  if (!(options.spacing >= 0.0) || !std::isfinite(options.spacing))
    throw InputError(options.name + ": the lattice spacing must be positive (or 0 for the default)");
  if (!(options.voxel_size >= 0.0) || !std::isfinite(options.voxel_size))
    throw InputError(options.name + ": the voxel size must be positive (or 0 for the default)");
  if (options.resolution < 0) throw InputError(options.name + ": the resolution must be positive (or 0 for the default)");
  if (options.feature_levels < 0) throw InputError(options.name + ": feature_levels must be 0 or more");
  for (double e : {options.max_error, options.max_error_voxels})
    if (!(e >= 0.0) || !std::isfinite(e)) throw InputError(options.name + ": the error bound must be a positive, finite number");
  if (options.max_error > 0 && options.max_error_voxels > 0)
    throw InputError(options.name + ": give the error bound in world units or in voxels, not both");
  if ((options.max_error > 0 || options.max_error_voxels > 0) && (options.spacing > 0 || options.target_tets > 0))
    throw InputError(options.name + ": the error bound sets the size: not with a spacing or a target tet count");
  if (options.target_tets > 0 && options.target_tets < 10)
    throw InputError(options.name + ": a target of fewer than 10 tets cannot be met");
}

// World volume of the SDM's inside: negative samples × voxel volume.
double inside_volume(const Sdm& sdm) {
  std::size_t inside = 0;
  for (double v : sdm.values) inside += v < 0.0;
  return double(inside) * std::abs(sdm.grid.index_to_world().determinant());
}

// An SDM grown so that its grid covers `points` plus `margin` samples (compress needs every
// vertex inside the grid). New samples take candidate_bcc's extension beyond the grid:
// max(Φ at the nearest old sample, 0) + the world distance to it, so an object cut by the grid
// border is closed there. Unchanged (no copy) when the points are inside already.
bool pad_to_cover(Sdm& sdm, const std::vector<Eigen::Vector3d>& points, int margin) {
  const Grid& g = sdm.grid;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi(g.size[0] - 1, g.size[1] - 1, g.size[2] - 1);
  const Eigen::Vector3d old_hi = hi;
  for (const auto& p : points) {
    const Eigen::Vector3d u = g.continuous_index(p);
    lo = lo.cwiseMin(u);
    hi = hi.cwiseMax(u);
  }
  std::array<int, 3> before{}, after{};
  bool grow = false;
  for (int a = 0; a < 3; ++a) {
    before[a] = lo[a] < 0 ? int(std::ceil(-lo[a])) + margin : 0;
    after[a] = hi[a] > old_hi[a] ? int(std::ceil(hi[a] - old_hi[a])) + margin : 0;
    grow |= before[a] > 0 || after[a] > 0;
  }
  if (!grow) return false;
  Sdm out;
  out.type = sdm.type;
  out.grid = g;
  for (int a = 0; a < 3; ++a) out.grid.size[a] = g.size[a] + before[a] + after[a];
  out.grid.origin = g.world(Eigen::Vector3d(-before[0], -before[1], -before[2]));
  check_allocation(double(out.grid.sample_count()), sizeof(double), "the padded SDM");
  out.values.resize(out.grid.sample_count());
  const Eigen::Matrix3d m = g.index_to_world();
#pragma omp parallel for schedule(static)
  for (int k = 0; k < out.grid.size[2]; ++k)
    for (int j = 0; j < out.grid.size[1]; ++j)
      for (int i = 0; i < out.grid.size[0]; ++i) {
        const int idx[3] = {i - before[0], j - before[1], k - before[2]};
        int c[3];
        Eigen::Vector3d d;
        for (int a = 0; a < 3; ++a) {
          c[a] = std::clamp(idx[a], 0, g.size[a] - 1);
          d[a] = idx[a] - c[a];
        }
        const double v = sdm.at(c[0], c[1], c[2]);
        out.at(i, j, k) = d.isZero() ? v : std::max(v, 0.0) + (m * d).norm();
      }
  sdm = std::move(out);
  return true;
}

// Feature curves of the input, logged; empty when options.features is off.
template <class Input, class Detect>
void detect_features(const Input& input, Detect detect, const TetmeshOptions& options, TetmeshResult& result) {
  if (!options.features) return;
  const auto start = Clock::now();
  FeatureCurveOptions fo = options.feature_options;
  fo.name = options.name;
  result.features = detect(input, fo);
  result.features_seconds = seconds_since(start);
  log_line(options.log, format_line("features: %.0f curves, %.0f corners", double(result.features.curves.size()),
                                    double(result.features.corners.size())) +
                            format_line(" (%.0f sharp, %.0f hole-rim, %.0f non-manifold edges), %.2f s",
                                        double(result.features.sharp_edges), double(result.features.hole_edges),
                                        double(result.features.nonmanifold_edges), result.features_seconds));
}

// Smallest angle (degrees) of a boundary face placed where the constraints put its vertices, below
// which its constraints are released (docs/decisions.md#features-flattening-angle).
constexpr double kFlatteningAngleDeg = 10.0;

// What the constraints of compress need from the features, shared by its two callbacks.
struct FeatureState {
  FeatureCurves features;
  const TriMesh* surface = nullptr;  // surface input: patches are its triangles
  Grid box;                          // volume input: the grid whose box cuts the object
  bool volume = false;
  BoundaryClassification classes;
  std::unique_ptr<PatchProjector> projector;
  std::vector<int> region_target;    // per region: input patch (surface) or box plane 2·axis + side (volume), −1 none
};

// Where the constraints put constrained vertex v from p: its corner, the closest point on its curve, on
// its input patch (surface) or its box plane (volume).
Eigen::Vector3d project_onto_feature(const FeatureState& state, int v, const Eigen::Vector3d& p) {
  const BoundaryClassification& k = state.classes;
  const int owner = k.owner[std::size_t(v)];
  switch (k.kind[std::size_t(v)]) {
    case BoundaryClassification::Corner:
      return state.features.corners[std::size_t(owner)];
    case BoundaryClassification::Curve: {
      const FeatureCurve& curve = state.features.curves[std::size_t(owner)];
      return closest_point_on_polyline(p, curve.points, curve.closed);
    }
    case BoundaryClassification::Patch: {
      const int target = state.region_target[std::size_t(owner)];
      if (!state.volume) return state.projector->closest(p, target);
      Eigen::Vector3d u = state.box.continuous_index(p);
      u[target / 2] = target % 2 ? state.box.size[std::size_t(target / 2)] - 1 : 0;
      return state.box.world(u);
    }
    default:
      return p;
  }
}

// BoundaryConstraints from the features (lib/features): corners stay on their corner, curve vertices
// on their polyline, patch vertices on their input patch's triangles (surface) or on the box plane
// of a cut face (volume; the object's own surface keeps the SDM's Φ = 0, clamped into the box). Curves
// the boundary cannot carry and vertices whose constraints would flatten a boundary face are left
// unconstrained (logged); a classification that throws leaves every vertex unconstrained.
std::shared_ptr<const BoundaryConstraints> feature_constraints(const FeatureCurves& features, const TriMesh* surface,
                                                               const Grid* box, const LogFn& log) {
  auto state = std::make_shared<FeatureState>();
  state->features = features;
  state->surface = surface;
  if (box) {
    state->box = *box;
    state->volume = true;
  }
  if (surface) state->projector = std::make_unique<PatchProjector>(*surface, features.triangle_patch);
  auto c = std::make_shared<BoundaryConstraints>();
  c->classify = [state, log](const TetMesh& mesh) {
    std::vector<signed char> constrained(mesh.vertices.size(), 0);
    try {
      state->classes = classify_boundary(mesh, state->features, state->surface);
    } catch (const InputError& e) {
      log_line(log, std::string("features: not used: ") + e.what());
      return constrained;
    }
    const BoundaryClassification& k = state->classes;
    state->region_target = k.region_patch;
    if (state->volume) {  // a region on a box plane: most of its vertices within max(½ voxel, h) of it
      // The candidate's boundary lies up to about one boundary edge h outside the surface, so the
      // cut faces' vertices lie that far past the box; with half a voxel alone the CT body's cut
      // faces were not recognised, and clamping their vertices into the box flattened the rim's
      // tets (docs/decisions.md#features-box-plane-reach).
      const Grid& g = state->box;
      std::vector<std::array<int, 7>> votes(std::size_t(k.regions), std::array<int, 7>{});
      for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
        if (k.kind[v] != BoundaryClassification::Patch) continue;
        const Eigen::Vector3d u = g.continuous_index(mesh.vertices[v]);
        int plane = 6;
        for (int a = 0; a < 3; ++a) {
          const double reach = std::max(0.5, k.spacing / g.spacing[a]);
          if (std::abs(u[a]) < reach) plane = 2 * a;
          if (std::abs(u[a] - (g.size[a] - 1)) < reach) plane = 2 * a + 1;
        }
        ++votes[std::size_t(k.owner[v])][std::size_t(plane)];
      }
      for (int r = 0; r < k.regions; ++r) {
        const auto& vr = votes[std::size_t(r)];
        int total = 0, best = 6;
        for (int p = 0; p < 7; ++p) {
          total += vr[std::size_t(p)];
          if (vr[std::size_t(p)] > vr[std::size_t(best)]) best = p;
        }
        state->region_target[std::size_t(r)] = best < 6 && vr[std::size_t(best)] * 5 >= total * 4 ? best : -1;
      }
    }
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      const auto kind = k.kind[v];
      if (kind == BoundaryClassification::Interior) continue;
      if (kind == BoundaryClassification::Patch && state->region_target[std::size_t(k.owner[v])] < 0) continue;
      constrained[v] = 1;
    }
    // Item 3 of issue 17: the faces the constraints would flatten release their vertices.
    const FeatureRelease released = release_flattening_constraints(
        mesh, k, [&](int v, const Eigen::Vector3d& p) { return project_onto_feature(*state, v, p); },
        kFlatteningAngleDeg, constrained);
    std::size_t counts[3] = {0, 0, 0};
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
      if (constrained[v]) ++counts[int(k.kind[v])];
    if (!k.skipped_curves.empty())
      log_line(log, format_line("features: %.0f curves not carried by the boundary (no chain found)",
                                double(k.skipped_curves.size())));
    log_line(log, format_line("features: %.0f boundary faces flattened by the constraints: %.0f vertices released",
                              double(released.flat_faces), double(released.released_vertices)));
    log_line(log, format_line("features: %.0f corner, %.0f curve and %.0f patch vertices constrained", double(counts[2]),
                              double(counts[1]), double(counts[0])) +
                      format_line(", %.0f regions", double(k.regions)));
    return constrained;
  };
  c->project = [state](int v, const Eigen::Vector3d& p) { return project_onto_feature(*state, v, p); };
  if (state->volume)
    c->confine = [state](const Eigen::Vector3d& p) -> Eigen::Vector3d {
      const Grid& g = state->box;
      Eigen::Vector3d u = g.continuous_index(p);
      for (int a = 0; a < 3; ++a) u[a] = std::clamp(u[a], 0.0, double(g.size[std::size_t(a)] - 1));
      return g.world(u);
    };
  return c;
}

}  // namespace

bool volume_is_mask(const Volume& volume, const TetmeshOptions& options) {
  if (options.label || options.threshold) return true;
  return volume.type != ScalarType::Float32 && volume.type != ScalarType::Float64;
}

namespace {

// What the fidelity figures compare the mesh with: the input surface, or (null) the SDM's zero level.
struct FidelityReference {
  const TriMesh* surface = nullptr;  // also the surface whose features compress keeps
  bool mask = false;  // the SDM is a mask's: the reference volume is its voxel volume
  std::shared_ptr<const LabelFields> regions;  // label volume: the regions' fields (tetmesh_from_labels)
  const Sdm* candidate_sdm = nullptr;  // the candidate's Φ when not the SDM's own (label volumes: interfaces too)
};

// Steps 2-4 into `result` (its features already detected by the caller).
TetmeshResult mesh_sdm(Sdm sdm, const TetmeshOptions& options, TetmeshResult result, const FidelityReference& reference) {
  const TriMesh* surface = reference.surface;
  const Grid box = sdm.grid;  // before any padding: the box that cuts a volume's object
  // The fidelity reference, taken before the SDM is padded for compression.
  TriMesh zero_level;
  QualityOptions q;
  if (options.quality && options.fidelity) {
    if (reference.surface) {
      q.reference = reference.surface;
    } else {
      zero_level = sdm_zero_level(sdm);
      if (!zero_level.triangles.empty()) {
        q.reference = &zero_level;
        q.reference_options.voxel_size = sdm.grid.min_spacing();
        if (reference.mask) q.reference_options.reference_volume = inside_volume(sdm);
      }
    }
  }
  // Step 2: the candidate, sized to the target.
  const Sdm& candidate_sdm = reference.candidate_sdm ? *reference.candidate_sdm : sdm;
  auto start = Clock::now();
  CandidateBccOptions cand;
  cand.levels = options.levels;
  cand.curvature_threshold = options.curvature_threshold;
  cand.name = options.name;
  cand.progress = prefixed(options.progress, "candidate: ");
  cand.spacing = options.spacing;
  // Surfaces with holes or non-manifold edges: their curves are detected, not yet used (a cap over a
  // hole has no input patch to project onto).
  const bool usable = !surface || (result.features.hole_edges == 0 && result.features.nonmanifold_edges == 0);
  const bool keep = options.features && options.keep_features && !result.features.empty() && usable;
  const double given_error = options.max_error > 0 ? options.max_error : options.max_error_voxels * sdm.grid.min_spacing();
  if (keep && surface && options.feature_levels > 0 && given_error == 0 && !options.error_sizing && options.curvature_threshold == 0 &&
      cand.levels > 0) {
    // Surface input: one level finer than the layer around the curves and corners (not for a
    // volume's box rims: docs/decisions.md#features-finer-near-curves).
    cand.levels += options.feature_levels;
    cand.feature_levels = options.feature_levels;
    cand.feature_points = result.features.corners;
    const double step = 0.5 * sdm.grid.min_spacing();
    for (const auto& curve : result.features.curves) {
      const std::size_t n = curve.points.size(), segments = curve.closed ? n : n - 1;
      for (std::size_t i = 0; i < segments; ++i) {
        const Eigen::Vector3d &a = curve.points[i], &b = curve.points[(i + 1) % n];
        const int steps = std::max(1, int(std::ceil((b - a).norm() / step)));
        for (int k = 0; k <= steps; ++k) cand.feature_points.push_back(a + (b - a) * (double(k) / steps));
      }
    }
  }
  CandidateBccResult best;
  int trials = 0;
  // A label volume's tets include the interface clean-up's edge splits (on the brain tissues 2.5×
  // the candidate's own): each sizing trial is labelled and counted as it will be meshed.
  RegionLabelsResult best_regions;
  bool best_labelled = false;
  RegionLabelsOptions region_options;
  region_options.name = options.name;
  auto trial_tets = [&](CandidateBccResult& trial, RegionLabelsResult& regions) {
    if (reference.regions) regions = assign_region_labels(trial.mesh, *reference.regions, region_options);
    return double(trial.mesh.tets.size());
  };
  if (given_error > 0) {
    cand.max_error = given_error;
    best = candidate_bcc(candidate_sdm, cand);
    trials = 1;
    result.max_error = given_error;
  } else if (options.target_tets > 0 && options.error_sizing && cand.levels > 0) {
    const double target = double(options.target_tets);
    const double volume = inside_volume(sdm);
    if (!(volume > 0.0)) throw InputError(options.name + ": the SDM has no inside (no negative sample)");
    // The uniform layer's first guess of the finest spacing, and the E that gives it.
    const double voxel = sdm.grid.min_spacing();
    const double h_f0 = std::max(std::cbrt(12.0 * volume / target), voxel);
    cand.max_error = voxel;
    const double h_f1 = error_bound_spacing(candidate_sdm, cand);
    double e = std::isfinite(h_f1) ? voxel * (h_f0 / h_f1) * (h_f0 / h_f1) : voxel;
    double best_error = INFINITY, best_e = e;
    double exponent = 1.25;  // tets ∝ E^-exponent: 1 for a surface layer (h² ∝ E), 1.5 for the volume
    double last_e = 0, last_tets = 0;
    for (trials = 1; trials <= options.size_trials; ++trials) {
      cand.max_error = e;
      CandidateBccResult trial = candidate_bcc(candidate_sdm, cand);
      RegionLabelsResult regions;
      const double got = trial_tets(trial, regions);
      const double error = std::abs(got / target - 1.0);
      log_line(options.log, format_line("candidate trial %.0f: max error %.5g -> %.0f tets (target %.0f)", trials, e, got, target));
      if (error < best_error) {
        best_error = error;
        best = std::move(trial);
        best_regions = std::move(regions);
        best_labelled = bool(reference.regions);
        best_e = e;
      }
      if (error <= options.size_tolerance) break;
      if (last_e > 0 && last_e != e && last_tets > 0 && got > 0 && last_tets != got)  // secant in log-log
        exponent = std::clamp(-std::log(got / last_tets) / std::log(e / last_e), 0.5, 2.5);
      last_e = e;
      last_tets = got;
      const double next = e * std::pow(got / target, 1.0 / exponent);
      if (next == e) break;
      e = next;
    }
    trials = std::min(trials, options.size_trials);
    result.max_error = best_e;
  } else if (options.target_tets > 0) {
    const double target = double(options.target_tets);
    const double volume = inside_volume(sdm);
    if (!(volume > 0.0)) throw InputError(options.name + ": the SDM has no inside (no negative sample)");
    // BCC: 12 tets per cube of side h. The candidate is at the finest level h/2^levels in a layer
    // several finest edges deep and coarser only deeper inside, so at mid sizes it is close to the
    // finest lattice over the whole volume (dragon, brain: within 10%).
    double h = std::ldexp(std::cbrt(12.0 * volume / target), cand.levels - cand.feature_levels);
    // Not finer than finest tets of one voxel (thin objects: the band dominates, trials correct).
    h = std::max(h, std::pow(2.0, cand.levels - cand.feature_levels) * sdm.grid.min_spacing());
    double best_error = INFINITY;
    double exponent = 2.5;  // tets ∝ h^-exponent: measured 2.7 on the dragon, 2.2-2.3 on the brain (1/h³ lattice, 1/h² layer)
    double last_h = 0, last_tets = 0;
    for (trials = 1; trials <= options.size_trials; ++trials) {
      cand.spacing = h;
      CandidateBccResult trial = candidate_bcc(candidate_sdm, cand);
      RegionLabelsResult regions;
      const double got = trial_tets(trial, regions);
      const double error = std::abs(got / target - 1.0);
      log_line(options.log, format_line("candidate trial %.0f: h %.5g -> %.0f tets (target %.0f)", trials, h, got, target));
      if (error < best_error) {
        best_error = error;
        best = std::move(trial);
        best_regions = std::move(regions);
        best_labelled = bool(reference.regions);
      }
      if (error <= options.size_tolerance) break;
      if (last_h > 0 && last_h != h && last_tets > 0 && got > 0 && last_tets != got)  // secant in log-log
        exponent = std::clamp(-std::log(got / last_tets) / std::log(h / last_h), 1.0, 3.0);
      last_h = h;
      last_tets = got;
      const double min_h = std::pow(2.0, cand.levels) * 0.5 * sdm.grid.min_spacing();
      const double next = std::max(h * std::pow(got / target, 1.0 / exponent), min_h);
      if (next == h) break;  // at the finest spacing the SDM supports
      h = next;
    }
    trials = std::min(trials, options.size_trials);
  } else {
    best = candidate_bcc(candidate_sdm, cand);
    trials = 1;
  }
  result.candidate_seconds = seconds_since(start);
  result.spacing = best.spacing;
  result.candidate_tets = best.mesh.tets.size();
  result.candidate_trials = trials;
  log_line(options.log, format_line("candidate: %.0f tets, h %.5g, %.0f trial(s), %.2f s", double(result.candidate_tets),
                                    best.spacing, double(trials), result.candidate_seconds));
  if (reference.regions) {  // a label volume: each tet's region, interfaces cleaned up
    if (best_labelled) {  // labelled by its sizing trial
      result.regions = std::move(best_regions);
      log_line(options.log, region_labels_summary(result.regions));
    } else {
      start = Clock::now();
      RegionLabelsOptions ro = region_options;
      ro.log = options.log;
      result.regions = assign_region_labels(best.mesh, *reference.regions, ro);
      result.candidate_seconds += seconds_since(start);
    }
  }

  // Step 3: compression (on an SDM grown to cover the candidate when the object meets the border).
  start = Clock::now();
  if (pad_to_cover(sdm, best.mesh.vertices, 3))
    log_line(options.log, format_line("sdm padded to %.0f x %.0f x %.0f samples to cover the candidate",
                                      sdm.grid.size[0], sdm.grid.size[1], sdm.grid.size[2]));
  CompressOptions comp;
  comp.measure = options.measure;
  comp.gamma = options.gamma;
  comp.mesh_name = options.name + " (candidate)";
  comp.sdm_name = options.name + " (SDM)";
  comp.progress = prefixed(options.progress, "");
  if (options.features && options.keep_features && !result.features.empty() && !usable)
    log_line(options.log, "features: not used for meshing (the surface has holes or non-manifold edges)");
  if (keep)
    comp.constraints = feature_constraints(result.features, surface, surface ? nullptr : &box, options.log);
  if (reference.regions) comp.constraints = interface_constraints(reference.regions, options.log);
  result.compress = compress(best.mesh, sdm, comp);
  result.mesh = std::move(result.compress.mesh);
  result.compress.mesh = TetMesh{};
  result.compress_seconds = seconds_since(start);
  log_line(options.log, format_line("compress: max |phi| %.4f voxel, mean %.4f voxel, %.0f iterations, %.2f s",
                                    result.compress.max_abs_phi_voxels, result.compress.mean_abs_phi_voxels,
                                    double(result.compress.iterations), result.compress_seconds));
  const WorstTetSmoothingResult& smoothing = result.compress.smoothing;
  if (smoothing.sweeps > 0)
    log_line(options.log, format_line("compress: worst-tet smoothing MiDA %.2f -> %.2f deg, MaDA %.2f -> %.2f deg",
                                      smoothing.min_dihedral_before, smoothing.min_dihedral_after,
                                      smoothing.max_dihedral_before, smoothing.max_dihedral_after) +
                              format_line(" (%.0f sweeps, %.0f joint rounds), %.2f s", double(smoothing.sweeps),
                                          double(smoothing.joint_rounds), smoothing.seconds));

  // Step 4: quality.
  if (options.quality) {
    start = Clock::now();
    q.sdm = &sdm;
    q.progress = prefixed(options.progress, "quality: ");
    result.quality = compute_quality(result.mesh, q);
    result.quality_seconds = seconds_since(start);
  }
  result.sdm = std::move(sdm);
  return result;
}

}  // namespace

TetmeshResult tetmesh_from_sdm(Sdm sdm, const TetmeshOptions& options) {
  check_options(options);
  sdm.validate(options.name);
  TetmeshResult result;
  result.input_kind = "sdm";
  detect_features(sdm, feature_curves_of_sdm, options, result);
  return mesh_sdm(std::move(sdm), options, std::move(result), {});
}

namespace {

// The start of the result for an SDM the pipeline computed itself (from a surface or a mask): its
// kind and time, logged.
TetmeshResult computed_sdm_result(const Sdm& sdm, Clock::time_point start, const char* input_kind,
                                  const TetmeshOptions& options) {
  TetmeshResult result;
  result.input_kind = input_kind;
  result.sdm_seconds = seconds_since(start);
  log_line(options.log, format_line("sdm: %.0f x %.0f x %.0f samples, voxel %.5g", sdm.grid.size[0], sdm.grid.size[1],
                                    sdm.grid.size[2], sdm.grid.min_spacing()) +
                            format_line(", %.2f s", result.sdm_seconds));
  sdm.validate(options.name);
  return result;
}

}  // namespace

TetmeshResult tetmesh_from_surface(const TriMesh& surface, const TetmeshOptions& options) {
  check_options(options);
  if (options.label || options.threshold || options.largest_component)
    throw InputError(options.name + ": --label, --threshold and --largest-component apply to volume inputs, not to a surface");
  const auto start = Clock::now();
  SdmFromMeshOptions so;
  so.voxel_size = options.voxel_size;
  so.resolution = options.resolution > 0 ? options.resolution : 128;
  if (options.resolution == 0 && options.voxel_size == 0.0 && options.target_tets > 0)
    so.resolution = std::clamp(int(std::lround(2.5 * std::cbrt(double(options.target_tets)))), 48, 320);
  so.name = options.name;
  so.progress = prefixed(options.progress, "sdm: ");
  Sdm sdm = sdm_from_mesh(surface, so);
  TetmeshResult result = computed_sdm_result(sdm, start, "surface", options);
  detect_features(surface, feature_curves_of_surface, options, result);
  FidelityReference reference;
  reference.surface = &surface;
  return mesh_sdm(std::move(sdm), options, std::move(result), reference);
}

TetmeshResult tetmesh_from_volume(const Volume& volume, const TetmeshOptions& options) {
  check_options(options);
  if (!volume_is_mask(volume, options)) {
    if (options.largest_component)
      throw InputError(options.name + ": --largest-component applies to a mask (an integer volume, or --label/--threshold), not to an SDM");
    TetmeshResult result = tetmesh_from_sdm(volume, options);
    result.input_kind = "sdm";
    return result;
  }
  const auto start = Clock::now();
  SdmFromMaskOptions mo;
  mo.label = options.label;
  mo.threshold = options.threshold;
  mo.largest_component = options.largest_component;
  mo.name = options.name;
  mo.progress = prefixed(options.progress, "sdm: ");
  Sdm sdm = sdm_from_mask(volume, mo);
  TetmeshResult result = computed_sdm_result(sdm, start, "mask", options);
  detect_features(sdm, feature_curves_of_sdm, options, result);
  FidelityReference reference;
  reference.mask = true;
  return mesh_sdm(std::move(sdm), options, std::move(result), reference);
}

TetmeshResult tetmesh_from_labels(const Volume& volume, const TetmeshOptions& options) {
  check_options(options);
  if (options.label || options.threshold || options.largest_component)
    throw InputError(options.name + ": --label, --threshold and --largest-component do not apply with --labels");
  const auto start = Clock::now();
  // Step 1: per label its SDM on its box, and the union's SDM (the candidate's and the outer
  // boundary's Φ: a mask of the selected labels, so the single-region code path meshes it).
  SdmFromLabelsOptions lo;
  lo.selection = options.regions;
  lo.margin = 4;  // a vertex near an interface is within a finest tet (≤ 2 voxels by default) of both labels
  lo.name = options.name;
  lo.log = options.log;
  lo.progress = prefixed(options.progress, "sdm: ");
  SdmFromLabelsResult labels = sdm_from_labels(volume, lo);
  std::vector<int> label_values;
  std::vector<const Sdm*> sdms;
  std::vector<std::size_t> voxels;
  for (const LabelRegion& r : labels.regions) {
    label_values.push_back(r.label);
    sdms.push_back(&r.sdm);
    voxels.push_back(r.voxels);
  }
  const MergedLabels mapped(options.regions);
  std::vector<int> sorted_labels = label_values;
  std::sort(sorted_labels.begin(), sorted_labels.end());
  Volume mask;
  mask.type = ScalarType::UInt8;
  mask.grid = volume.grid;
  mask.values.resize(volume.values.size());
  for (std::size_t i = 0; i < volume.values.size(); ++i) {
    mask.values[i] = std::binary_search(sorted_labels.begin(), sorted_labels.end(), mapped(volume.values[i])) ? 1.0 : 0.0;
  }
  SdmFromMaskOptions mo;
  mo.label = 1.0;
  mo.name = options.name + " (union of the labels)";
  Sdm sdm = sdm_from_mask(mask, mo);
  auto fields = std::make_shared<LabelFields>(label_values, sdms);
  // The candidate's Φ: zero on the outer boundary and on every interface, so that red-green
  // refinement puts its boundary layer along the interfaces too (the union's alone leaves them in
  // the coarse interior, where junction vertices cannot reach their curves without crushing tets):
  // max(Φ_union, −(Φ_second − Φ_first)/2), half the gap between the two nearest labels' distances
  // being the distance to their interface where both are true distances.
  Sdm candidate_sdm = sdm;
  {
    const Grid& g = sdm.grid;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < g.size[2]; ++k)
      for (int j = 0; j < g.size[1]; ++j)
        for (int i = 0; i < g.size[0]; ++i) {
          double gap = 0;
          fields->nearest(g.world(Eigen::Vector3d(i, j, k)), &gap);
          double& phi = candidate_sdm.at(i, j, k);
          phi = std::max(phi, -0.5 * gap);
        }
  }
  TetmeshResult result = computed_sdm_result(sdm, start, "labels", options);
  result.region_voxels = voxels;
  TetmeshOptions o = options;
  o.features = false;
  o.keep_features = false;
  FidelityReference reference;
  reference.mask = true;
  reference.regions = fields;
  reference.candidate_sdm = &candidate_sdm;
  return mesh_sdm(std::move(sdm), o, std::move(result), reference);
}

}  // namespace isotet
