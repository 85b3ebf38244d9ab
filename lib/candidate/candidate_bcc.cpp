#include "lib/candidate/candidate_bcc.h"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>

#include "lib/candidate/bcc_lattice.h"
#include "lib/candidate/boundary_cleanup.h"
#include "lib/numerics/bspline.h"
#include "lib/core/error.h"
#include "lib/core/huge_pages.h"
#include "lib/core/memory_limit.h"
#include "lib/candidate/red_green_refine.h"
#include "lib/candidate/sizing.h"

namespace isotet {

namespace {

constexpr int kMaxLevels = 10;
constexpr int kMarginCells = 5;     // lattice cells added around the SDM box on every side
constexpr double kBandSpacings = 4; // coarse tets farther than this many h outside are never built

// Φ anywhere: trilinear inside the grid; beyond it, max(Φ at the nearest grid point, 0) plus the
// distance to the grid box.
class SdmField {
 public:
  explicit SdmField(const Sdm& sdm)
      : sdm_(sdm), to_world_(sdm.grid.index_to_world()), to_index_(to_world_.inverse()) {}

  double value(const Eigen::Vector3d& world) const {
    const Eigen::Vector3d index = to_index_ * (world - sdm_.grid.origin);
    Eigen::Vector3d clamped;
    for (int a = 0; a < 3; ++a) clamped[a] = std::clamp(index[a], 0.0, double(sdm_.grid.size[a] - 1));
    const double inside = trilinear(clamped);
    const double outside = (to_world_ * (index - clamped)).norm();
    return outside > 0 ? std::max(inside, 0.0) + outside : inside;
  }

  // Largest |principal curvature| of the level set near `world` (surface_curvatures).
  double surface_curvature(const Eigen::Vector3d& world) const {
    return spline_ ? surface_curvatures(*spline_, world).max_abs : 0.0;
  }
  /// Builds the B-spline behind surface_curvature (prefiltering costs O(samples)).
  void enable_curvature() { spline_ = std::make_unique<BsplineVolume>(sdm_); }

  // The spacing the error-bounded rule asks for near `world` (sizing.h): κ_max at the projected
  // point and the medial distances inward and outward along the normal there, marched in voxel
  // steps up to t_max; on the medial axis itself (|∇Φ| < 1/2), 2|Φ| is the width.
  double required_spacing_at(const Eigen::Vector3d& world, double max_error, double k, double t_max,
                             bool thickness = true) const {
    Eigen::Vector3d g;
    const double phi0 = spline_->value_and_gradient(world, g);
    const double g2 = g.squaredNorm();
    // |∇Φ| well below 1: `world` is on the medial axis (a ridge of Φ), where the part (or the gap)
    // is 2|Φ| wide; its projection would be unreliable.
    if (!(g2 > 0.25)) {
      const double width = thickness ? 2 * std::abs(phi0) : INFINITY;
      return required_spacing(0.0, phi0 < 0 ? width : INFINITY, phi0 < 0 ? INFINITY : width, max_error, k);
    }
    const Eigen::Vector3d p = world - phi0 * g / g2, n = g / std::sqrt(g2);
    const double kappa = surface_curvatures(*spline_, world).max_abs;
    if (!thickness) return required_spacing(kappa, INFINITY, INFINITY, max_error, k);
    const double step = sdm_.grid.min_spacing();
    const std::function<double(const Eigen::Vector3d&)> phi = [this](const Eigen::Vector3d& x) { return value(x); };
    const double t_in = 2 * medial_distance(phi, p, -n, -1, step, t_max);
    const double t_out = 2 * medial_distance(phi, p, n, +1, step, t_max);
    return required_spacing(kappa, t_in >= 2 * t_max ? INFINITY : t_in, t_out >= 2 * t_max ? INFINITY : t_out,
                            max_error, k);
  }

 private:
  double trilinear(const Eigen::Vector3d& p) const {
    const auto& size = sdm_.grid.size;
    int i0[3];
    double w[3];
    for (int a = 0; a < 3; ++a) {
      i0[a] = std::min(int(std::floor(p[a])), std::max(size[a] - 2, 0));
      w[a] = size[a] > 1 ? p[a] - i0[a] : 0.0;
    }
    double sum = 0;
    for (int c = 0; c < 8; ++c) {
      int idx[3];
      double weight = 1;
      for (int a = 0; a < 3; ++a) {
        const int bit = (c >> a) & 1;
        idx[a] = std::min(i0[a] + bit, size[a] - 1);
        weight *= bit ? w[a] : 1 - w[a];
      }
      if (weight != 0) sum += weight * sdm_.at(idx[0], idx[1], idx[2]);
    }
    return sum;
  }

  const Sdm& sdm_;
  Eigen::Matrix3d to_world_, to_index_;
  std::unique_ptr<BsplineVolume> spline_;
};

double seconds_since(std::chrono::steady_clock::time_point& start) {
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - start).count();
  start = now;
  return s;
}

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, format, a, b, c);
  return buffer;
}

// Step 0: arguments and the SDM.
void check_input(const Sdm& sdm, const CandidateBccOptions& o) {
  sdm.validate(o.name);
  if (!(std::isfinite(o.spacing) && o.spacing >= 0)) throw InputError(o.name + ": spacing must be a positive number");
  if (o.cells < 0) throw InputError(o.name + ": cells must be positive");
  if (o.levels < 0 || o.levels > kMaxLevels)
    throw InputError(o.name + ": levels must be in 0.." + std::to_string(kMaxLevels));
  if (!(std::isfinite(o.curvature_threshold) && o.curvature_threshold >= 0))
    throw InputError(o.name + ": the curvature threshold must be a non-negative number");
  if (!(std::isfinite(o.max_error) && o.max_error >= 0))
    throw InputError(o.name + ": the error bound must be a positive, finite number (or 0 for none)");
  if (!(std::isfinite(o.thickness_tets) && o.thickness_tets > 0))
    throw InputError(o.name + ": the tets across a thin part (k) must be a positive number");
  if (!(std::isfinite(o.boundary_layer) && o.boundary_layer >= 0 && std::isfinite(o.outside_layer) && o.outside_layer >= 0))
    throw InputError(o.name + ": the boundary layer width must be a non-negative number");
  if (o.feature_levels < 0 || o.feature_levels > o.levels)
    throw InputError(o.name + ": feature_levels must be in 0..levels");
  for (const auto& p : o.feature_points)
    if (!p.allFinite()) throw InputError(o.name + ": a feature point is not finite");
  if (std::none_of(sdm.values.begin(), sdm.values.end(), [](double v) { return v < 0; }))
    throw InputError(o.name + ": the SDM has no negative sample, so nothing is inside");
}

// Step 1: where the lattice goes and how fine it is.
bcc::BccLattice place_lattice(const Sdm& sdm, const CandidateBccOptions& o, double error_spacing) {
  const auto [lo, hi] = sdm.grid.world_bounds();
  const Eigen::Vector3d extent = hi - lo;
  double h = o.spacing;
  if (h == 0 && o.cells == 0 && error_spacing > 0)
    h = std::ldexp(std::max(error_spacing, 0.5 * sdm.grid.min_spacing()), o.levels);
  if (h == 0 && o.cells > 0) h = std::max(extent.maxCoeff(), sdm.grid.min_spacing()) / o.cells;
  if (h == 0) h = std::ldexp(2.0 * sdm.grid.min_spacing(), o.levels);
  bcc::BccLattice lattice;
  lattice.levels = o.levels;
  lattice.unit = h / double(lattice.coarse_step());
  double cells[3];
  for (int a = 0; a < 3; ++a) cells[a] = std::ceil(extent[a] / h - 1e-9) + 2 * kMarginCells;
  const double coords = std::max({cells[0], cells[1], cells[2]}) * double(lattice.coarse_step());
  if (!(coords < double(bcc::kCoordLimit)))
    throw ResourceError(o.name + ": " + fmt("a lattice of %.0f cells refined %.0f times", std::max({cells[0], cells[1], cells[2]}), o.levels) +
                        " exceeds the 2^21 lattice points per axis this implementation holds (use a larger spacing or fewer levels)");
  for (int a = 0; a < 3; ++a) lattice.cells[a] = int(cells[a]);
  lattice.origin = lo - Eigen::Vector3d::Constant(kMarginCells * h);
  check_allocation(bcc::coarse_tet_count(lattice), double(sizeof(bcc::LatticeTet)),
                   o.name + ": " + fmt("the BCC lattice at spacing %g (%.0f coarse tets)", h, bcc::coarse_tet_count(lattice)));
  check_allocation((cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1) * 2, sizeof(double),
                   o.name + ": " + fmt("the lattice node values at spacing %g", h));
  return lattice;
}

// Step 1b: the coarse tets within the band around the object.
std::vector<bcc::LatticeTet> coarse_band(const bcc::BccLattice& lattice, const SdmField& field) {
  const std::int64_t step = lattice.coarse_step(), half = step / 2;
  const int nx = lattice.cells[0], ny = lattice.cells[1], nz = lattice.cells[2];
  // Φ at the corners ((n+1)^3) and centres (n^3) of the coarse cubes.
  std::vector<double> corner(std::size_t(nx + 1) * (ny + 1) * (nz + 1)), centre(std::size_t(nx) * ny * nz);
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        corner[std::size_t(i) + std::size_t(nx + 1) * (std::size_t(j) + std::size_t(ny + 1) * k)] =
            field.value(lattice.world(bcc::pack(i * step, j * step, k * step)));
        if (i < nx && j < ny && k < nz)
          centre[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k)] =
              field.value(lattice.world(bcc::pack(i * step + half, j * step + half, k * step + half)));
      }
  auto phi = [&](bcc::PointKey key) {
    const auto p = bcc::unpack(key);
    if (p[0] % step == 0)
      return corner[std::size_t(p[0] / step) + std::size_t(nx + 1) * (std::size_t(p[1] / step) + std::size_t(ny + 1) * (p[2] / step))];
    return centre[std::size_t(p[0] / step) + std::size_t(nx) * (std::size_t(p[1] / step) + std::size_t(ny) * (p[2] / step))];
  };
  const double band = kBandSpacings * lattice.spacing();
  return bcc::coarse_tets(lattice, [&](const bcc::LatticeTet& t) {
    return std::min({phi(t.v[0]), phi(t.v[1]), phi(t.v[2]), phi(t.v[3])}) < band;
  });
}

// Step 5's requests: points (world coordinates) with the level the tets holding them
// must reach, bucketed by coarse cell.
class ForcedRefinement {
 public:
  explicit ForcedRefinement(double cell) : cell_(cell) {}
  void add(const Eigen::Vector3d& point, int level) { cells_[cell_of(point)].push_back({point, level}); }
  /// Highest level asked for at a point of the box [lo, hi] (-1: none).
  int level_in(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const {
    int best = -1;
    const auto first = cell_of(lo), last = cell_of(hi);
    for (int i = first[0]; i <= last[0]; ++i)
      for (int j = first[1]; j <= last[1]; ++j)
        for (int k = first[2]; k <= last[2]; ++k) {
          const auto it = cells_.find({i, j, k});
          if (it == cells_.end()) continue;
          for (const auto& [point, level] : it->second)
            if ((point.array() >= lo.array()).all() && (point.array() <= hi.array()).all()) best = std::max(best, level);
        }
    return best;
  }

 private:
  std::array<int, 3> cell_of(const Eigen::Vector3d& p) const {
    return {int(std::floor(p.x() / cell_)), int(std::floor(p.y() / cell_)), int(std::floor(p.z() / cell_))};
  }
  double cell_;
  std::map<std::array<int, 3>, std::vector<std::pair<Eigen::Vector3d, int>>> cells_;
};

// Step 2's sizing rule: refine a tet below the local finest level that comes within the boundary
// layer of the surface.
// `features`: feature_points at level `levels` (used with feature_levels > 0 on the uniform layer).
RefineCriterion sizing_rule(const bcc::BccLattice& lattice, const SdmField& field, const CandidateBccOptions& o,
                            const ForcedRefinement& features) {
  const bool error_bound = !o.uniform && o.max_error > 0 && o.levels > 0;
  const bool curvature = !error_bound && !o.uniform && o.curvature_threshold > 0 && o.levels > 0;
  const bool near_features = o.feature_levels > 0 && !o.feature_points.empty();
  return [&lattice, &field, &o, &features, curvature, error_bound, near_features](const bcc::LatticeTet& t) {
    Eigen::Vector3d x[4];
    double phi[4], reach[4] = {0, 0, 0, 0};
    for (int k = 0; k < 4; ++k) {
      x[k] = lattice.world(t.v[k]);
      phi[k] = field.value(x[k]);
    }
    for (int k = 0; k < 4; ++k)
      for (int m = k + 1; m < 4; ++m) {
        const double d = (x[k] - x[m]).norm();
        reach[k] = std::max(reach[k], d);
        reach[m] = std::max(reach[m], d);
      }
    // Whether the tet comes within the layer of a local finest level: not when the whole tet is
    // deeper inside than `inside`, or farther outside than `outside`.
    auto in_layer = [&](int finest) {
      const double h_finest = std::ldexp(lattice.spacing(), -finest);
      const double inside = o.boundary_layer * h_finest, outside = o.outside_layer * h_finest;
      for (int k = 0; k < 4; ++k)
        if (-phi[k] >= inside + reach[k] || phi[k] >= outside + reach[k]) return false;
      return true;
    };
    if (error_bound) {  // lib/candidate/sizing.h; thickness matters only up to k·h at the coarsest layer level
      const int min_level = std::clamp(o.layer_min_level, 0, o.levels);
      if (t.level >= o.levels || !in_layer(min_level)) return false;
      const double t_max = 0.5 * o.thickness_tets * std::ldexp(lattice.spacing(), -min_level);
      const double h_req = field.required_spacing_at((x[0] + x[1] + x[2] + x[3]) / 4.0, o.max_error, o.thickness_tets, t_max);
      const int finest = level_for_spacing(lattice.spacing(), h_req, min_level, o.levels);
      return t.level < finest && in_layer(finest);
    }
    if (!curvature && near_features) {  // the layer one step coarser, finest near the features
      const int layer = o.levels - o.feature_levels;
      const double reach = std::ldexp(lattice.spacing(), -layer);
      Eigen::Vector3d lo = x[0], hi = x[0];
      for (int k = 1; k < 4; ++k) lo = lo.cwiseMin(x[k]), hi = hi.cwiseMax(x[k]);
      const Eigen::Vector3d pad = Eigen::Vector3d::Constant(reach);
      const int finest = features.level_in(lo - pad, hi + pad) >= 0 ? o.levels : layer;
      return t.level < finest && in_layer(finest);
    }
    if (!curvature) return t.level < o.levels && in_layer(o.levels);
    // Local finest level from the curvature. The layer is widest at the coarsest level it can
    // have, so a tet outside that one needs no curvature.
    int finest = std::clamp(o.layer_min_level, 0, o.levels);
    if (t.level >= o.levels || !in_layer(finest)) return false;
    const double kappa = field.surface_curvature((x[0] + x[1] + x[2] + x[3]) / 4.0);
    while (finest < o.levels && kappa * std::ldexp(lattice.spacing(), -finest) > o.curvature_threshold) ++finest;
    return t.level < finest && in_layer(finest);
  };
}

// Step 5's rule: refine a tet that holds a point step 5 asked a finer level for.
RefineCriterion forced_rule(const bcc::BccLattice& lattice, const ForcedRefinement& forced) {
  return [&lattice, &forced](const bcc::LatticeTet& t) {
    Eigen::Vector3d lo = lattice.world(t.v[0]), hi = lo;
    for (int k = 1; k < 4; ++k) lo = lo.cwiseMin(lattice.world(t.v[k])), hi = hi.cwiseMax(lattice.world(t.v[k]));
    return forced.level_in(lo, hi) > t.level;
  };
}

// Step 3's rule.
std::vector<char> keep_rule(const TetMesh& pool, const std::vector<double>& phi, const SdmField& field, CandidateKeep rule) {
  if (rule == CandidateKeep::PossiblyInside) return keep_possibly_inside(pool, phi);
  std::vector<char> keep(pool.tets.size(), 0);
#pragma omp parallel for schedule(static)
  for (std::size_t t = 0; t < pool.tets.size(); ++t) {
    const auto& tet = pool.tets[t];
    if (rule == CandidateKeep::VertexInside) {
      for (int v : tet) keep[t] = keep[t] || phi[std::size_t(v)] < 0;
    } else {
      double lo = phi[std::size_t(tet[0])];
      for (int v : tet) lo = std::min(lo, phi[std::size_t(v)]);
      if (lo < 0) {
        const Eigen::Vector3d c = (pool.vertices[std::size_t(tet[0])] + pool.vertices[std::size_t(tet[1])] +
                                   pool.vertices[std::size_t(tet[2])] + pool.vertices[std::size_t(tet[3])]) / 4.0;
        keep[t] = field.value(c) < 0;
      }
    }
  }
  return keep;
}

// Steps 3–4 output: the kept tets with their fields, unused vertices dropped.
// pool: the red-green mesh's tets at world positions; rg: its per-tet level and green pattern.
void compact(const TetMesh& pool, const RedGreenMesh& rg, int levels, const std::vector<char>& keep,
             CandidateBccResult& out) {
  std::vector<int> new_index(pool.vertices.size(), -1);
  for (std::size_t t = 0; t < pool.tets.size(); ++t)
    if (keep[t])
      for (int v : pool.tets[t]) new_index[std::size_t(v)] = 0;
  int next = 0;
  TetMesh& mesh = out.mesh;
  for (std::size_t v = 0; v < pool.vertices.size(); ++v)
    if (new_index[v] == 0) {
      new_index[v] = next++;
      mesh.vertices.push_back(pool.vertices[v]);
    }
  NamedField level{"level", {}}, green{"green", {}}, pattern{"green_pattern", {}};
  out.tets_per_level.assign(std::size_t(levels) + 1, 0);
  for (std::size_t t = 0; t < pool.tets.size(); ++t) {
    if (!keep[t]) continue;
    std::array<int, 4> tet;
    for (int k = 0; k < 4; ++k) tet[k] = new_index[std::size_t(pool.tets[t][k])];
    mesh.tets.push_back(tet);
    level.values.push_back(rg.level[t]);
    green.values.push_back(rg.green[t] ? 1.0 : 0.0);
    pattern.values.push_back(rg.green[t]);
    ++out.tets_per_level[std::size_t(rg.level[t])];
    if (rg.green[t]) {
      ++out.green_tets;
      ++out.green_by_pattern[std::size_t(rg.green[t])];
    } else {
      ++out.red_tets;
    }
  }
  mesh.cell_data = {std::move(level), std::move(green), std::move(pattern)};
}

// Step 4 on the kept tets and the pool tets within kCleanupRings vertex rings of them (the clean-up
// adds vertex stars of boundary vertices, ring by ring), which is a fraction of the pool's far
// outside; the full pool when that sub-pool runs out of tets to add (NumericalError). The
// result is the same as on the full pool except for an enclosed pocket of dropped tets more than
// kCleanupRings rings deep whose max Φ is still below 4 edges (the cavity rule): the sub-pool sees
// it reach its border and leaves it open, the full pool would fill it.
constexpr int kCleanupRings = 3;

BoundaryCleanupStats cleanup_near_kept(const TetMesh& pool, const std::vector<double>& phi, std::vector<char>& keep,
                                       const ProgressFn& progress) {
  const std::size_t nt = pool.tets.size();
  std::vector<char> in_sub(keep), near_vertex(pool.vertices.size(), 0);
  for (int ring = 0; ring < kCleanupRings; ++ring) {
    for (std::size_t t = 0; t < nt; ++t)
      if (in_sub[t])
        for (int v : pool.tets[t]) near_vertex[std::size_t(v)] = 1;
#pragma omp parallel for schedule(static)
    for (std::size_t t = 0; t < nt; ++t)
      if (!in_sub[t]) {
        const auto& tet = pool.tets[t];
        in_sub[t] = near_vertex[std::size_t(tet[0])] | near_vertex[std::size_t(tet[1])] | near_vertex[std::size_t(tet[2])] |
                    near_vertex[std::size_t(tet[3])];
      }
  }
  TetMesh sub;
  sub.vertices = pool.vertices;
  std::vector<std::size_t> origin;
  const std::size_t sub_size = std::size_t(std::count(in_sub.begin(), in_sub.end(), 1));
  reserve_huge(sub.tets, sub_size);
  reserve_huge(origin, sub_size);
  for (std::size_t t = 0; t < nt; ++t)
    if (in_sub[t]) {
      sub.tets.push_back(pool.tets[t]);
      origin.push_back(t);
    }
  std::vector<char> sub_keep(sub.tets.size());
  for (std::size_t i = 0; i < sub.tets.size(); ++i) sub_keep[i] = keep[origin[i]];
  try {
    const BoundaryCleanupStats stats = enforce_boundary_topology(sub, phi, sub_keep, progress);
    for (std::size_t i = 0; i < sub.tets.size(); ++i) keep[origin[i]] = sub_keep[i];
    return stats;
  } catch (const NumericalError&) {
    return enforce_boundary_topology(pool, phi, keep, progress);
  }
}

// Boundary figures of the output: Φ at boundary vertices, green / coarse tets touching the boundary.
void boundary_figures(const SdmField& field, int levels, CandidateBccResult& out) {
  const TetMesh& mesh = out.mesh;
  const std::vector<int> bverts = boundary_vertices(boundary_faces(mesh));
  std::vector<char> on_boundary(mesh.vertices.size(), 0);
  for (int v : bverts) on_boundary[std::size_t(v)] = 1;
  out.boundary_vertices = bverts.size();
  double lo = INFINITY, hi = -INFINITY, sum = 0;
  for (int v : bverts) {
    const double phi = field.value(mesh.vertices[std::size_t(v)]) / out.finest_spacing;
    lo = std::min(lo, phi);
    hi = std::max(hi, phi);
    sum += std::abs(phi);
  }
  out.boundary_phi_min = bverts.empty() ? 0 : lo;
  out.boundary_phi_max = bverts.empty() ? 0 : hi;
  out.boundary_phi_mean = bverts.empty() ? 0 : sum / double(bverts.size());
  const auto& level = mesh.cell_data[0].values;
  const auto& green = mesh.cell_data[1].values;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    bool touches = false;
    for (int v : mesh.tets[t]) touches = touches || on_boundary[std::size_t(v)];
    if (!touches) continue;
    out.green_boundary_tets += green[t] != 0;
    out.coarse_boundary_tets += int(level[t]) < levels;
  }
}

// Interior vertices of the kept tets (on none of their boundary faces, whose vertices on_boundary
// flags) with Φ > 0, and the coarsest level of the kept tets around each.
struct OutsideInterior {
  int vertex, coarsest_level;
};
std::vector<OutsideInterior> outside_interior_vertices(const TetMesh& pool, const std::vector<double>& phi,
                                                       const std::vector<char>& keep, const std::vector<int>& level,
                                                       const std::vector<char>& on_boundary) {
  std::vector<int> coarsest(pool.vertices.size(), std::numeric_limits<int>::max());
  for (std::size_t t = 0; t < pool.tets.size(); ++t)
    if (keep[t])
      for (int v : pool.tets[t]) coarsest[std::size_t(v)] = std::min(coarsest[std::size_t(v)], level[t]);
  std::vector<OutsideInterior> out;
  for (std::size_t v = 0; v < pool.vertices.size(); ++v)
    if (coarsest[v] != std::numeric_limits<int>::max() && !on_boundary[v] && phi[v] > 0)
      out.push_back({int(v), coarsest[v]});
  return out;
}

}  // namespace

SurfaceCurvatures surface_curvatures(const BsplineVolume& spline, const Eigen::Vector3d& world) {
  Eigen::Vector3d g;
  const double value = spline.value_and_gradient(world, g);
  double g2 = g.squaredNorm();
  const Eigen::Vector3d surface_point = g2 > 1e-12 ? Eigen::Vector3d(world - value * g / g2) : world;
  Eigen::Matrix3d H;
  spline.value_gradient_hessian(surface_point, g, H);
  g2 = g.squaredNorm();
  SurfaceCurvatures out;
  if (!(g2 > 1e-12)) return out;
  const double gn = std::sqrt(g2);
  const Eigen::Vector3d n = g / gn;
  // Tangent basis: a unit vector orthogonal to n from its smallest component's axis, and n × t1.
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(n[a]) < std::abs(n[axis])) axis = a;
  Eigen::Vector3d t1 = Eigen::Vector3d::Unit(axis) - n[axis] * n;
  t1.normalize();
  const Eigen::Vector3d t2 = n.cross(t1);
  const double a = t1.dot(H * t1) / gn, b = t1.dot(H * t2) / gn, d = t2.dot(H * t2) / gn;
  out.mean = 0.5 * (a + d);
  out.gaussian = a * d - b * b;
  out.max_abs = std::abs(out.mean) + std::sqrt(0.25 * (a - d) * (a - d) + b * b);
  return out;
}

// The error-bounded rule's finest spacing: the 1 % quantile (nearest rank) of the required spacing
// sqrt(8E/κ) over the SDM's samples within half a voxel of Φ = 0 (at most ~100,000 of them, every
// s-th in index order; the quantile rather than the minimum so that a few noisy curvature samples
// do not set the whole lattice). +inf when nothing bounds it.
double error_bound_spacing(const Sdm& sdm, const SdmField& field, const CandidateBccOptions& o) {
  const double voxel = sdm.grid.min_spacing();
  std::vector<std::size_t> near;
  for (std::size_t i = 0; i < sdm.values.size(); ++i)
    if (std::abs(sdm.values[i]) < 0.5 * voxel) near.push_back(i);
  if (near.empty()) return INFINITY;
  const std::size_t stride = std::max<std::size_t>(1, near.size() / 100000);
  std::vector<double> h((near.size() + stride - 1) / stride);
  const double t_max = 0.5 * o.thickness_tets * 64 * voxel;
#pragma omp parallel for schedule(dynamic, 256)
  for (std::ptrdiff_t j = 0; j < std::ptrdiff_t(h.size()); ++j) {
    const std::size_t i = near[std::size_t(j) * stride];
    const int nx = sdm.grid.size[0], ny = sdm.grid.size[1];
    const int x = int(i % nx), y = int((i / nx) % ny), z = int(i / (std::size_t(nx) * ny));
    // The sagitta part only: thin parts and gaps refine locally (per tet, capped at `levels`); if
    // they set h_f the lattice would not follow E (the dragon scan: the same 523K tets from E =
    // 0.013 to 1.2e7).
    h[j] = field.required_spacing_at(sdm.grid.world(x, y, z), o.max_error, o.thickness_tets, t_max, false);
  }
  const std::size_t rank = std::max<std::size_t>(1, std::size_t(std::ceil(0.01 * double(h.size()))));
  std::nth_element(h.begin(), h.begin() + std::ptrdiff_t(rank - 1), h.end());
  return h[rank - 1];
}

double error_bound_spacing(const Sdm& sdm, const CandidateBccOptions& o) {
  check_input(sdm, o);
  if (!(o.max_error > 0)) throw InputError(o.name + ": the error bound must be a positive, finite number");
  SdmField field(sdm);
  field.enable_curvature();
  return error_bound_spacing(sdm, field, o);
}

CandidateBccResult candidate_bcc(const Sdm& sdm, const CandidateBccOptions& o) {
  check_input(sdm, o);
  SdmField field(sdm);
  const bool error_bound = !o.uniform && o.max_error > 0 && o.levels > 0;
  if (error_bound || (!o.uniform && o.curvature_threshold > 0 && o.levels > 0)) field.enable_curvature();
  const double error_spacing = error_bound && o.spacing == 0 && o.cells == 0 ? error_bound_spacing(sdm, field, o) : 0.0;
  const bcc::BccLattice lattice = place_lattice(sdm, o, std::isfinite(error_spacing) ? error_spacing : 0.0);
  CandidateBccResult out;
  out.error_spacing = error_spacing;
  out.spacing = lattice.spacing();
  out.finest_spacing = std::ldexp(out.spacing, -o.levels);
  out.levels = o.levels;
  out.lattice_origin = lattice.origin;
  out.lattice_unit = lattice.unit;

  auto clock = std::chrono::steady_clock::now();
  report(o.progress, "lattice", 0.0);
  // Steps 2-4, and step 5: again with finer tets where the clean-up left interior vertices
  // outside the surface, while it finds new ones (at most kOutsideRefinementBuilds more builds).
  constexpr int kOutsideRefinementBuilds = 2;
  ForcedRefinement forced(lattice.spacing());
  RedGreenMesh rg;
  TetMesh pool;
  std::vector<double> phi;
  std::vector<char> keep;
  std::vector<bcc::LatticeTet> coarse = coarse_band(lattice, field);
  report(o.progress, "lattice", 1.0);
  out.seconds_lattice += seconds_since(clock);
  log_line(o.log, fmt("lattice: spacing %g, %.0f coarse tets in the band", out.spacing, double(coarse.size())));
  // Step 5's builds continue the sizing passes of the first (refining only the tets holding the
  // new requests, and their children by the sizing rule) rather than starting again.
  RedGreenRefinement refinement(std::move(coarse), o.levels);
  ForcedRefinement feature_cells(lattice.spacing());
  for (const auto& p : o.feature_points) feature_cells.add(p, o.levels);
  const RefineCriterion sizing = sizing_rule(lattice, field, o, feature_cells);
  for (int build = 0;; ++build) {
    refinement.refine(sizing, build > 0 ? forced_rule(lattice, forced) : nullptr, o.progress);
    rg = refinement.mesh(o.progress);
    out.seconds_refine += seconds_since(clock);
    out.pool_tets = rg.tets.size();
    out.refined_by_rule = rg.refined_by_rule;
    out.refined_by_closure = rg.refined_by_closure;
    log_line(o.log, fmt("red-green: %.0f tets (%.0f refined by the sizing rule, %.0f by the closure)",
                        double(rg.tets.size()), double(rg.refined_by_rule), double(rg.refined_by_closure)));

    pool = TetMesh{};
    reserve_huge(pool.vertices, rg.points.size());
    pool.vertices.resize(rg.points.size());
    fill_huge(phi, rg.points.size(), 0.0);
#pragma omp parallel for schedule(static)
    for (std::size_t v = 0; v < rg.points.size(); ++v) {
      pool.vertices[v] = lattice.world(rg.points[v]);
      phi[v] = field.value(pool.vertices[v]);
    }
    pool.tets = std::move(rg.tets);
    keep = keep_rule(pool, phi, field, o.keep);
    out.kept_by_rule = std::size_t(std::count(keep.begin(), keep.end(), 1));
    if (out.kept_by_rule == 0)
      throw InputError(o.name + ": no lattice tet lies inside the object (spacing too coarse for it?)");
    out.seconds_select += seconds_since(clock);
    const BoundaryCleanupStats cleanup = cleanup_near_kept(pool, phi, keep, o.progress);
    out.seconds_cleanup += seconds_since(clock);
    out.added_by_cleanup = cleanup.added;
    out.cleanup_rounds = cleanup.rounds;
    log_line(o.log, fmt("selection: %.0f tets kept, %.0f added by the clean-up in %.0f rounds", double(out.kept_by_rule),
                        double(cleanup.added), double(cleanup.rounds)));
    log_line(o.log, fmt("clean-up fixed %.0f non-manifold edges, %.0f non-manifold vertices, ",
                        double(cleanup.fixed_nonmanifold_edges), double(cleanup.fixed_nonmanifold_vertices)) +
                        fmt("%.0f tets with four boundary nodes, %.0f interior edges between boundary nodes",
                            double(cleanup.fixed_four_boundary_node_tets), double(cleanup.fixed_interior_boundary_edges)));
    const std::vector<OutsideInterior> outside = outside_interior_vertices(pool, phi, keep, rg.level, cleanup.on_boundary);
    out.seconds_cleanup += seconds_since(clock);
    out.outside_interior_left = outside.size();
    std::size_t refinable = 0;
    for (const OutsideInterior& v : outside)
      if (v.coarsest_level < o.levels) ++refinable;
    if (!o.refine_outside_interior || refinable == 0 || build == kOutsideRefinementBuilds) break;
    for (const OutsideInterior& v : outside)
      if (v.coarsest_level < o.levels) forced.add(pool.vertices[std::size_t(v.vertex)], v.coarsest_level + 1);
    out.outside_interior_refined += refinable;
    ++out.outside_refinement_builds;
    log_line(o.log, fmt("outside refinement: %.0f interior vertices outside the surface on coarser tets, build again",
                        double(refinable)));
  }
  compact(pool, rg, o.levels, keep, out);
  boundary_figures(field, o.levels, out);
  out.seconds_output = seconds_since(clock);
  log_line(o.log, fmt("boundary: Φ at its vertices %.2f .. %.2f finest spacings, ", out.boundary_phi_min, out.boundary_phi_max) +
                      fmt("mean |Φ| %.2f; %.0f green and ", out.boundary_phi_mean, double(out.green_boundary_tets)) +
                      fmt("%.0f coarser-than-finest tets touch it", double(out.coarse_boundary_tets)));
  return out;
}

}  // namespace isotet
