#include "lib/sdm/sdm_from_mask.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "lib/numerics/edt.h"
#include "lib/core/error.h"

using isotet::SdmFromMaskOptions;
using isotet::Volume;

namespace {

using Field = std::function<double(const Eigen::Vector3d&)>;  // exact signed distance, world

// Signed distance to the ellipsoid Σ (xᵢ/aᵢ)² = 1 (Eberly's bisection on the root of the
// closest-point equation, first octant by symmetry).
double ellipsoid_distance(const Eigen::Vector3d& axes, Eigen::Vector3d p) {
  p = p.cwiseAbs();
  const double inside_value = (p.cwiseQuotient(axes)).squaredNorm() - 1.0;
  // Closest point x = a²p/(a² + t); find t with Σ (aᵢpᵢ/(aᵢ² + t))² = 1.
  auto g = [&](double t) {
    double s = 0;
    for (int a = 0; a < 3; ++a) {
      const double r = axes[a] * p[a] / (axes[a] * axes[a] + t);
      s += r * r;
    }
    return s - 1.0;
  };
  const double amin = axes.minCoeff();
  double lo = -amin * amin + 1e-12 * amin * amin, hi = p.norm() * axes.maxCoeff() + 1.0;
  if (inside_value < 0) hi = 0;
  else lo = 0;
  // On the axis of the smallest semi-axis inside, lo may not bracket; bisection still converges
  // to the nearest root in the bracket, which is the closest point for points off the medial sheet.
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (g(mid) > 0) lo = mid;
    else hi = mid;
  }
  const double t = 0.5 * (lo + hi);
  Eigen::Vector3d x;
  for (int a = 0; a < 3; ++a) x[a] = axes[a] * axes[a] * p[a] / (axes[a] * axes[a] + t);
  const double d = (p - x).norm();
  return inside_value < 0 ? -d : d;
}

// A mask sampled from a field at the voxel centres (inside where the field is < 0).
Volume voxelise(const std::array<int, 3>& size, const Eigen::Vector3d& spacing, const Field& f) {
  Volume v;
  v.grid.size = size;
  v.grid.spacing = spacing;
  v.grid.origin = Eigen::Vector3d(-3.0, 2.0, 1.0);
  v.type = isotet::ScalarType::UInt8;
  v.values.resize(v.grid.sample_count());
  for (int k = 0; k < size[2]; ++k)
    for (int j = 0; j < size[1]; ++j)
      for (int i = 0; i < size[0]; ++i) v.at(i, j, k) = f(v.grid.world(i, j, k)) < 0 ? 1 : 0;
  return v;
}

struct Errors {
  double mean = 0, max = 0;
  int count = 0;
};

// Errors (voxels of the smallest spacing) over the voxels with |truth| <= 3 voxels.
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
  e.mean = sum / std::max(1, e.count);
  return e;
}

// The errors of METHOD.md's Φ_zc (0 on the zero-crossing voxels), for comparison.
Volume unshifted_phi_zc(const Volume& mask) {
  std::vector<std::uint8_t> inside(mask.values.size());
  for (std::size_t n = 0; n < inside.size(); ++n) inside[n] = mask.values[n] != 0;
  Volume v = mask;
  v.values = isotet::zero_crossing_distance(inside, mask.grid.size, mask.grid.spacing).phi;
  return v;
}

void check_accuracy(const char* name, const std::array<int, 3>& size, const Eigen::Vector3d& spacing,
                    const Field& truth, int knot_spacing = SdmFromMaskOptions{}.knot_spacing) {
  const Volume mask = voxelise(size, spacing, truth);
  const Errors zc = band_errors(unshifted_phi_zc(mask), truth);
  SdmFromMaskOptions options;
  options.knot_spacing = knot_spacing;
  SdmFromMaskOptions raw_options = options;
  raw_options.raw = true;
  const Errors raw = band_errors(isotet::sdm_from_mask(mask, raw_options), truth);
  const Volume sdm = isotet::sdm_from_mask(mask, options);
  const Errors fit = band_errors(sdm, truth);
  std::printf("sdm_from_mask %-18s K=%d band voxels %5d  Phi_zc mean %.3f max %.3f | shifted mean %.3f max %.3f | fitted mean %.3f max %.3f\n",
              name, knot_spacing, fit.count, zc.mean, zc.max, raw.mean, raw.max, fit.mean, fit.max);
  CHECK(fit.count > 1000);
  CHECK(fit.mean <= 0.15);
  CHECK(2 * fit.mean <= zc.mean);
  // The sign follows the mask at every voxel centre.
  for (std::size_t n = 0; n < sdm.values.size(); ++n) REQUIRE((sdm.values[n] < 0) == (mask.values[n] != 0));
  CHECK(sdm.grid.origin == mask.grid.origin);
  CHECK(sdm.grid.spacing == mask.grid.spacing);
  CHECK(sdm.grid.size == mask.grid.size);
  // Errors are in voxels of the smallest spacing, also on the anisotropic grid: the dead zone of
  // each voxel comes from its crossing edges (the fine ones bound it where the surface is oblique).
  CHECK(fit.max <= 0.5);
  CHECK(2 * fit.mean <= raw.mean);
}

const Eigen::Vector3d kCentre(13.27, 19.61, 17.93);  // off the lattice: no symmetric voxelisation

}  // namespace

TEST_CASE("sdm_from_mask: sphere of radius 12 voxels within 0.15 mean / 0.5 max in the band") {
  const Eigen::Vector3d c = Eigen::Vector3d(-3.0, 2.0, 1.0) + kCentre;
  check_accuracy("sphere r=12", {33, 34, 35}, Eigen::Vector3d::Ones(),
                 [c](const Eigen::Vector3d& p) { return (p - c).norm() - 12.0; });
}

TEST_CASE("sdm_from_mask: sphere of radius 30 voxels within 0.15 mean / 0.5 max in the band") {
  const Eigen::Vector3d c(36.3, 35.6, 36.8);  // the bench's centre: bottom pole 0.2 voxel above a slice
  check_accuracy("sphere r=30", {73, 72, 74}, Eigen::Vector3d::Ones(),
                 [c](const Eigen::Vector3d& p) { return (p - c).norm() - 30.0; });
}

TEST_CASE("sdm_from_mask: torus R=11 r=5 within 0.15 mean / 0.5 max in the band") {
  const Eigen::Vector3d c = Eigen::Vector3d(-3.0, 2.0, 1.0) + Eigen::Vector3d(20.3, 19.8, 10.6);
  check_accuracy("torus R=11 r=5", {41, 40, 22}, Eigen::Vector3d::Ones(), [c](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = p - c;
    const double ring = std::hypot(q[0], q[1]) - 11.0;
    return std::hypot(ring, q[2]) - 5.0;
  });
}

TEST_CASE("sdm_from_mask: ellipsoid with spacing 1x1x2.5 within 0.15 mean / 0.5 max in the band") {
  const Eigen::Vector3d c = Eigen::Vector3d(-3.0, 2.0, 1.0) + Eigen::Vector3d(17.2, 14.7, 21.4);
  const Eigen::Vector3d axes(13.0, 9.5, 15.0);
  check_accuracy("ellipsoid 1x1x2.5", {35, 30, 18}, Eigen::Vector3d(1, 1, 2.5),
                 [c, axes](const Eigen::Vector3d& p) { return ellipsoid_distance(axes, p - c); });
}

namespace {

Volume box_mask(const std::array<int, 3>& size) {
  Volume v;
  v.grid.size = size;
  v.type = isotet::ScalarType::Int16;
  v.values.assign(v.grid.sample_count(), 0.0);
  return v;
}

std::string message_of(const Volume& v, const SdmFromMaskOptions& o) {
  try {
    isotet::sdm_from_mask(v, o);
  } catch (const isotet::InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("sdm_from_mask: bad input is an InputError naming the data") {
  Volume v = box_mask({6, 5, 4});
  SdmFromMaskOptions o;
  o.name = "m.nii";
  CHECK(message_of(v, o) == "m.nii: empty mask: no voxel selected (non-zero)");
  for (double& x : v.values) x = 2;
  CHECK(message_of(v, o) == "m.nii: full mask: every voxel is selected (non-zero), nothing is outside");
  v.values[7] = 0;
  o.label = 3;
  CHECK(message_of(v, o) == "m.nii: label 3 is absent (values present: 0, 2)");
  o.label.reset();
  o.threshold = 5;
  CHECK(message_of(v, o) == "m.nii: empty mask: no voxel selected (threshold 5)");
  o.label = 2;
  CHECK(message_of(v, o) == "m.nii: give a label or a threshold, not both");
  o.threshold.reset();
  o.knot_spacing = 0;
  CHECK(message_of(v, o) == "m.nii: knot spacing must be 1, 2, 3 or 4");
  o.knot_spacing = 2;
  o.band = 0.5;
  CHECK(message_of(v, o) == "m.nii: band must be in [1, 50] voxels");
  o.band = 3;
  const Volume flat = box_mask({6, 5, 1});
  CHECK(message_of(flat, o) == "m.nii: a 2-D image (size 1 along axis 2); sdm-from-mask needs a 3-D volume");
  v.values[3] = NAN;
  CHECK(message_of(v, o).find("m.nii: sample 3 is NaN") == 0);
}

TEST_CASE("sdm_from_mask: object touching the border is closed, label selection, raw distances") {
  // Label 2 fills the slab k <= 5 of a 12x11x12 grid (touches five faces); label 1 is elsewhere.
  Volume v = box_mask({12, 11, 12});
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 11; ++j)
      for (int i = 0; i < 12; ++i) v.at(i, j, k) = k <= 5 ? 2 : (i == 5 && j == 4 && k == 10 ? 1 : 0);
  SdmFromMaskOptions o;
  o.label = 2;
  o.raw = true;
  const Volume raw = isotet::sdm_from_mask(v, o);
  // Plane between k = 5 and 6: the shifted Φ_zc is exact for axis-aligned faces.
  CHECK(raw.at(5, 4, 5) == -0.5);
  CHECK(raw.at(5, 4, 6) == 0.5);
  CHECK(raw.at(5, 4, 10) == 4.5);
  CHECK(raw.at(5, 4, 0) == -0.5);  // the bottom face is closed by the padding
  CHECK(raw.at(5, 4, 1) == -1.5);
  o.raw = false;
  const Volume fitted = isotet::sdm_from_mask(v, o);
  // A 12x11x6 box is only three knots thick: the fit keeps its faces within 0.35 voxel.
  for (int k = 0; k < 12; ++k) {
    const double expected = k <= 5 ? std::max(k - 5.5, -0.5 - k) : k - 5.5;
    CHECK(std::abs(fitted.at(5, 4, k) - expected) <= 0.35);
    CHECK((fitted.at(5, 4, k) < 0) == (k <= 5));
  }
}

TEST_CASE("sdm_from_mask: several components and a one-voxel-thin plate keep the mask's sign") {
  Volume v = box_mask({30, 24, 20});
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 30; ++i) {
        const bool ball = std::hypot(i - 8.3, j - 11.6, k - 9.8) < 5.5;
        const bool plate = i == 21 && j >= 4 && j <= 19 && k >= 3 && k <= 16;
        v.at(i, j, k) = ball || plate ? 1 : 0;
      }
  const Volume sdm = isotet::sdm_from_mask(v);
  for (std::size_t n = 0; n < v.values.size(); ++n) REQUIRE((sdm.values[n] < 0) == (v.values[n] != 0));
  CHECK(sdm.at(21, 12, 10) < 0);
  CHECK(sdm.at(21, 12, 10) >= -0.6);  // the plate's faces are at ±0.5
  // The ball (radius 5.5 voxels, 6 knots across) at the figure the header claims: within 0.5
  // voxel of the exact distance over the band |Φ| <= 3 (measured 0.39), checked at every voxel of
  // its half of the volume (the plate, 7.5 voxels from the ball's surface, is not in its band);
  // its centre voxel, outside the band (the shifted Φ_zc), within 0.5 as well (measured 0.34).
  double worst_band = 0;
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 16; ++i) {
        const double exact = std::hypot(i - 8.3, j - 11.6, k - 9.8) - 5.5;
        if (std::abs(exact) <= 3) worst_band = std::max(worst_band, std::abs(sdm.at(i, j, k) - exact));
      }
  CHECK(worst_band <= 0.5);
  CHECK(std::abs(sdm.at(8, 12, 10) - (std::hypot(0.3, 0.4, 0.2) - 5.5)) <= 0.5);
  CHECK(sdm.at(14, 12, 10) > 0);
}

TEST_CASE("sdm_from_mask: the result does not depend on the thread count") {
  const Eigen::Vector3d c(9.4, 10.2, 8.7);
  Volume v = voxelise({20, 21, 19}, Eigen::Vector3d(1, 1, 1.5), [c](const Eigen::Vector3d& p) {
    return (p - Eigen::Vector3d(-3.0, 2.0, 1.0) - c).norm() - 6.5;
  });
  const Volume a = isotet::sdm_from_mask(v);
#ifdef _OPENMP
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Volume b = isotet::sdm_from_mask(v);
  omp_set_num_threads(std::max(3, threads));
  const Volume d = isotet::sdm_from_mask(v);
  omp_set_num_threads(threads);
  CHECK(a.values == b.values);
  CHECK(a.values == d.values);
#else
  const Volume b = isotet::sdm_from_mask(v);
  CHECK(a.values == b.values);
#endif
}

TEST_CASE("sdm_from_mask: largest_component keeps the biggest 6-connected part only") {
  // A ball (radius 5.5), a smaller ball (3.5) and a stray voxel: with the option only the big
  // ball is inside, and the rest is measured against it.
  Volume v = box_mask({30, 24, 20});
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 30; ++i)
        v.at(i, j, k) = std::hypot(i - 8.3, j - 11.6, k - 9.8) < 5.5 || std::hypot(i - 22.0, j - 12.0, k - 10.0) < 3.5;
  v.at(26, 20, 16) = 1;
  isotet::SdmFromMaskOptions o;
  const Volume all = isotet::sdm_from_mask(v, o);
  CHECK(all.at(22, 12, 10) < 0);
  CHECK(all.at(26, 20, 16) < 0);
  o.largest_component = true;
  std::vector<std::string> log;
  o.log = [&](const std::string& line) { log.push_back(line); };
  const Volume big = isotet::sdm_from_mask(v, o);
  CHECK(big.at(8, 12, 10) < 0);
  CHECK(big.at(22, 12, 10) > 0);  // the small ball is outside now, at its distance from the big one
  CHECK(big.at(22, 12, 10) == doctest::Approx(std::hypot(22.0 - 8.3, 12.0 - 11.6, 10.0 - 9.8) - 5.5).epsilon(0.1));
  CHECK(big.at(26, 20, 16) > 0);
  for (std::size_t n = 0; n < v.values.size(); ++n) {
    REQUIRE(!(big.values[n] < 0 && !(all.values[n] < 0)));  // nothing new inside
    REQUIRE((big.values[n] < 0) == (v.values[n] != 0 && std::hypot(double(n % 30) - 8.3, double(n / 30 % 24) - 11.6, double(n / 720) - 9.8) < 5.5));
  }
  bool logged = false;
  for (const auto& line : log) logged |= line.rfind("largest component: ", 0) == 0;
  CHECK(logged);
}
