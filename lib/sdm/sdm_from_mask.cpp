#include "lib/sdm/sdm_from_mask.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <set>
#include <sstream>

#include "lib/numerics/closest_point.h"
#include "lib/numerics/edt.h"
#include "lib/core/error.h"
#include "lib/numerics/implicit_fit.h"
#include "lib/core/memory_limit.h"

namespace isotet {
namespace {

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void check_options(const Volume& mask, const SdmFromMaskOptions& o) {
  const std::string& name = o.name;
  mask.validate(name);
  for (int a = 0; a < 3; ++a)
    if (mask.grid.size[a] < 2)
      throw InputError(name + ": a 2-D image (size 1 along axis " + std::to_string(a) +
                       "); sdm-from-mask needs a 3-D volume");
  if (o.label && o.threshold) throw InputError(name + ": give a label or a threshold, not both");
  if ((o.label && !std::isfinite(*o.label)) || (o.threshold && !std::isfinite(*o.threshold)))
    throw InputError(name + ": label and threshold must be finite");
  if (!(o.alpha >= 0) || !std::isfinite(o.alpha)) throw InputError(name + ": alpha must be >= 0");
  if (!(o.smoothness >= 0) || !std::isfinite(o.smoothness)) throw InputError(name + ": smoothness must be >= 0");
  if (!(o.band >= 1) || !(o.band <= 50)) throw InputError(name + ": band must be in [1, 50] voxels");
  if (o.knot_spacing < 1 || o.knot_spacing > 4) throw InputError(name + ": knot spacing must be 1, 2, 3 or 4");
}

// Clears every selected voxel outside the largest 6-connected component of `inside` (a padded
// grid: the padding is background, so no neighbour test leaves the grid). Breadth-first, in voxel
// order: deterministic. Returns the number of voxels removed.
std::size_t keep_largest_component(std::vector<std::uint8_t>& inside, const std::array<int, 3>& padded) {
  const std::int64_t sj = padded[0], sk = std::int64_t(padded[0]) * padded[1];
  const std::int64_t steps[6] = {1, -1, sj, -sj, sk, -sk};
  check_allocation(double(inside.size()), sizeof(std::int32_t), "connected components");
  std::vector<std::int32_t> component(inside.size(), -1);
  std::vector<std::size_t> sizes;
  std::deque<std::int64_t> frontier;  // breadth-first: holds about one wave front, not the component
  for (std::int64_t start = 0; start < std::int64_t(inside.size()); ++start) {
    if (!inside[start] || component[start] >= 0) continue;
    const std::int32_t id = std::int32_t(sizes.size());
    std::size_t size = 1;
    component[start] = id;
    frontier.assign(1, start);
    while (!frontier.empty()) {
      const std::int64_t v = frontier.front();
      frontier.pop_front();
      for (std::int64_t step : steps) {
        const std::int64_t n = v + step;
        if (inside[n] && component[n] < 0) {
          component[n] = id;
          frontier.push_back(n);
          ++size;
        }
      }
    }
    sizes.push_back(size);
  }
  const std::int32_t largest = std::int32_t(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  std::size_t removed = 0;
  for (std::size_t n = 0; n < inside.size(); ++n)
    if (inside[n] && component[n] != largest) inside[n] = 0, ++removed;
  return removed;
}

// Step 1: the selected voxels, in a grid padded by pad[a] background voxels on each side.
std::vector<std::uint8_t> select_and_pad(const Volume& mask, const SdmFromMaskOptions& o,
                                         const std::array<int, 3>& pad, const std::array<int, 3>& padded) {
  const auto& s = mask.grid.size;
  check_allocation(double(padded[0]) * padded[1] * padded[2], 1, "padded mask");
  std::vector<std::uint8_t> inside(std::size_t(padded[0]) * padded[1] * padded[2], 0);
  std::size_t selected = 0;
  for (int k = 0; k < s[2]; ++k)
    for (int j = 0; j < s[1]; ++j) {
      const std::size_t src = mask.grid.index(0, j, k);
      const std::size_t dst = std::size_t(pad[0]) + std::size_t(padded[0]) * (std::size_t(j + pad[1]) + std::size_t(padded[1]) * (k + pad[2]));
      for (int i = 0; i < s[0]; ++i) {
        const double v = mask.values[src + i];
        const bool in = o.label ? v == *o.label : o.threshold ? v >= *o.threshold : v != 0;
        inside[dst + i] = in;
        selected += in;
      }
    }
  const std::string what = o.label ? "label " + number(*o.label)
                           : o.threshold ? "threshold " + number(*o.threshold)
                                         : "non-zero";
  if (selected == 0) {
    if (o.label) {
      std::set<double> present;
      for (double v : mask.values) {
        present.insert(v);
        if (present.size() > 8) break;
      }
      std::string list;
      int shown = 0;
      for (double v : present) {
        if (shown++ == 8) {
          list += ", ...";
          break;
        }
        list += (list.empty() ? "" : ", ") + number(v);
      }
      throw InputError(o.name + ": label " + number(*o.label) + " is absent (values present: " + list + ")");
    }
    throw InputError(o.name + ": empty mask: no voxel selected (" + what + ")");
  }
  if (selected == mask.values.size())
    throw InputError(o.name + ": full mask: every voxel is selected (" + what + "), nothing is outside");
  if (o.largest_component) {
    const std::size_t removed = keep_largest_component(inside, padded);
    log_line(o.log, "largest component: " + std::to_string(selected - removed) + " of " + std::to_string(selected) +
                        " selected voxels kept");
  }
  return inside;
}

// Step 3: Φ_zc shifted by ±h/2, h the voxel width along the local normal at each voxel.
void shift_half_voxel(const std::vector<std::uint8_t>& inside, const std::array<int, 3>& size,
                      const Eigen::Vector3d& sp, const std::vector<std::int32_t>& nearest,
                      std::vector<double>& phi) {
  const std::size_t sj = size[0], sk = std::size_t(size[0]) * size[1];
#pragma omp parallel for schedule(static)
  for (long long n = 0; n < (long long)phi.size(); ++n) {
    const int i = int(n % size[0]), j = int((n / size[0]) % size[1]), k = int(n / std::int64_t(sk));
    Eigen::Vector3d dir;
    const std::int32_t z = nearest[n];
    if (z != n) {
      const int zi = int(z % size[0]), zj = int((z / size[0]) % size[1]), zk = int(z / std::int64_t(sk));
      dir = Eigen::Vector3d((zi - i) * sp[0], (zj - j) * sp[1], (zk - k) * sp[2]);
    } else {
      // A zero-crossing voxel: the mask gradient across its 6-neighbours of the other label.
      const bool in = inside[n] != 0;
      const std::size_t step[3] = {1, sj, sk};
      const int at[3] = {i, j, k};
      dir.setZero();
      int first_axis = -1;
      for (int a = 0; a < 3; ++a) {
        const bool lo = at[a] > 0 && (inside[n - step[a]] != 0) != in;
        const bool hi = at[a] + 1 < size[a] && (inside[n + step[a]] != 0) != in;
        dir[a] = (double(hi) - double(lo)) / sp[a];
        if ((lo || hi) && first_axis < 0) first_axis = a;
      }
      if (dir.squaredNorm() == 0 && first_axis >= 0) dir[first_axis] = 1;  // thin: both sides
    }
    const double len = dir.norm();
    const double h = len > 0 ? (dir.cwiseAbs().cwiseProduct(sp)).maxCoeff() / len : sp.minCoeff();
    phi[n] += inside[n] ? -0.5 * h : 0.5 * h;
  }
}

// Band voxels next to a medial surface of the distance field (where two sides of the object, or
// two objects, are equally near): a 6-neighbour's nearest zero-crossing voxel is more than
// kMedialJump voxels (of the coarsest axis) away from this voxel's own. There Φ_zc has a kink a smooth spline cannot
// follow, and fitting it would bend {I = 0} nearby, so these voxels are left out of the fit
// (they are still refined by closest points).
constexpr double kMedialJump = 2.5;
std::vector<std::uint8_t> near_medial_surface(const std::array<int, 3>& size, const Eigen::Vector3d& sp,
                                              const std::vector<std::int32_t>& nearest,
                                              const std::vector<double>& phi, double band) {
  std::vector<std::uint8_t> medial(phi.size(), 0);
  const std::int64_t sj = size[0], sk = std::int64_t(size[0]) * size[1];
  const double limit2 = std::pow(kMedialJump * sp.maxCoeff(), 2);
  auto coords = [&](std::int64_t n) {
    return Eigen::Vector3d(double(n % size[0]) * sp[0], double((n / size[0]) % size[1]) * sp[1], double(n / sk) * sp[2]);
  };
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 1; k < size[2] - 1; ++k)
    for (std::int64_t j = 1; j < size[1] - 1; ++j)
      for (std::int64_t i = 1; i < size[0] - 1; ++i) {
        const std::int64_t n = i + sj * j + sk * k;
        if (!(std::abs(phi[n]) <= band)) continue;
        const Eigen::Vector3d z = coords(nearest[n]);
        for (std::int64_t step : {std::int64_t(1), sj, sk})
          for (std::int64_t m : {n - step, n + step})
            if ((coords(nearest[m]) - z).squaredNorm() > limit2) medial[n] = 1;
      }
  return medial;
}

// Width of the interval that holds the signed distance of each zero-crossing voxel (0 elsewhere).
// A zero-crossing voxel a has a 6-neighbour b of the other label along some axis k, so the surface
// crosses the edge ab: |d(a)| ≤ s_k, and for a locally flat surface with unit normal n,
// |d(a)| ≤ s_k |n_k|. With several crossing edges the smallest bound holds. So d(a) lies in
// [0, w] (outside) or [−w, 0] (inside), w = min over crossing axes k of s_k·min(1, |n_k| + kNormalSlack),
// n = ∇I/‖∇I‖ of a first fit at a. The slack covers the normal's error and the curvature
// (a sphere of radius R bends away from its tangent plane by s²/2R within an edge).
constexpr double kNormalSlack = 0.1;
// L-BFGS iterations: least squares of pass 1 (normals), dead-zone objective of pass 2 (measured:
// 40 + 80 is as accurate as longer runs on the bench shapes, and costs what one pass of 60 + 60 did).
constexpr int kNormalFitIterations = 40;
// Weight of the fit's least-squares anchor toward the interval midpoints. Where the data leave a
// flat face free within a whole voxel (an axis-aligned face: interval [0, s]) only the anchor
// holds it at the midpoint; 0.02 let the smoothness term move such a face by up to 0.45 voxel
// (a 6-voxel slab), 0.1 keeps it within 0.12 and the bench maxima under 0.4 (see the header).
constexpr double kAnchor = 0.1;
constexpr int kDeadZoneIterations = 80;
std::vector<float> crossing_widths(const std::vector<std::uint8_t>& inside, const std::array<int, 3>& size,
                                   const Eigen::Vector3d& sp, const std::vector<std::int32_t>& nearest,
                                   const ImplicitSpline& spline) {
  std::vector<float> width(inside.size(), 0.0f);
  const std::int64_t sk = std::int64_t(size[0]) * size[1];
  const std::int64_t step[3] = {1, size[0], sk};
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const std::int64_t n = i + size[0] * j + sk * k;
        if (nearest[n] != n) continue;  // not a zero-crossing voxel
        const std::int64_t at[3] = {i, j, k};
        Eigen::Vector3d g;
        spline.value_and_gradient(Eigen::Vector3d(i * sp[0], j * sp[1], k * sp[2]), g);
        const double gn = g.norm();
        double w = sp.maxCoeff();
        for (int a = 0; a < 3; ++a) {
          const bool lo = at[a] > 0 && inside[n - step[a]] != inside[n];
          const bool hi = at[a] + 1 < size[a] && inside[n + step[a]] != inside[n];
          if (!lo && !hi) continue;
          const double na = gn > 0 ? std::abs(g[a]) / gn : 1.0;
          w = std::min(w, sp[a] * std::min(1.0, na + kNormalSlack));
        }
        width[n] = float(w);
      }
  return width;
}

// Φ_zc shifted by half the interval width of the nearest zero-crossing voxel: every voxel x gets
// ±(‖x − z‖ + w_z/2), z its nearest zero-crossing voxel (+ outside, − inside).
void reshift(const std::vector<std::uint8_t>& inside, const std::array<int, 3>& size, const Eigen::Vector3d& sp,
             const std::vector<std::int32_t>& nearest, const std::vector<float>& width, std::vector<double>& phi) {
  const std::int64_t sk = std::int64_t(size[0]) * size[1];
#pragma omp parallel for schedule(static)
  for (std::int64_t n = 0; n < std::int64_t(phi.size()); ++n) {
    const std::int64_t z = nearest[n];
    const Eigen::Vector3d d(double(n % size[0] - z % size[0]) * sp[0],
                            double((n / size[0]) % size[1] - (z / size[0]) % size[1]) * sp[1],
                            double(n / sk - z / sk) * sp[2]);
    const double v = d.norm() + 0.5 * width[z];
    phi[n] = inside[n] ? -v : v;
  }
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

Sdm sdm_from_mask(const Volume& mask, const SdmFromMaskOptions& o) {
  check_options(mask, o);
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Vector3d sp = mask.grid.spacing;
  const double unit = sp.minCoeff();
  const double band = o.band * unit;
  // Padding: the band, the spline support and a margin for the closest-point search.
  // Knots about knot_spacing·unit apart in the world along every axis.
  std::array<int, 3> knots, pad, padded;
  for (int a = 0; a < 3; ++a) {
    knots[a] = std::max(1, int(std::lround(o.knot_spacing * unit / sp[a])));
    pad[a] = o.raw ? 1 : int(std::ceil((band + unit) / sp[a])) + 2 * knots[a] + 2;
    padded[a] = mask.grid.size[a] + 2 * pad[a];
  }
  const std::vector<std::uint8_t> inside = select_and_pad(mask, o, pad, padded);

  report(o.progress, "distance transform", 0.0);
  ZeroCrossingDistance zc = zero_crossing_distance(inside, padded, sp);
  std::vector<double>& phi = zc.phi;
  shift_half_voxel(inside, padded, sp, zc.nearest, phi);
  log_line(o.log, "zero-crossing distance on " + std::to_string(padded[0]) + "x" + std::to_string(padded[1]) +
                      "x" + std::to_string(padded[2]) + " voxels: " + number(seconds_since(t0)) + " s");
  report(o.progress, "distance transform", 1.0);

  if (!o.raw) {
    // Step 4: fit over the band.
    const auto t1 = std::chrono::steady_clock::now();
    ImplicitFitSamples samples;
    samples.size = padded;
    samples.spacing = sp;
    const std::vector<std::uint8_t> medial = near_medial_surface(padded, sp, zc.nearest, phi, band);
    for (std::size_t n = 0; n < phi.size(); ++n)
      if (std::abs(phi[n]) <= band) (medial[n] ? samples.kinks : samples.voxel).push_back(std::int32_t(n));
    samples.target.resize(samples.voxel.size());
    samples.half_width.resize(samples.voxel.size());
    for (std::size_t s = 0; s < samples.voxel.size(); ++s) {
      samples.target[s] = phi[samples.voxel[s]];
      samples.half_width[s] = 0.5 * unit;  // the paper's s/2, s = the (smallest) voxel width
    }
    ImplicitFitOptions fo;
    fo.alpha = o.alpha;
    fo.smoothness = o.smoothness;
    fo.anchor = kAnchor;
    fo.knot_spacing = knots;
    fo.progress = o.progress;
    // Pass 1 only needs normals: the least-squares fit (a smooth distance function) gives them.
    ImplicitFitOptions first_options = fo;
    first_options.ls_iterations = kNormalFitIterations;
    first_options.max_iterations = 0;
    fo.max_iterations = kDeadZoneIterations;
    const ImplicitFit first = fit_implicit(samples, first_options);
    log_line(o.log, "implicit fit, pass 1 (least squares, for the normals): " + std::to_string(samples.voxel.size()) +
                        " band voxels (medial ones left out), " + std::to_string(first.unknowns) +
                        " control points, L-BFGS " + std::to_string(first.ls_iterations) + " iterations, Σ Δd² " +
                        number(first.ls_objective) + ": " + number(seconds_since(t1)) + " s");

    // Step 4b: the crossing intervals, with normals from the first fit, and the refit.
    const auto t1b = std::chrono::steady_clock::now();
    const std::vector<float> width = crossing_widths(inside, padded, sp, zc.nearest, first.spline);
    reshift(inside, padded, sp, zc.nearest, width, phi);
    for (std::size_t s = 0; s < samples.voxel.size(); ++s) {
      const std::int32_t v = samples.voxel[s];
      samples.target[s] = phi[v];
      samples.half_width[s] = 0.5 * width[zc.nearest[v]];
    }
    fo.start = &first.spline.coefficients();
    const ImplicitFit fit = fit_implicit(samples, fo);
    log_line(o.log, "implicit fit, pass 2 (crossing intervals): L-BFGS " + std::to_string(fit.iterations) +
                        " iterations, F " + number(fit.initial_objective) + " -> " + number(fit.objective) +
                        ": " + number(seconds_since(t1b)) + " s");

    // Step 5: closest points on {I = 0} for the band voxels.
    const auto t2 = std::chrono::steady_clock::now();
    // Refined voxels: the band plus one voxel, so that every voxel within `band` of the true
    // surface is refined (|Φ_zc| errs by up to ~0.9 voxel); y stays near {I = 0}, where I is fitted.
    std::vector<std::int32_t> refine;
    for (std::size_t n = 0; n < phi.size(); ++n)
      if (std::abs(phi[n]) <= band + unit) refine.push_back(std::int32_t(n));
    const std::size_t ns = refine.size();
    std::vector<double> refined(ns);
    std::vector<std::uint8_t> kept(ns, 0);
    const std::int64_t sk = std::int64_t(padded[0]) * padded[1];
    auto position = [&](std::int64_t n) {
      return Eigen::Vector3d(double(n % padded[0]) * sp[0], double((n / padded[0]) % padded[1]) * sp[1],
                             double(n / sk) * sp[2]);
    };
    ClosestPointOptions cpo;
    cpo.tolerance = 1e-3 * unit;
    const std::int64_t chunks = (std::int64_t(ns) + 255) / 256;
    report(o.progress, "closest points", 0.0);
#pragma omp parallel for schedule(dynamic)
    for (std::int64_t c = 0; c < chunks; ++c) {
      const std::size_t end = std::min(ns, std::size_t(c + 1) * 256);
      for (std::size_t s = std::size_t(c) * 256; s < end; ++s) {
        const std::int32_t n = refine[s];
        const Eigen::Vector3d x = position(n);
        const ClosestPoint cp = closest_point_on_zero_set(fit.spline, x, position(zc.nearest[n]), cpo);
        const bool in = inside[n] != 0;
        const double Ix = fit.spline.value(x);
        const double dist = (x - cp.y).norm();
        // The sign follows the mask. Accept the fitted distance where the fit agrees with the
        // mask, or disagrees only within half a voxel of its surface (the true surface is then
        // between x and the fitted one); else keep the shifted Φ_zc (thin structures).
        const bool agree = (Ix < 0) == in;
        if (cp.converged && (agree ? std::abs(dist - std::abs(phi[n])) <= 2 * unit : dist <= 0.5 * unit)) {
          refined[s] = in ? -std::max(dist, 1e-6 * unit) : dist;  // inside stays < 0
        } else {
          refined[s] = phi[n];
          kept[s] = 1;
        }
      }
    }
    std::size_t fallbacks = 0;
    for (std::size_t s = 0; s < ns; ++s) {
      phi[refine[s]] = refined[s];
      fallbacks += kept[s] != 0;
    }
    if (o.diagnostics) {
      SdmFromMaskDiagnostics& d = *o.diagnostics;
      d.spline = fit.spline;
      d.pad = pad;
      std::vector<std::uint8_t> padded_status(phi.size(), 0);
      for (std::size_t s = 0; s < ns; ++s) padded_status[refine[s]] = kept[s] ? 2 : medial[refine[s]] ? 3 : 1;
      const auto& size = mask.grid.size;
      d.status.assign(mask.values.size(), 0);
      for (int k = 0; k < size[2]; ++k)
        for (int j = 0; j < size[1]; ++j)
          for (int i = 0; i < size[0]; ++i)
            d.status[mask.grid.index(i, j, k)] =
                padded_status[std::size_t(i + pad[0]) + std::size_t(padded[0]) * (std::size_t(j + pad[1]) + std::size_t(padded[1]) * (k + pad[2]))];
    }
    log_line(o.log, "closest points: " + std::to_string(ns) + " band voxels, " + std::to_string(fallbacks) +
                        " kept Φ_zc (thin, or fit disagrees with the mask): " + number(seconds_since(t2)) + " s");
    report(o.progress, "closest points", 1.0);
  }

  // Crop back to the input grid.
  Sdm sdm;
  sdm.grid = mask.grid;
  sdm.type = ScalarType::Float32;
  sdm.values.resize(mask.values.size());
  const auto& s = mask.grid.size;
  for (int k = 0; k < s[2]; ++k)
    for (int j = 0; j < s[1]; ++j) {
      const std::size_t src = std::size_t(pad[0]) + std::size_t(padded[0]) * (std::size_t(j + pad[1]) + std::size_t(padded[1]) * (k + pad[2]));
      std::copy(phi.begin() + src, phi.begin() + src + s[0], sdm.values.begin() + mask.grid.index(0, j, k));
    }
  log_line(o.log, "total " + number(seconds_since(t0)) + " s");
  return sdm;
}

}  // namespace isotet
