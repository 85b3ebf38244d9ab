// bench_sdm_from_mask: accuracy against analytic truth (Φ_zc, shifted Φ_zc, fitted SDM), and the
// brain mask / CT timings, with the EDT stage timed against scipy.ndimage.distance_transform_edt
// on the same feature mask in the same run (Debian python3-scipy, /usr/bin/python3).
// Usage: bench_sdm_from_mask [--no-real] [--no-scipy] [--alpha A] [--knots K] [--where N]
//   K: one row set (default 2 and 3); --where N: the N largest errors of each shape, split into the
//   fit part and the closest-point part. Environment: BENCH_SHAPE=text runs only matching rows
//   ("none": real data only), BENCH_LOG=1 prints the stage log with --where.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <algorithm>
#include <functional>
#include <vector>
#include <string>

#include "formats/registry.h"
#include "lib/numerics/edt.h"
#include "lib/core/error.h"
#include "lib/sdm/sdm_from_mask.h"

using isotet::SdmFromMaskOptions;
using isotet::Volume;

namespace {

using Field = std::function<double(const Eigen::Vector3d&)>;
using Clock = std::chrono::steady_clock;

double g_alpha = SdmFromMaskOptions{}.alpha;
int g_knots = 0;  // 0: rows for K = 2 and 3
int g_where = 0;  // > 0: print the g_where largest errors of each shape with their split

double seconds(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double peak_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

double ellipsoid_distance(const Eigen::Vector3d& axes, Eigen::Vector3d p) {
  p = p.cwiseAbs();
  const double inside_value = (p.cwiseQuotient(axes)).squaredNorm() - 1.0;
  auto g = [&](double t) {
    double s = 0;
    for (int a = 0; a < 3; ++a) {
      const double r = axes[a] * p[a] / (axes[a] * axes[a] + t);
      s += r * r;
    }
    return s - 1.0;
  };
  const double amin = axes.minCoeff();
  double lo = -amin * amin * (1 - 1e-12), hi = p.norm() * axes.maxCoeff() + 1.0;
  if (inside_value < 0) hi = 0;
  else lo = 0;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) > 0 ? lo : hi) = mid;
  }
  const double t = 0.5 * (lo + hi);
  Eigen::Vector3d x;
  for (int a = 0; a < 3; ++a) x[a] = axes[a] * axes[a] * p[a] / (axes[a] * axes[a] + t);
  return inside_value < 0 ? -(p - x).norm() : (p - x).norm();
}

Volume voxelise(const std::array<int, 3>& size, const Eigen::Vector3d& spacing, const Field& f) {
  Volume v;
  v.grid.size = size;
  v.grid.spacing = spacing;
  v.type = isotet::ScalarType::UInt8;
  v.values.resize(v.grid.sample_count());
  for (int k = 0; k < size[2]; ++k)
    for (int j = 0; j < size[1]; ++j)
      for (int i = 0; i < size[0]; ++i) v.at(i, j, k) = f(v.grid.world(i, j, k)) < 0 ? 1 : 0;
  return v;
}

struct Errors {
  double mean = 0, max = 0;
  long count = 0;
};

Errors band_errors(const Volume& sdm, const Field& truth) {
  Errors e;
  const double unit = sdm.grid.spacing.minCoeff();
  double sum = 0;
  for (int k = 0; k < sdm.grid.size[2]; ++k)
    for (int j = 0; j < sdm.grid.size[1]; ++j)
      for (int i = 0; i < sdm.grid.size[0]; ++i) {
        const double t = truth(sdm.grid.world(i, j, k));
        if (std::abs(t) > 3 * unit) continue;
        const double err = std::abs(sdm.at(i, j, k) - t) / unit;
        sum += err;
        e.max = std::max(e.max, err);
        ++e.count;
      }
  e.mean = sum / std::max(1L, e.count);
  return e;
}

// The largest errors of the fitted SDM, split into the fit's part (the offset of {I = 0} from the true
// surface at the true foot point, along the true normal) and the rest (closest-point stage).
void where_errors(const char* name, const Volume& mask, const Volume& sdm, const Field& truth, SdmFromMaskOptions o) {
  isotet::SdmFromMaskDiagnostics d;
  o.diagnostics = &d;
  if (std::getenv("BENCH_LOG")) o.log = [](const std::string& line) { std::printf("  log: %s\n", line.c_str()); };
  isotet::sdm_from_mask(mask, o);
  const double unit = sdm.grid.spacing.minCoeff();
  struct Row {
    double err, t, v, fit;
    Eigen::Vector3d p, n;
    int status;
  };
  std::vector<Row> rows;
  const Eigen::Vector3d sp = sdm.grid.spacing;
  for (int k = 0; k < sdm.grid.size[2]; ++k)
    for (int j = 0; j < sdm.grid.size[1]; ++j)
      for (int i = 0; i < sdm.grid.size[0]; ++i) {
        const Eigen::Vector3d p = sdm.grid.world(i, j, k);
        const double t = truth(p);
        if (std::abs(t) > 3 * unit) continue;
        Eigen::Vector3d n;
        const double e = 1e-4;
        for (int a = 0; a < 3; ++a) {
          Eigen::Vector3d q = p;
          q[a] += e;
          Eigen::Vector3d r = p;
          r[a] -= e;
          n[a] = (truth(q) - truth(r)) / (2 * e);
        }
        n.normalize();
        const Eigen::Vector3d foot = p - t * n;
        Eigen::Vector3d padded_foot;
        for (int a = 0; a < 3; ++a) padded_foot[a] = (foot[a] - sdm.grid.origin[a]) + d.pad[a] * sp[a];
        Eigen::Vector3d g;
        const double I = d.spline.value_and_gradient(padded_foot, g);
        const double v = sdm.at(i, j, k);
        rows.push_back({(v - t) / unit, t / unit, v / unit, I / g.norm() / unit, foot, n, d.status[sdm.grid.index(i, j, k)]});
      }
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return std::abs(a.err) > std::abs(b.err); });
  std::printf("%s: largest errors (voxels): err = fit + rest; fit = offset of {I=0} at the true foot; status 1 fitted, 2 kept Φ_zc, 3 medial\n", name);
  std::printf("  %7s %7s %7s %7s %7s | %6s %6s %6s | %8s %8s %8s | st\n", "err", "fit", "rest", "true", "sdm", "nx", "ny", "nz", "foot x", "y", "z");
  for (int r = 0; r < std::min<int>(g_where, rows.size()); ++r) {
    const Row& w = rows[r];
    std::printf("  %7.3f %7.3f %7.3f %7.3f %7.3f | %6.3f %6.3f %6.3f | %8.2f %8.2f %8.2f | %d\n", w.err, w.fit, w.err - w.fit, w.t,
                w.v, w.n[0], w.n[1], w.n[2], w.p[0], w.p[1], w.p[2], w.status);
  }
  // Fit offset statistics over the band.
  double fmax = 0, fsum = 0, rmax = 0;
  int nbad = 0;
  for (const Row& w : rows) {
    fmax = std::max(fmax, std::abs(w.fit));
    fsum += std::abs(w.fit);
    rmax = std::max(rmax, std::abs(w.err - w.fit));
    nbad += w.status == 2;
  }
  std::printf("  fit offset mean %.3f max %.3f; rest max %.3f; %d band voxels kept Φ_zc\n", fsum / rows.size(), fmax, rmax, nbad);
}

void accuracy_row(const char* name, const std::array<int, 3>& size, const Eigen::Vector3d& spacing,
                  const Field& truth, int knot_spacing) {
  if (const char* only = std::getenv("BENCH_SHAPE"))  // run only the rows whose name holds this
    if (!std::strstr(name, only)) return;
  const Volume mask = voxelise(size, spacing, truth);
  std::vector<std::uint8_t> inside(mask.values.size());
  for (std::size_t n = 0; n < inside.size(); ++n) inside[n] = mask.values[n] != 0;
  Volume zc = mask;
  zc.values = isotet::zero_crossing_distance(inside, size, spacing).phi;
  SdmFromMaskOptions o;
  o.knot_spacing = knot_spacing;
  o.alpha = g_alpha;
  SdmFromMaskOptions raw = o;
  raw.raw = true;
  const Errors e0 = band_errors(zc, truth);
  const Errors e1 = band_errors(isotet::sdm_from_mask(mask, raw), truth);
  const auto t = Clock::now();
  const Volume sdm = isotet::sdm_from_mask(mask, o);
  const double s = seconds(t);
  const Errors e2 = band_errors(sdm, truth);
  if (g_where > 0) where_errors(name, mask, sdm, truth, o);
  std::printf("| %-22s | %d | %7ld | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %4.1fx / %4.1fx | %5.2f |\n", name,
              knot_spacing, e2.count, e0.mean, e0.max, e1.mean, e1.max, e2.mean, e2.max, e0.mean / e2.mean,
              e1.mean / e2.mean, s);
}

void accuracy_table() {
  std::printf("\nAccuracy in the band |Φ_true| <= 3 voxels, errors in voxels of the smallest spacing (mean / max), alpha %g\n", g_alpha);
  std::printf("| shape | K | voxels | Φ_zc (METHOD) | Φ_zc shifted (--raw) | fitted SDM | gain vs Φ_zc / shifted | s |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  const Eigen::Vector3d c(16.27, 17.61, 16.93), ct(20.3, 19.8, 10.6), ce(17.2, 14.7, 21.4);
  for (int K : {2, 3}) {
    if (g_knots && K != g_knots) continue;
    accuracy_row("sphere r=12", {34, 35, 34}, Eigen::Vector3d::Ones(),
                 [c](const Eigen::Vector3d& p) { return (p - c).norm() - 12.0; }, K);
    const Eigen::Vector3d c30(36.3, 35.6, 36.8);
    accuracy_row("sphere r=30", {73, 72, 74}, Eigen::Vector3d::Ones(),
                 [c30](const Eigen::Vector3d& p) { return (p - c30).norm() - 30.0; }, K);
    const Eigen::Vector3d c30b(39.3, 33.6, 35.8);  // the unit test's placement (its grid origin differs)
    accuracy_row("sphere r=30 (test)", {73, 72, 74}, Eigen::Vector3d::Ones(),
                 [c30b](const Eigen::Vector3d& p) { return (p - c30b).norm() - 30.0; }, K);
    accuracy_row("torus R=11 r=5", {41, 40, 22}, Eigen::Vector3d::Ones(), [ct](const Eigen::Vector3d& p) {
      const Eigen::Vector3d q = p - ct;
      return std::hypot(std::hypot(q[0], q[1]) - 11.0, q[2]) - 5.0;
    }, K);
    accuracy_row("ellipsoid 13,9.5,15 1x1x2.5", {35, 30, 18}, Eigen::Vector3d(1, 1, 2.5),
                 [ce](const Eigen::Vector3d& p) { return ellipsoid_distance(Eigen::Vector3d(13, 9.5, 15), p - ce); }, K);
  }
}

// Times scipy's EDT of the same feature mask (its distance to the nearest feature voxel).
double scipy_seconds(const std::vector<std::uint8_t>& feature, const std::array<int, 3>& size,
                     const Eigen::Vector3d& sp, bool indices) {
  const std::string raw = "/tmp/bench_sdm_from_mask_feature.u8";
  std::ofstream(raw, std::ios::binary).write(reinterpret_cast<const char*>(feature.data()), feature.size());
  char script[1024];
  std::snprintf(script, sizeof script,
                "/usr/bin/python3 -c \"import numpy as np, time, scipy.ndimage as nd\n"
                "f = np.fromfile('%s', np.uint8).reshape(%d, %d, %d)\n"
                "best = 1e9\n"
                "for r in range(2):\n"
                "  t = time.perf_counter(); nd.distance_transform_edt(f == 0, sampling=(%g, %g, %g), return_indices=%s)\n"
                "  best = min(best, time.perf_counter() - t)\n"
                "print(best)\" > /tmp/bench_sdm_from_mask_scipy.txt",
                raw.c_str(), size[2], size[1], size[0], sp[2], sp[1], sp[0], indices ? "True" : "False");
  const int rc = std::system(script);
  std::remove(raw.c_str());
  double s = -1;
  std::ifstream in("/tmp/bench_sdm_from_mask_scipy.txt");
  if (rc != 0 || !(in >> s)) return -1;
  return s;
}

void real_data(bool scipy) {
  const std::string brain = std::string(ISOTET_SHARED_DATA_DIR) + "/brain/fsl_mni152/MNI152_T1_1mm_brain_mask.nii.gz";
  const std::string ct = std::string(ISOTET_SHARED_DATA_DIR) + "/ct/totalsegmentator/example_ct.nii.gz";
  std::printf("\nReal data\n");
  try {
    const Volume mask = isotet::formats::read_volume(brain);
    std::printf("brain mask %dx%dx%d, spacing %g %g %g\n", mask.grid.size[0], mask.grid.size[1], mask.grid.size[2],
                mask.grid.spacing[0], mask.grid.spacing[1], mask.grid.spacing[2]);
    // EDT stage alone on the padded zero-crossing mask, as sdm_from_mask runs it.
    std::array<int, 3> padded;
    for (int a = 0; a < 3; ++a) padded[a] = mask.grid.size[a] + 2;
    std::vector<std::uint8_t> inside(std::size_t(padded[0]) * padded[1] * padded[2], 0);
    for (int k = 0; k < mask.grid.size[2]; ++k)
      for (int j = 0; j < mask.grid.size[1]; ++j)
        for (int i = 0; i < mask.grid.size[0]; ++i)
          inside[(i + 1) + std::size_t(padded[0]) * ((j + 1) + std::size_t(padded[1]) * (k + 1))] = mask.at(i, j, k) == 1;
    const auto feature = isotet::zero_crossing_voxels(inside, padded);
    double best = 1e9;
    for (int r = 0; r < 3; ++r) {
      const auto t = Clock::now();
      const auto e = isotet::squared_edt(feature, padded, mask.grid.spacing);
      best = std::min(best, seconds(t));
    }
    std::printf("EDT (squared distances + nearest feature) on %dx%dx%d: %.3f s (best of 3)\n", padded[0], padded[1],
                padded[2], best);
    if (scipy) {
      const double s0 = scipy_seconds(feature, padded, mask.grid.spacing, false);
      const double s1 = scipy_seconds(feature, padded, mask.grid.spacing, true);
      if (s0 < 0) std::printf("scipy: not available (apt-get install python3-scipy)\n");
      else
        std::printf("scipy.ndimage.distance_transform_edt same mask: %.3f s (distances), %.3f s (+ indices); "
                    "isotet / scipy = %.2f / %.2f\n", s0, s1, best / s0, best / s1);
    }
    for (bool raw : {true, false}) {
      SdmFromMaskOptions o;
      o.label = 1;
      o.raw = raw;
      const double c0 = cpu_seconds();
      const auto t = Clock::now();
      const Volume sdm = isotet::sdm_from_mask(mask, o);
      const double wall = seconds(t), cpu = cpu_seconds() - c0;
      // Sign against the mask for every voxel more than one voxel from the boundary, and all voxels.
      long far = 0, far_bad = 0, bad = 0;
      for (int k = 0; k < mask.grid.size[2]; ++k)
        for (int j = 0; j < mask.grid.size[1]; ++j)
          for (int i = 0; i < mask.grid.size[0]; ++i) {
            const bool in = mask.at(i, j, k) == 1;
            const bool neg = sdm.at(i, j, k) < 0;
            bad += in != neg;
            if (std::abs(sdm.at(i, j, k)) > mask.grid.spacing.minCoeff()) {
              ++far;
              far_bad += in != neg;
            }
          }
      std::printf("brain sdm-from-mask%s: %.2f s wall, %.2f s CPU, peak RSS %.0f MiB; sign disagreements: %ld of %ld "
                  "voxels > 1 voxel from the surface, %ld in all\n", raw ? " --raw" : "", wall, cpu, peak_mib(),
                  far_bad, far, bad);
    }
  } catch (const std::exception& e) {
    std::printf("brain: %s\n", e.what());
  }
  try {
    const Volume vol = isotet::formats::read_volume(ct);
    SdmFromMaskOptions o;
    o.threshold = -500;
    const double c0 = cpu_seconds();
    const auto t = Clock::now();
    const Volume sdm = isotet::sdm_from_mask(vol, o);
    const double wall = seconds(t), cpu = cpu_seconds() - c0;
    long far = 0, far_bad = 0;
    for (std::size_t n = 0; n < sdm.values.size(); ++n)
      if (std::abs(sdm.values[n]) > vol.grid.spacing.minCoeff()) {
        ++far;
        far_bad += (vol.values[n] >= -500) != (sdm.values[n] < 0);
      }
    std::printf("CT %dx%dx%d spacing %g %g %g --threshold -500: %.2f s wall, %.2f s CPU, peak RSS %.0f MiB; sign "
                "disagreements: %ld of %ld voxels > 1 voxel from the surface\n",
                vol.grid.size[0], vol.grid.size[1], vol.grid.size[2], vol.grid.spacing[0], vol.grid.spacing[1],
                vol.grid.spacing[2], wall, cpu, peak_mib(), far_bad, far);
  } catch (const std::exception& e) {
    std::printf("CT: %s\n", e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  bool real = true, scipy = true;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--no-real")) real = false;
    if (!std::strcmp(argv[a], "--no-scipy")) scipy = false;
    if (!std::strcmp(argv[a], "--alpha") && a + 1 < argc) g_alpha = std::atof(argv[++a]);
    if (!std::strcmp(argv[a], "--knots") && a + 1 < argc) g_knots = std::atoi(argv[++a]);
    if (!std::strcmp(argv[a], "--where") && a + 1 < argc) g_where = std::atoi(argv[++a]);
  }
  accuracy_table();
  if (real) real_data(scipy);
  return 0;
}
