#include "lib/compress/worst_tet_smoothing.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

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

// A BCC ball whose boundary vertices are pushed radially onto a sphere (each as far as its tets
// stay positive), which leaves flat tets at the surface; `on_sphere` counts the pushed ones.
constexpr double kBallRadius = 6.0;
const Eigen::Vector3d kBallCentre = Eigen::Vector3d::Constant(8.0);

TetMesh projected_ball(std::size_t& on_sphere) {
  const Eigen::Vector3d centre = kBallCentre;
  const double radius = kBallRadius;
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
  on_sphere = 0;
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
  return m;
}

// Options that slide boundary vertices on the ball's sphere (exact radial projection).
WorstTetSmoothingOptions sphere_options() {
  WorstTetSmoothingOptions options;
  options.project_to_surface = [](Eigen::Vector3d& p) {
    p = kBallCentre + kBallRadius * (p - kBallCentre).normalized();
    return true;
  };
  options.surface_normal = [](const Eigen::Vector3d& p) { return Eigen::Vector3d((p - kBallCentre).normalized()); };
  return options;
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
  const Eigen::Vector3d centre = kBallCentre;
  const double radius = kBallRadius;
  std::size_t on_sphere = 0;
  TetMesh m = projected_ball(on_sphere);
  const std::vector<bool> boundary = boundary_flags(m);
  REQUIRE(on_sphere > 100);
  const Figures before = figures_of(m);
  REQUIRE(before.inverted == 0);
  const TetMesh original = m;

  WorstTetSmoothingOptions options = sphere_options();
  options.joint_rounds = 0;  // the sweeps' own sliding (the joint rounds' is tested below)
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

TEST_CASE("worst-tet smoothing: joint rounds go past where the one-vertex sweeps stall, no bound worse") {
  // The same input with and without joint rounds: the sweeps run first and identically, so the
  // joint result is never worse on any bound (every step keeps all four) and must be better on MiDA.
  auto compare = [](TetMesh input, const std::vector<bool>& boundary, WorstTetSmoothingOptions options,
                    double min_gain_deg, const std::string& what) {
    TetMesh sweeps_only = input;
    options.joint_rounds = 0;
    const WorstTetSmoothingResult a = isotet::smooth_worst_tets(sweeps_only, boundary, options);
    options.joint_rounds = WorstTetSmoothingOptions{}.joint_rounds;
    const WorstTetSmoothingResult b = isotet::smooth_worst_tets(input, boundary, options);
    const Figures fa = figures_of(sweeps_only), fb = figures_of(input);
    MESSAGE(what << ": sweeps only MiDA " << fa.min_da << ", MaDA " << fa.max_da << ", MaAR " << fa.max_ar
                 << "; with joint rounds MiDA " << fb.min_da << ", MaDA " << fb.max_da << ", MaAR " << fb.max_ar
                 << " (" << b.joint_rounds << " rounds, " << b.joint_accepted << " of " << b.joint_clusters
                 << " clusters kept)");
    CHECK(a.joint_rounds == 0);
    CHECK(b.joint_rounds >= 1);
    CHECK(b.joint_accepted >= 1);
    CHECK(fb.inverted == 0);
    CHECK(fb.min_da > fa.min_da + min_gain_deg);
    CHECK(fb.max_da <= fa.max_da + 1e-9);
    CHECK(fb.max_ar <= fa.max_ar * (1 + 1e-12));
    CHECK(fb.max_re <= fa.max_re * (1 + 1e-12));
    CHECK(b.min_dihedral_after == doctest::Approx(fb.min_da));
    return input;
  };
  // Measured: block 44.7 -> 60.0 deg; ball 11.5 -> 31.5 (23.4 when the ball's boundary vertices
  // off the sphere, whose projection would invert a tet, are not held: their clusters then fail).
  TetMesh block = perturbed_block(0.3);
  compare(block, boundary_flags(block), {}, 10.0, "perturbed block");
  // Every vertex constrained, the map the identity: the joint rounds' variables are then all of a
  // constrained vertex's three directions, so the gain is the free block's.
  WorstTetSmoothingOptions identity;
  identity.fixed.assign(block.vertices.size(), false);
  const std::vector<bool> block_boundary = boundary_flags(block);
  for (std::size_t v = 0; v < block.vertices.size(); ++v) identity.fixed[v] = !block_boundary[v];
  identity.constrained_move = [](int, const Eigen::Vector3d&, Eigen::Vector3d&) { return true; };
  compare(block, block_boundary, identity, 10.0, "perturbed block, constrained by the identity");

  std::size_t on_sphere = 0;
  const TetMesh ball = projected_ball(on_sphere);
  const std::vector<bool> boundary = boundary_flags(ball);
  const TetMesh smoothed = compare(ball, boundary, sphere_options(), 15.0, "projected ball");
  // Boundary vertices that moved are on the sphere (the projection), the connectivity is the input's.
  for (std::size_t v = 0; v < ball.vertices.size(); ++v)
    if (boundary[v] && smoothed.vertices[v] != ball.vertices[v])
      CHECK(std::abs((smoothed.vertices[v] - kBallCentre).norm() - kBallRadius) < 1e-9);
  CHECK(smoothed.tets == ball.tets);

  // The same with every boundary vertex constrained, its map the sphere's projection: the joint
  // rounds move constrained vertices too (their variables span what the map keeps). Measured:
  // 11.3 -> 32.6 deg.
  WorstTetSmoothingOptions constrained = sphere_options();
  constrained.fixed = boundary;
  constrained.constrained_move = [](int, const Eigen::Vector3d&, Eigen::Vector3d& to) {
    to = kBallCentre + kBallRadius * (to - kBallCentre).normalized();
    return true;
  };
  const TetMesh slid = compare(ball, boundary, constrained, 10.0, "projected ball, constrained to the sphere");
  for (std::size_t v = 0; v < ball.vertices.size(); ++v)
    if (boundary[v] && slid.vertices[v] != ball.vertices[v])
      CHECK(std::abs((slid.vertices[v] - kBallCentre).norm() - kBallRadius) < 1e-9);
}

TEST_CASE("worst-tet smoothing: joint rounds keep fixed vertices, and give the same mesh on 1 or more threads") {
  std::size_t on_sphere = 0;
  const TetMesh ball = projected_ball(on_sphere);
  const std::vector<bool> boundary = boundary_flags(ball);
  WorstTetSmoothingOptions options = sphere_options();
  options.joint_max_tets = 30;  // smaller clusters: the properties do not depend on their size
  // Fix every other boundary vertex and a few interior ones.
  options.fixed.assign(ball.vertices.size(), false);
  for (std::size_t v = 0; v < ball.vertices.size(); v += 2) options.fixed[v] = boundary[v] || v % 14 == 0;
  TetMesh a = ball;
  const WorstTetSmoothingResult ra = isotet::smooth_worst_tets(a, boundary, options);
  CHECK(ra.joint_accepted >= 1);
  for (std::size_t v = 0; v < ball.vertices.size(); ++v)
    if (options.fixed[v]) CHECK(a.vertices[v] == ball.vertices[v]);
#ifdef _OPENMP
  const int threads = omp_get_max_threads();
  for (int n : {1, 3}) {
    omp_set_num_threads(n);
    TetMesh b = ball;
    isotet::smooth_worst_tets(b, boundary, options);
    CHECK(b.vertices == a.vertices);
  }
  omp_set_num_threads(threads);
#endif
}

TEST_CASE("worst-tet smoothing: constrained vertices move only through their map: corners stay, curves and patches hold") {
  // The projected ball with every boundary vertex constrained. Run 1: all are patch vertices (their
  // map is the sphere's projection): moving them beats holding them (measured 32.6 against 30.5 deg).
  // Run 2: three kinds by index: a corner (its map returns its start), a curve (its start's latitude
  // circle: z kept) and a patch: each stays on its own set. (Run 2's MiDA is not compared with
  // holding: the held corners make the result a different local optimum, 29.9 against 30.5 deg.)
  std::size_t on_sphere = 0;
  const TetMesh ball = projected_ball(on_sphere);
  const std::vector<bool> boundary = boundary_flags(ball);
  WorstTetSmoothingOptions options = sphere_options();
  options.fixed = boundary;
  TetMesh held = ball;
  isotet::smooth_worst_tets(held, boundary, options);
  const Figures fh = figures_of(held);
  auto on_ball = [](const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return kBallCentre + kBallRadius * (p - kBallCentre).normalized();
  };
  auto check_bounds = [](const Figures& f, const WorstTetSmoothingResult& r) {
    CHECK(f.inverted == 0);
    CHECK(f.min_da >= r.min_dihedral_before);
    CHECK(f.max_da <= r.max_dihedral_before + 1e-9);
    CHECK(f.max_ar <= r.max_aspect_ratio_before * (1 + 1e-12));
    CHECK(f.max_re <= r.max_radius_edge_before * (1 + 1e-12));
  };

  options.constrained_move = [&](int, const Eigen::Vector3d&, Eigen::Vector3d& to) {
    to = on_ball(to);
    return true;
  };
  TetMesh patches = ball;
  const WorstTetSmoothingResult rp = isotet::smooth_worst_tets(patches, boundary, options);
  const Figures fp = figures_of(patches);
  MESSAGE("constrained ball: held MiDA " << fh.min_da << ", MaDA " << fh.max_da << "; patch vertices moved on the sphere: MiDA "
                                         << fp.min_da << ", MaDA " << fp.max_da << " (" << rp.joint_accepted << " of "
                                         << rp.joint_clusters << " clusters kept)");
  check_bounds(fp, rp);
  CHECK(fp.min_da > fh.min_da + 1.0);
  std::size_t slid = 0;
  for (std::size_t v = 0; v < ball.vertices.size(); ++v)
    if (boundary[v] && patches.vertices[v] != ball.vertices[v]) {
      ++slid;
      CHECK(std::abs((patches.vertices[v] - kBallCentre).norm() - kBallRadius) < 1e-9);
    }
  CHECK(slid > 0);

  options.constrained_move = [&](int v, const Eigen::Vector3d&, Eigen::Vector3d& to) {
    const Eigen::Vector3d& start = ball.vertices[std::size_t(v)];
    if (v % 3 == 0) {
      to = start;
    } else if (v % 3 == 1) {  // the circle z = start.z on the sphere: (x, y) scaled to its radius
      const double height = start.z() - kBallCentre.z();
      const double radius = std::sqrt(std::max(0.0, kBallRadius * kBallRadius - height * height));
      Eigen::Vector2d xy(to.x() - kBallCentre.x(), to.y() - kBallCentre.y());
      if (!(xy.norm() > 0)) return false;
      xy *= radius / xy.norm();
      to = kBallCentre + Eigen::Vector3d(xy.x(), xy.y(), height);
    } else {
      to = on_ball(to);
    }
    return true;
  };
  TetMesh kinds = ball;
  const WorstTetSmoothingResult rk = isotet::smooth_worst_tets(kinds, boundary, options);
  check_bounds(figures_of(kinds), rk);
  CHECK(figures_of(kinds).min_da > rk.min_dihedral_before + 20.0);
  std::size_t moved_kind[3] = {0, 0, 0};
  for (std::size_t v = 0; v < ball.vertices.size(); ++v) {
    if (!boundary[v]) continue;
    const Eigen::Vector3d& p = kinds.vertices[v];
    if (p == ball.vertices[v]) continue;
    ++moved_kind[v % 3];
    CHECK(std::abs((p - kBallCentre).norm() - kBallRadius) < 1e-9);
    if (v % 3 == 1) CHECK(std::abs(p.z() - ball.vertices[v].z()) < 1e-12);
  }
  MESSAGE("three kinds: moved " << moved_kind[0] << " corner, " << moved_kind[1] << " curve and " << moved_kind[2]
                                << " patch vertices; MiDA " << figures_of(kinds).min_da);
  CHECK(moved_kind[0] == 0);  // corners never move
  CHECK(moved_kind[1] > 0);
  CHECK(moved_kind[2] > 0);
}
