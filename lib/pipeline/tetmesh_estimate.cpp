#include "lib/pipeline/tetmesh_estimate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet {

namespace {

constexpr int kSdmPadding = 16;  // SdmFromMeshOptions::padding, which tetmesh_from_surface keeps

// Candidate tets and the supported maximum from the inside volume and the SDM voxel.
void finish(TetmeshEstimate& e, const TetmeshOptions& options) {
  const double hf_default = 2.0 * e.voxel;  // candidate_bcc: h = 2^levels · 2 · voxel
  const double hf = options.spacing > 0 ? options.spacing / std::ldexp(1.0, options.levels) : hf_default;
  e.candidate_tets = options.target_tets > 0 ? double(options.target_tets) : 12.0 * e.inside_volume / (hf * hf * hf);
  const double half = 0.5 * e.voxel;
  e.max_tets = 12.0 * e.inside_volume / (half * half * half);
  e.bytes = e.sdm_samples * kSdmBytesPerSample + e.candidate_tets * kBytesPerTet;
}

std::string gib(double bytes) {
  char text[32];
  const double g = bytes / double(1ull << 30);
  std::snprintf(text, sizeof text, g >= 100 ? "%.0f GiB" : "%.3g GiB", g);
  return text;
}

std::string count(double n) {
  char text[32];
  if (n < 1e6)
    std::snprintf(text, sizeof text, "%.0f", n);
  else
    std::snprintf(text, sizeof text, "%.3g", n);
  return text;
}

}  // namespace

TetmeshEstimate estimate_tetmesh(const TriMesh& surface, const TetmeshOptions& options) {
  TetmeshEstimate e;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  double six_volume = 0;
  for (const auto& t : surface.triangles) {
    const Eigen::Vector3d& a = surface.vertices[std::size_t(t[0])];
    const Eigen::Vector3d& b = surface.vertices[std::size_t(t[1])];
    const Eigen::Vector3d& c = surface.vertices[std::size_t(t[2])];
    lo = lo.cwiseMin(a).cwiseMin(b).cwiseMin(c);
    hi = hi.cwiseMax(a).cwiseMax(b).cwiseMax(c);
    six_volume += a.dot(b.cross(c));
  }
  const double extent = surface.triangles.empty() ? 0.0 : (hi - lo).maxCoeff();
  // tetmesh_from_surface's resolution rule (kept in step with lib/pipeline/tetmesh_pipeline.cpp).
  int resolution = options.resolution > 0 ? options.resolution : 128;
  if (options.resolution == 0 && options.voxel_size == 0.0 && options.target_tets > 0)
    resolution = std::clamp(int(std::lround(2.5 * std::cbrt(double(options.target_tets)))), 48, 320);
  e.resolution = options.voxel_size > 0 ? 0 : resolution;
  e.voxel = options.voxel_size > 0 ? options.voxel_size : extent / resolution;
  e.sdm_samples = 1;
  for (int axis = 0; axis < 3; ++axis) {
    const double cells = e.voxel > 0 ? std::max(0.0, std::ceil((hi[axis] - lo[axis]) / e.voxel - 1e-9)) : 0.0;
    e.sdm_size[std::size_t(axis)] = cells + 1 + 2.0 * kSdmPadding;
    e.sdm_samples *= e.sdm_size[std::size_t(axis)];
  }
  e.inside_volume = std::abs(six_volume) / 6.0;
  if (!(e.voxel > 0) || !std::isfinite(e.voxel)) {  // degenerate: leave the stages to say why
    e.voxel = 0;
    return e;
  }
  finish(e, options);
  return e;
}

TetmeshEstimate estimate_tetmesh(const Volume& volume, const TetmeshOptions& options) {
  TetmeshEstimate e;
  const Grid& g = volume.grid;
  e.sdm_samples = 1;
  for (int axis = 0; axis < 3; ++axis) {
    e.sdm_size[std::size_t(axis)] = g.size[std::size_t(axis)];
    e.sdm_samples *= g.size[std::size_t(axis)];
  }
  e.voxel = g.spacing.minCoeff();
  const bool mask = volume_is_mask(volume, options);
  std::size_t inside = 0;
  for (const double v : volume.values) {
    if (!mask)
      inside += v < 0.0;
    else if (options.label)
      inside += v == *options.label;
    else if (options.threshold)
      inside += v >= *options.threshold;
    else
      inside += v != 0.0;
  }
  e.inside_volume = double(inside) * std::abs(g.spacing.prod());
  if (!(e.voxel > 0) || !std::isfinite(e.voxel)) {
    e.voxel = 0;
    return e;
  }
  finish(e, options);
  return e;
}

void check_tetmesh_estimate(const TetmeshEstimate& e, const TetmeshOptions& options) {
  if (e.voxel <= 0) return;
  const std::string sdm = count(e.sdm_size[0]) + "x" + count(e.sdm_size[1]) + "x" + count(e.sdm_size[2]);
  const double limit = double(memory_limit_bytes());
  if (e.bytes > limit)
    throw ResourceError(options.name + ": this request needs about " + gib(e.bytes) + " (about " + count(e.candidate_tets) +
                        " tets at ~" + count(kBytesPerTet) + " bytes each, SDM " + sdm + "), more than the " + gib(limit) +
                        " allowed (ISOTET_MEMORY_LIMIT); ask fewer --tets or a coarser --spacing");
  if (options.target_tets > 0 && double(options.target_tets) > e.max_tets) {
    char voxel[32];
    std::snprintf(voxel, sizeof voxel, "%.3g", e.voxel);
    const std::string grid = e.resolution > 0 ? "SDM at --resolution " + std::to_string(e.resolution) + " (voxel " + voxel + ")"
                                              : "SDM's voxel " + std::string(voxel);
    throw InputError(options.name + ": --tets " + std::to_string(options.target_tets) + " is more than the " + grid +
                     " supports: at most about " + count(e.max_tets) + " tets (finest tets not below half a voxel)" +
                     (e.resolution > 0 ? "; give a larger --resolution or a smaller --voxel, or fewer --tets"
                                       : "; ask fewer --tets"));
  }
}

}  // namespace isotet
