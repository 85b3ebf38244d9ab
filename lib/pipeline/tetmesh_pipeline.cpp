#include "lib/pipeline/tetmesh_pipeline.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <utility>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"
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

}  // namespace

bool volume_is_mask(const Volume& volume, const TetmeshOptions& options) {
  if (options.label || options.threshold) return true;
  return volume.type != ScalarType::Float32 && volume.type != ScalarType::Float64;
}

namespace {

// What the fidelity figures compare the mesh with: the input surface, or (null) the SDM's zero level.
struct FidelityReference {
  const TriMesh* surface = nullptr;
  bool mask = false;  // the SDM is a mask's: the reference volume is its voxel volume
};

TetmeshResult mesh_sdm(Sdm sdm, const TetmeshOptions& options, const FidelityReference& reference) {
  check_options(options);
  sdm.validate(options.name);
  TetmeshResult result;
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
  if (result.input_kind.empty()) result.input_kind = "sdm";

  // Step 2: the candidate, sized to the target.
  auto start = Clock::now();
  CandidateBccOptions cand;
  cand.levels = options.levels;
  cand.curvature_threshold = options.curvature_threshold;
  cand.name = options.name;
  cand.progress = prefixed(options.progress, "candidate: ");
  cand.spacing = options.spacing;
  CandidateBccResult best;
  int trials = 0;
  const double given_error = options.max_error > 0 ? options.max_error : options.max_error_voxels * sdm.grid.min_spacing();
  if (given_error > 0) {
    cand.max_error = given_error;
    best = candidate_bcc(sdm, cand);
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
    const double h_f1 = error_bound_spacing(sdm, cand);
    double e = std::isfinite(h_f1) ? voxel * (h_f0 / h_f1) * (h_f0 / h_f1) : voxel;
    double best_error = INFINITY, best_e = e;
    double exponent = 1.25;  // tets ∝ E^-exponent: 1 for a surface layer (h² ∝ E), 1.5 for the volume
    double last_e = 0, last_tets = 0;
    for (trials = 1; trials <= options.size_trials; ++trials) {
      cand.max_error = e;
      CandidateBccResult trial = candidate_bcc(sdm, cand);
      const double got = double(trial.mesh.tets.size());
      const double error = std::abs(got / target - 1.0);
      log_line(options.log, format_line("candidate trial %.0f: max error %.5g -> %.0f tets (target %.0f)", trials, e, got, target));
      if (error < best_error) {
        best_error = error;
        best = std::move(trial);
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
    double h = std::ldexp(std::cbrt(12.0 * volume / target), cand.levels);
    // Not finer than finest tets of one voxel (thin objects: the band dominates, trials correct).
    h = std::max(h, std::pow(2.0, cand.levels) * sdm.grid.min_spacing());
    double best_error = INFINITY;
    double exponent = 2.5;  // tets ∝ h^-exponent: measured 2.7 on the dragon, 2.2-2.3 on the brain (1/h³ lattice, 1/h² layer)
    double last_h = 0, last_tets = 0;
    for (trials = 1; trials <= options.size_trials; ++trials) {
      cand.spacing = h;
      CandidateBccResult trial = candidate_bcc(sdm, cand);
      const double got = double(trial.mesh.tets.size());
      const double error = std::abs(got / target - 1.0);
      log_line(options.log, format_line("candidate trial %.0f: h %.5g -> %.0f tets (target %.0f)", trials, h, got, target));
      if (error < best_error) {
        best_error = error;
        best = std::move(trial);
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
    best = candidate_bcc(sdm, cand);
    trials = 1;
  }
  result.candidate_seconds = seconds_since(start);
  result.spacing = best.spacing;
  result.candidate_tets = best.mesh.tets.size();
  result.candidate_trials = trials;
  log_line(options.log, format_line("candidate: %.0f tets, h %.5g, %.0f trial(s), %.2f s", double(result.candidate_tets),
                                    best.spacing, double(trials), result.candidate_seconds));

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
  result.compress = compress(best.mesh, sdm, comp);
  result.mesh = std::move(result.compress.mesh);
  result.compress.mesh = TetMesh{};
  result.compress_seconds = seconds_since(start);
  log_line(options.log, format_line("compress: max |phi| %.4f voxel, mean %.4f voxel, %.0f iterations, %.2f s",
                                    result.compress.max_abs_phi_voxels, result.compress.mean_abs_phi_voxels,
                                    double(result.compress.iterations), result.compress_seconds));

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
  return mesh_sdm(std::move(sdm), options, {});
}

namespace {

// The rest of the chain for an SDM the pipeline computed itself (from a surface or a mask): log the
// SDM stage, mesh it, and record its kind and time.
TetmeshResult mesh_computed_sdm(Sdm sdm, Clock::time_point start, const char* input_kind,
                                const TetmeshOptions& options, const FidelityReference& reference) {
  const double sdm_seconds = seconds_since(start);
  log_line(options.log, format_line("sdm: %.0f x %.0f x %.0f samples, voxel %.5g", sdm.grid.size[0], sdm.grid.size[1],
                                    sdm.grid.size[2], sdm.grid.min_spacing()) +
                            format_line(", %.2f s", sdm_seconds));
  TetmeshResult result = mesh_sdm(std::move(sdm), options, reference);
  result.input_kind = input_kind;
  result.sdm_seconds = sdm_seconds;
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
  FidelityReference reference;
  reference.surface = &surface;
  return mesh_computed_sdm(sdm_from_mesh(surface, so), start, "surface", options, reference);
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
  FidelityReference reference;
  reference.mask = true;
  return mesh_computed_sdm(sdm_from_mask(volume, mo), start, "mask", options, reference);
}

}  // namespace isotet
