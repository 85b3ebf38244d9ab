#include "lib/compress/worst_tet_smoothing.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "lib/numerics/tet_measures.h"
#include "tests/support/compress_test_meshes.h"

using isotet::TetMesh;
using isotet::WorstTetSmoothingOptions;
using isotet::WorstTetSmoothingResult;

namespace {

struct Figures {
  double max_ar = 0, min_da = 180, max_da = 0, max_re = 0;
  std::size_t inverted = 0;
};

Figures figures_of(const TetMesh& m) {
  Figures f;
  for (const auto& t : m.tets) {
    const isotet::TetShape s =
        isotet::tet_shape(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], m.vertices[t[3]]);
    f.max_ar = std::max(f.max_ar, s.aspect_ratio);
    f.min_da = std::min(f.min_da, s.min_dihedral_deg);
    f.max_da = std::max(f.max_da, s.max_dihedral_deg);
    f.max_re = std::max(f.max_re, s.radius_edge);
    f.inverted += s.six_signed_volume <= 0;
  }
  return f;
}

std::vector<bool> boundary_flags(const TetMesh& m) {
  std::vector<bool> flags(m.vertices.size(), false);
  for (int v : isotet::boundary_vertices(isotet::boundary_faces(m))) flags[std::size_t(v)] = true;
  return flags;
}

// A BCC block (spacing 1) whose interior vertices are displaced by up to `amplitude` per axis
// (fixed seed; each coordinate drawn in its own statement, so the order is defined).
TetMesh perturbed_block(double amplitude) {
  TetMesh m = isotet::test::bcc_block(Eigen::Vector3d::Zero(), 5, 1.0);
  const std::vector<bool> boundary = boundary_flags(m);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    if (boundary[v]) continue;
    for (int axis = 0; axis < 3; ++axis) {
      const double d = u(rng);
      m.vertices[v][axis] += d;
    }
  }
  return m;
}

}  // namespace

TEST_CASE("worst-tet smoothing: a perturbed BCC block gets better MaAR and MiDA, never a worse bound") {
  TetMesh m = perturbed_block(0.2);
  const std::vector<bool> boundary = boundary_flags(m);
  const Figures before = figures_of(m);
  REQUIRE(before.inverted == 0);
  const TetMesh original = m;
  const WorstTetSmoothingResult r = isotet::smooth_worst_tets(m, boundary);
  const Figures after = figures_of(m);
  MESSAGE("perturbed block: MaAR " << before.max_ar << " -> " << after.max_ar << ", MiDA " << before.min_da << " -> "
                                   << after.min_da << ", MaDA " << before.max_da << " -> " << after.max_da << ", "
                                   << r.moves << " moves, " << r.sweeps << " sweeps");
  CHECK(after.inverted == 0);
  CHECK(r.moves > 0);
  // Each measure's bound moves the right way, and clearly so for the two the block starts worst in.
  CHECK(after.max_ar < 0.9 * before.max_ar);
  CHECK(after.min_da > before.min_da + 2.0);
  CHECK(after.max_da <= before.max_da);
  CHECK(after.max_re <= before.max_re);
  // The result's figures are the mesh's.
  CHECK(r.max_aspect_ratio_before == doctest::Approx(before.max_ar));
  CHECK(r.max_aspect_ratio_after == doctest::Approx(after.max_ar));
  CHECK(r.min_dihedral_after == doctest::Approx(after.min_da));
  // Without a surface projection, boundary vertices stay put; connectivity never changes.
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (boundary[v]) CHECK(m.vertices[v] == original.vertices[v]);
  CHECK(m.tets == original.tets);
}

TEST_CASE("worst-tet smoothing: deterministic, and a no-op on an unperturbed BCC block's worst tets") {
  TetMesh a = perturbed_block(0.2), b = perturbed_block(0.2);
  isotet::smooth_worst_tets(a, boundary_flags(a));
  isotet::smooth_worst_tets(b, boundary_flags(b));
  CHECK(a.vertices == b.vertices);

  // An exact BCC block: all tets alike; the search may move vertices only if it improves a
  // bound, so the figures cannot get worse.
  TetMesh exact = isotet::test::bcc_block(Eigen::Vector3d::Zero(), 4, 1.0);
  const Figures before = figures_of(exact);
  const TetMesh untouched = exact;
  isotet::smooth_worst_tets(exact, boundary_flags(exact));
  const Figures after = figures_of(exact);
  CHECK(exact.vertices == untouched.vertices);  // a no-op: no vertex moved
  CHECK(exact.tets == untouched.tets);
  CHECK(after.max_ar <= before.max_ar + 1e-12);
  CHECK(after.min_da >= before.min_da - 1e-12);
  CHECK(after.max_da <= before.max_da + 1e-12);
  CHECK(after.max_re <= before.max_re + 1e-12);
}

TEST_CASE("worst-tet smoothing: boundary vertices slide on the surface they are projected to") {
  // A BCC ball whose boundary vertices are pushed radially onto a sphere (each as far as its tets
  // stay positive), which leaves flat tets at the surface; the smoother may slide boundary
  // vertices, with an exact radial projection.
  const Eigen::Vector3d centre = Eigen::Vector3d::Constant(8.0);
  const double radius = 6.0;
  auto sphere = [&](const Eigen::Vector3d& x) { return (x - centre).norm() - radius; };
  TetMesh m = isotet::test::bcc_candidate(Eigen::Vector3d::Zero(), 16, 1.0, sphere);
  const std::vector<bool> boundary = boundary_flags(m);
  std::vector<std::vector<int>> tets_of(m.vertices.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int v : m.tets[t]) tets_of[std::size_t(v)].push_back(int(t));
  auto star_positive = [&](int v) {
    for (int t : tets_of[std::size_t(v)]) {
      const auto& q = m.tets[std::size_t(t)];
      if (!(isotet::six_signed_volume(m.vertices[q[0]], m.vertices[q[1]], m.vertices[q[2]], m.vertices[q[3]]) > 0))
        return false;
    }
    return true;
  };
  std::size_t on_sphere = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    if (!boundary[v]) continue;
    const Eigen::Vector3d start = m.vertices[v];
    m.vertices[v] = centre + radius * (start - centre).normalized();
    if (star_positive(int(v))) {
      ++on_sphere;
    } else {
      m.vertices[v] = start;
    }
  }
  REQUIRE(on_sphere > 100);
  const Figures before = figures_of(m);
  REQUIRE(before.inverted == 0);
  const TetMesh original = m;

  WorstTetSmoothingOptions options;
  options.project_to_surface = [&](Eigen::Vector3d& p) {
    p = centre + radius * (p - centre).normalized();
    return true;
  };
  options.surface_normal = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d((p - centre).normalized()); };
  const WorstTetSmoothingResult r = isotet::smooth_worst_tets(m, boundary, options);
  const Figures after = figures_of(m);
  MESSAGE("projected ball: MaAR " << before.max_ar << " -> " << after.max_ar << ", MiDA " << before.min_da << " -> "
                                  << after.min_da << ", " << r.moves << " moves");
  CHECK(after.inverted == 0);
  CHECK(after.max_ar < before.max_ar);
  CHECK(after.min_da > before.min_da);
  CHECK(after.max_da <= before.max_da);
  CHECK(after.max_re <= before.max_re);
  // Every boundary vertex that moved went through the projection: it is on the sphere.
  std::size_t slid = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    if (!boundary[v] || m.vertices[v] == original.vertices[v]) continue;
    CHECK(std::abs((m.vertices[v] - centre).norm() - radius) < 1e-9);
    ++slid;
  }
  CHECK(slid > 0);
}
