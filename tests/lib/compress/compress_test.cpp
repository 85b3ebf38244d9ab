#include "lib/compress/compress.h"

#include <doctest/doctest.h>

#include <memory>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <random>
#include <numeric>
#include <map>
#include <cstring>
#include <functional>
#include <omp.h>
#include <string>
#include <vector>

#include "lib/core/error.h"
#include "lib/numerics/bspline.h"
#include "lib/numerics/tet_measures.h"
#include "tests/support/compress_test_meshes.h"
#include "tests/support/fidelity.h"
#include "tests/test_support.h"

using isotet::CompressOptions;
using isotet::CompressResult;
using isotet::TetMesh;
using namespace isotet::test;

namespace {

// Fidelity bounds, sampled both ways against the exact surfaces (tests/support/fidelity.h).
// A flat face of circumradius rho with its corners on a sphere of radius R lies within
// R - sqrt(R^2 - rho^2) of it: 0.07 voxel for rho = 1.2 (h = 2) and R = 10. Measured (r_eig, r_log):
// sphere max 0.057 / 0.056, mean 0.027 both ways; torus (r_eig, r_tr; world units, h = 1.6, minor
// radius 4) max 0.125 / 0.124, mean 0.020.
constexpr double kSphereFidelityMax = 0.075, kSphereFidelityMean = 0.035;
constexpr double kTorusFidelityMax = 0.16, kTorusFidelityMean = 0.03;

// A sphere of radius 10 voxels, BCC spacing 2 voxels, tets kept when their centroid lies within
// radius + h: the candidate boundary lies outside the sphere, as candidate-bcc's does.
struct SphereCase {
  isotet::Sdm sdm;
  TetMesh candidate;
  Eigen::Vector3d centre;
  double radius = 10.0, h = 2.0;
};

SphereCase sphere_case() {
  SphereCase s;
  s.centre = Eigen::Vector3d::Constant(16.0);
  isotet::Grid grid;
  grid.size = {33, 33, 33};
  auto sphere = [&](const Eigen::Vector3d& x) { return (x - s.centre).norm() - s.radius; };
  s.sdm = sampled_sdm(grid, sphere);
  s.candidate = bcc_candidate(Eigen::Vector3d::Constant(2.0), 14, s.h, sphere);
  return s;
}

// A torus (major radius 9, minor 4) on an anisotropic grid (voxels 0.8 × 1 × 1.2, smallest 0.8)
// with a rotated direction matrix; lattice spacing h = 1.6 (two voxels).
struct TorusCase {
  isotet::Sdm sdm;
  TetMesh candidate;
  Eigen::Vector3d centre;
  std::function<double(const Eigen::Vector3d&)> exact;  // the torus's signed distance
};

TorusCase torus_case() {
  TorusCase t;
  isotet::Grid grid;
  grid.size = {40, 32, 20};
  grid.spacing = Eigen::Vector3d(0.8, 1.0, 1.2);
  grid.directions = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 0, 1)).toRotationMatrix();
  grid.origin = Eigen::Vector3d(0, 0, 0);
  const Eigen::Vector3d centre = grid.world(Eigen::Vector3d(19.5, 15.5, 9.5));
  auto torus = [centre](const Eigen::Vector3d& x) {
    const Eigen::Vector3d p = x - centre;
    const double ring = std::hypot(p(0), p(1)) - 9.0;
    return std::hypot(ring, p(2)) - 4.0;
  };
  t.sdm = sampled_sdm(grid, torus);
  t.centre = centre;
  t.exact = torus;
  t.candidate = bcc_candidate(centre - Eigen::Vector3d(15, 15, 8), 20, 1.6, torus);
  return t;
}

std::size_t inverted_tets(const TetMesh& m) {
  std::size_t n = 0;
  for (const auto& t : m.tets)
    n += isotet::six_signed_volume(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], m.vertices[t[3]]) <= 0;
  return n;
}

double mida(const TetMesh& m) {
  double lo = 180;
  for (const auto& t : m.tets)
    lo = std::min(lo, isotet::tet_measures(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], m.vertices[t[3]])
                          .min_dihedral_deg);
  return lo;
}

}  // namespace

TEST_CASE("compress: the BCC test block is a valid BCC mesh") {
  const TetMesh block = bcc_block(Eigen::Vector3d::Zero(), 3, 1.0);
  CHECK(block.tets.size() == 3 * 2 * 9 * 4);  // 3 axes × 2 × 3² cube pairs × 4 tets
  CHECK(inverted_tets(block) == 0);
  CHECK(mida(block) == doctest::Approx(60.0));  // BCC tets: dihedral angles 60° and 90°
  CHECK(isotet::mesh_volume(block) == doctest::Approx(216.0 / 12.0));  // each BCC tet has volume h³/12
}

TEST_CASE("compress: the sphere candidate has a closed manifold boundary and no four-boundary-node tet") {
  const SphereCase s = sphere_case();
  const auto faces = isotet::boundary_faces(s.candidate);
  CHECK(isotet::surface_topology(faces).closed_manifold());
  // Four boundary nodes, counted here from the boundary faces (not by the clean-up's own counter).
  std::vector<char> on_boundary(s.candidate.vertices.size(), 0);
  for (const auto& f : faces)
    for (int v : f) on_boundary[std::size_t(v)] = 1;
  std::size_t four = 0;
  for (const auto& t : s.candidate.tets)
    four += on_boundary[std::size_t(t[0])] && on_boundary[std::size_t(t[1])] && on_boundary[std::size_t(t[2])] &&
            on_boundary[std::size_t(t[3])];
  CHECK(four == 0);
  MESSAGE("sphere candidate: " << s.candidate.tets.size() << " tets, " << s.candidate.vertices.size() << " vertices, "
                               << isotet::boundary_vertices(faces).size() << " on the boundary");
}

TEST_CASE("compress: sphere candidate ends on the surface with good angles and no inversion") {
  const SphereCase s = sphere_case();
  std::vector<isotet::CovarianceMeasure> measures{isotet::CovarianceMeasure::Eig, isotet::CovarianceMeasure::Log};
  if (isotet::test::kSanitizerBuild) measures.pop_back();
  for (isotet::CovarianceMeasure measure : measures) {
    CAPTURE(std::string(isotet::covariance_measure_name(measure)));
    CompressOptions options;
    options.measure = measure;
    if (getenv("COMPRESS_LOG")) options.log = [](const std::string& l) { MESSAGE(l); };
    if (getenv("COMPRESS_GAMMA")) options.gamma = atof(getenv("COMPRESS_GAMMA"));
    if (getenv("COMPRESS_ROUNDS")) options.rounds = atoi(getenv("COMPRESS_ROUNDS"));
    const auto start = std::chrono::steady_clock::now();
    const CompressResult r = isotet::compress(s.candidate, s.sdm, options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    MESSAGE("sphere r=10 vox, h=2 vox, " << s.candidate.tets.size() << " tets, r_"
                                         << std::string(isotet::covariance_measure_name(measure)) << ": h " << r.spacing << ", MiDA "
                                         << r.min_dihedral_deg << ", MaDA " << r.max_dihedral_deg << ", max |phi| "
                                         << r.max_abs_phi_voxels << " vox, mean " << r.mean_abs_phi_voxels
                                         << " vox, iterations " << r.iterations << ", evaluations " << r.evaluations
                                         << ", cut back " << r.projection_limited << ", " << seconds << " s");
    CHECK(r.spacing == doctest::Approx(s.h));
    CHECK(inverted_tets(r.mesh) == 0);
    CHECK(r.max_abs_phi_voxels <= 0.1);
    CHECK(r.mean_abs_phi_voxels <= 0.02);
    // Step 2 projects every boundary vertex onto Φ = 0 (no step cut back on this sphere): on the
    // zero level to the projection's own tolerance, not only within the continuation's reach.
    CHECK(r.projection_limited == 0);
    CHECK(r.max_abs_phi_voxels <= isotet::kZeroLevelTolerance);
    CHECK(r.min_dihedral_deg == doctest::Approx(mida(r.mesh)));
    CHECK(r.min_dihedral_deg >= 20.0);
    CHECK(r.max_dihedral_deg <= 150.0);
    CHECK(r.mesh.tets == s.candidate.tets);
    // Fidelity against the exact sphere (not |Φ| of the B-spline compress projects onto), both ways
    // (METHOD.md "Fidelity"), in voxels (= world units here).
    const auto exact = [&](const Eigen::Vector3d& x) { return (x - s.centre).norm() - s.radius; };
    const auto to_surface = mesh_to_surface(r.mesh, exact);
    const auto to_mesh = surface_to_mesh(r.mesh, sphere_points(s.centre, s.radius, 2000));
    MESSAGE("sphere fidelity: mesh->sphere max " << to_surface.max << " mean " << to_surface.mean << ", sphere->mesh max "
                                                 << to_mesh.max << " mean " << to_mesh.mean);
    CHECK(to_surface.max <= kSphereFidelityMax);
    CHECK(to_surface.mean <= kSphereFidelityMean);
    CHECK(to_mesh.max <= kSphereFidelityMax);
    CHECK(to_mesh.mean <= kSphereFidelityMean);
  }
}

TEST_CASE("compress: torus on an anisotropic rotated grid, r_eig and r_tr") {
  const TorusCase t = torus_case();
  std::vector<isotet::CovarianceMeasure> measures{isotet::CovarianceMeasure::Eig, isotet::CovarianceMeasure::Tr};
  if (isotet::test::kSanitizerBuild) measures.pop_back();
  for (isotet::CovarianceMeasure measure : measures) {
    CAPTURE(std::string(isotet::covariance_measure_name(measure)));
    CompressOptions options;
    options.measure = measure;
    if (getenv("COMPRESS_LOG")) options.log = [](const std::string& l) { MESSAGE(l); };
    if (getenv("COMPRESS_GAMMA")) options.gamma = atof(getenv("COMPRESS_GAMMA"));
    if (getenv("COMPRESS_ROUNDS")) options.rounds = atoi(getenv("COMPRESS_ROUNDS"));
    const auto start = std::chrono::steady_clock::now();
    const CompressResult r = isotet::compress(t.candidate, t.sdm, options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    MESSAGE("torus 9/4, voxels 0.8/1/1.2, h 1.6, " << t.candidate.tets.size() << " tets, r_"
                                                << std::string(isotet::covariance_measure_name(measure)) << ": MiDA "
                                                << r.min_dihedral_deg << ", MaDA " << r.max_dihedral_deg
                                                << ", max |phi| " << r.max_abs_phi_voxels << " vox, mean "
                                                << r.mean_abs_phi_voxels << " vox, iterations " << r.iterations
                                                << ", cut back " << r.projection_limited << ", " << seconds << " s");
    CHECK(inverted_tets(r.mesh) == 0);
    CHECK(r.max_abs_phi_voxels <= 0.1);
    CHECK(r.mean_abs_phi_voxels <= 0.02);
    if (r.projection_limited == 0) CHECK(r.max_abs_phi_voxels <= isotet::kZeroLevelTolerance);
    CHECK(r.min_dihedral_deg >= 20.0);
    CHECK(r.max_dihedral_deg <= 150.0);
    CHECK(isotet::surface_topology(isotet::boundary_faces(r.mesh)).closed_manifold());
    {  // Fidelity against the exact torus, both ways (METHOD.md "Fidelity"), world units.
      const auto to_surface = mesh_to_surface(r.mesh, t.exact);
      const auto to_mesh = surface_to_mesh(r.mesh, torus_points(t.centre, 9.0, 4.0, 60, 24));
      MESSAGE("torus fidelity: mesh->torus max " << to_surface.max << " mean " << to_surface.mean << ", torus->mesh max "
                                                 << to_mesh.max << " mean " << to_mesh.mean);
      CHECK(to_surface.max <= kTorusFidelityMax);
      CHECK(to_surface.mean <= kTorusFidelityMean);
      CHECK(to_mesh.max <= kTorusFidelityMax);
      CHECK(to_mesh.mean <= kTorusFidelityMean);
    }
    // Step 4 (worst-tet smoothing) has work here: after the relaxation the AR-worst tets are not
    // the r-worst (lib/compress/worst_tet_smoothing.h). It lowers MaAR, worsens no bound, and its figures
    // are the result's (MaAR recomputed from the mesh).
    double max_ar = 0;
    for (const auto& q : r.mesh.tets)
      max_ar = std::max(max_ar, isotet::tet_measures(r.mesh.vertices[q[0]], r.mesh.vertices[q[1]], r.mesh.vertices[q[2]],
                                                     r.mesh.vertices[q[3]]).aspect_ratio);
    const isotet::WorstTetSmoothingResult& w = r.smoothing;
    MESSAGE("  step 4: " << w.moves << " moves, MaAR " << w.max_aspect_ratio_before << " -> " << w.max_aspect_ratio_after
                         << ", MiDA " << w.min_dihedral_before << " -> " << w.min_dihedral_after);
    CHECK(w.moves > 0);
    CHECK(w.max_aspect_ratio_after < 0.97 * w.max_aspect_ratio_before);
    CHECK(w.min_dihedral_after >= w.min_dihedral_before);
    CHECK(w.max_dihedral_after <= w.max_dihedral_before);
    CHECK(w.max_radius_edge_after <= w.max_radius_edge_before);
    CHECK(max_ar == doctest::Approx(w.max_aspect_ratio_after));
    CHECK(r.min_dihedral_deg == doctest::Approx(w.min_dihedral_after));
  }
}

TEST_CASE("compress: without projection the continuation alone gets close, with no inversion") {
  const SphereCase s = sphere_case();
  CompressOptions options;
  options.project_boundary = false;
  const CompressResult r = isotet::compress(s.candidate, s.sdm, options);
  CHECK(inverted_tets(r.mesh) == 0);
  CHECK(r.max_abs_phi_voxels < 0.1);
  CHECK(r.max_abs_phi_voxels > 1e-6);  // not projected
  CHECK(r.projection_limited == 0);
}

TEST_CASE("compress: the preconditioned solves reach the plain solves' minimum in fewer iterations (sphere, torus)") {
  // The continuation (w = 1 ... 1000) and the sliding solve (Σ r⁴ at w = 10⁴, where the boundary's
  // normal stiffness is 10⁷ times the tangential one), each run until it stalls, with L-BFGS'
  // scalar start and with the per-vertex metric: the same F (stated tolerance: the continuation
  // within 0.5 %, the sliding no higher), the sliding solve in under a third of the iterations.
  const SphereCase s = sphere_case();
  const TorusCase t = torus_case();
  struct Case {
    std::string name;
    const TetMesh* candidate;
    const isotet::Sdm* sdm;
  };
  for (const Case& c : {Case{"sphere", &s.candidate, &s.sdm}, Case{"torus", &t.candidate, &t.sdm}}) {
    if (isotet::test::kSanitizerBuild && c.name == "torus") continue;
    CAPTURE(c.name);
    CompressOptions options;
    options.project_boundary = false;
    options.max_iterations = 5000;
    options.slide_iterations = 5000;
    options.tolerance = 1e-7;
    options.precondition = false;
    const CompressResult plain = isotet::compress(*c.candidate, *c.sdm, options);
    options.precondition = true;
    const CompressResult pre = isotet::compress(*c.candidate, *c.sdm, options);
    REQUIRE(plain.phases.size() == 5);
    REQUIRE(pre.phases.size() == 5);
    const isotet::CompressPhase &plain_rounds = plain.phases[3], &pre_rounds = pre.phases[3];
    const isotet::CompressPhase &plain_slide = plain.phases[4], &pre_slide = pre.phases[4];
    int plain_continuation = 0, pre_continuation = 0;  // iterations of the four rounds
    for (int i = 0; i < 4; ++i) {
      plain_continuation += plain.phases[std::size_t(i)].iterations;
      pre_continuation += pre.phases[std::size_t(i)].iterations;
    }
    MESSAGE(c.name << ": continuation " << plain_continuation << " / " << pre_continuation << " iterations, F " << plain_rounds.objective << " / " << pre_rounds.objective
                   << ", sliding F " << plain_slide.objective << " in " << plain_slide.iterations
                   << " iterations / " << pre_slide.objective << " in " << pre_slide.iterations
                   << " (plain / preconditioned)");
    CHECK(inverted_tets(pre.mesh) == 0);
    CHECK(pre_rounds.objective == doctest::Approx(plain_rounds.objective).epsilon(0.005));
    CHECK(pre_slide.objective <= plain_slide.objective * (1.0 + 1e-9));
    CHECK(3 * pre_slide.iterations < plain_slide.iterations);  // measured: sphere 47 / 1009, torus 156 / 960
  }
}

TEST_CASE("compress: the result does not depend on the input's numbering, bit for bit") {
  // compress works in spatial order (lib/core/spatial_order.h), which only positions and
  // connectivity decide: a renumbered candidate gives the same positions, numbered as given.
  const SphereCase s = sphere_case();
  std::mt19937 random(11);
  std::vector<int> vertex_to(s.candidate.vertices.size()), tet_from(s.candidate.tets.size());
  std::iota(vertex_to.begin(), vertex_to.end(), 0);
  std::iota(tet_from.begin(), tet_from.end(), 0);
  std::shuffle(vertex_to.begin(), vertex_to.end(), random);
  std::shuffle(tet_from.begin(), tet_from.end(), random);
  TetMesh renumbered;
  renumbered.vertices.resize(s.candidate.vertices.size());
  for (std::size_t v = 0; v < vertex_to.size(); ++v) renumbered.vertices[std::size_t(vertex_to[v])] = s.candidate.vertices[v];
  for (int t : tet_from) {
    std::array<int, 4> tet = s.candidate.tets[std::size_t(t)];
    for (int& c : tet) c = vertex_to[std::size_t(c)];
    renumbered.tets.push_back(tet);
    renumbered.tet_labels.push_back(t);
  }
  CompressOptions options;
  options.rounds = 2;
  options.max_iterations = 30;
  const CompressResult given = isotet::compress(s.candidate, s.sdm, options);
  const CompressResult other = isotet::compress(renumbered, s.sdm, options);
  REQUIRE(other.mesh.tets == renumbered.tets);  // the caller's numbering and labels come back
  CHECK(other.mesh.tet_labels == renumbered.tet_labels);
  std::size_t differing = 0;
  for (std::size_t v = 0; v < vertex_to.size(); ++v)
    differing += std::memcmp(given.mesh.vertices[v].data(), other.mesh.vertices[std::size_t(vertex_to[v])].data(),
                             sizeof(Eigen::Vector3d)) != 0;
  CHECK(differing == 0);
  CHECK(given.objective == other.objective);
  CHECK(given.iterations == other.iterations);
}

TEST_CASE("compress: bit-identical result for 1 and 2 threads") {
  const SphereCase s = sphere_case();
  CompressOptions options;
  options.rounds = 2;
  options.max_iterations = 20;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const CompressResult one = isotet::compress(s.candidate, s.sdm, options);
  omp_set_num_threads(2);
  const CompressResult two = isotet::compress(s.candidate, s.sdm, options);
  omp_set_num_threads(threads);
  REQUIRE(one.mesh.vertices.size() == two.mesh.vertices.size());
  CHECK(std::memcmp(one.mesh.vertices.data(), two.mesh.vertices.data(),
                    one.mesh.vertices.size() * sizeof(Eigen::Vector3d)) == 0);
  CHECK(one.objective == two.objective);
  CHECK(one.iterations == two.iterations);
}

TEST_CASE("compress: bad input is rejected with InputError") {
  const SphereCase s = sphere_case();
  CompressOptions options;
  for (double gamma : {0.0, -1.0, std::nan("")}) {
    options.gamma = gamma;
    CHECK_THROWS_WITH_AS(isotet::compress(s.candidate, s.sdm, options), doctest::Contains("gamma must be positive"),
                         isotet::InputError);
  }
  options.gamma = 1.0;
  // An inverted tet.
  TetMesh inverted = s.candidate;
  std::swap(inverted.tets[5][0], inverted.tets[5][1]);
  CHECK_THROWS_WITH_AS(isotet::compress(inverted, s.sdm, options), "candidate mesh: tet 5 is inverted or degenerate "
                       "(signed volume -0.666667); compress needs a positively oriented mesh", isotet::InputError);
  // An SDM that does not cover the mesh.
  isotet::Sdm small = s.sdm;
  small.grid.size = {20, 33, 33};
  small.values.resize(small.grid.sample_count());
  options.sdm_name = "small.nrrd";
  CHECK_THROWS_WITH_AS(isotet::compress(s.candidate, small, options), doctest::Contains("small.nrrd: the SDM does not cover the mesh"),
                       isotet::InputError);
  CHECK_THROWS_AS(isotet::compress(TetMesh{}, s.sdm, options), isotet::InputError);
  options.sdm_name = "SDM";
  for (double factor : {0.0, -1.0, std::nan("")}) {
    isotet::CompressOptions o;
    o.slide_fidelity = factor;
    CHECK_THROWS_WITH_AS(isotet::compress(s.candidate, s.sdm, o),
                         "compress: the sliding fidelity factor must be positive and finite", isotet::InputError);
  }
  isotet::CompressOptions o;
  o.slide_iterations = -1;
  CHECK_THROWS_WITH_AS(isotet::compress(s.candidate, s.sdm, o),
                       "compress: the sliding iteration limit must be non-negative", isotet::InputError);
  isotet::CompressOptions cs;
  cs.constrained_slide_iterations = -1;
  CHECK_THROWS_WITH_AS(isotet::compress(s.candidate, s.sdm, cs),
                       "compress: the constrained sliding iteration limit must be non-negative", isotet::InputError);
  isotet::CompressOptions j;
  j.joint_rounds = -1;
  CHECK_THROWS_WITH_AS(isotet::compress(s.candidate, s.sdm, j), "compress: the joint rounds must be non-negative",
                       isotet::InputError);
  for (double threshold : {-0.1, 1.0, std::nan("")}) {
    isotet::CompressOptions a;
    a.active_threshold = threshold;
    CHECK_THROWS_AS(isotet::compress(s.candidate, s.sdm, a), isotet::InputError);
  }
  isotet::CompressOptions fraction;
  fraction.active_max_fraction = 1.5;
  CHECK_THROWS_AS(isotet::compress(s.candidate, s.sdm, fraction), isotet::InputError);
  isotet::CompressOptions rings;
  rings.active_rings = -1;
  CHECK_THROWS_WITH_AS(isotet::compress(s.candidate, s.sdm, rings),
                       "compress: the active-set rings must be non-negative", isotet::InputError);
}

TEST_CASE("compress: per-solve phases add up to the totals and end at the result") {
  const SphereCase s = sphere_case();
  CompressOptions options;
  options.slide_iterations = 7;
  const CompressResult r = isotet::compress(s.candidate, s.sdm, options);
  REQUIRE(r.phases.size() >= 6);
  CHECK(r.phases[0].name == "round 1/4 (w 1)");
  CHECK(r.phases[3].name == "round 4/4 (w 1000)");
  CHECK(r.phases[4].name == "sliding");
  CHECK(r.phases[4].iterations <= 7);
  CHECK(r.phases[5].name == "relaxation 1");
  int iterations = 0, evaluations = 0;
  for (const isotet::CompressPhase& p : r.phases) {
    CAPTURE(p.name);
    CHECK(p.iterations >= 1);
    CHECK(p.evaluations >= p.iterations + 2);  // the start, every accepted trial, and the end point
    CHECK(p.seconds >= 0.0);
    iterations += p.iterations;
    evaluations += p.evaluations;
  }
  CHECK(iterations == r.iterations);
  CHECK(evaluations + 1 == r.evaluations);  // + the final figures
  // The rounds pull the boundary in: |phi| shrinks from round to round.
  CHECK(r.phases[1].max_abs_phi_voxels < r.phases[0].max_abs_phi_voxels);
  CHECK(r.phases[3].max_abs_phi_voxels < r.phases[2].max_abs_phi_voxels);
  // The last relaxation ends where step 4 starts, and step 4 where the result is; the vertices
  // step 4 slides are projected back to within 1e-3 voxel.
  REQUIRE(r.smoothing.sweeps >= 1);
  CHECK(r.phases.back().min_dihedral_deg == doctest::Approx(r.smoothing.min_dihedral_before));
  CHECK(r.phases.back().max_dihedral_deg == doctest::Approx(r.smoothing.max_dihedral_before));
  CHECK(r.smoothing.min_dihedral_after == doctest::Approx(r.min_dihedral_deg));
  CHECK(r.smoothing.max_dihedral_after == doctest::Approx(r.max_dihedral_deg));
  CHECK(r.max_abs_phi_voxels <= std::max(r.phases.back().max_abs_phi_voxels, 1e-3));
}

// A patch constraint on the sphere case's own sphere (radial projection) for the vertices with x
// above the centre (classify marks interior ones too; compress constrains boundary vertices only).
namespace {
std::shared_ptr<isotet::BoundaryConstraints> half_sphere_constraints(const SphereCase& s) {
  auto constraints = std::make_shared<isotet::BoundaryConstraints>();
  const Eigen::Vector3d centre = s.centre;
  const double radius = s.radius;
  constraints->classify = [centre](const TetMesh& m) {
    std::vector<signed char> c(m.vertices.size(), 0);
    for (std::size_t v = 0; v < m.vertices.size(); ++v) c[v] = m.vertices[v].x() > centre.x() ? 1 : 0;
    return c;
  };
  constraints->project = [centre, radius](int, const Eigen::Vector3d& p) {
    return Eigen::Vector3d(centre + radius * (p - centre).normalized());
  };
  return constraints;
}

}  // namespace

TEST_CASE("compress: the sliding solve's limit is constrained_slide_iterations when a vertex is constrained") {
  // A patch constraint on the sphere itself (radial projection): the vertices with x above the
  // centre are constrained; the limits differ so that the phase shows which one was used.
  const SphereCase s = sphere_case();
  const auto constraints = half_sphere_constraints(s);
  CompressOptions options;
  options.slide_iterations = 3;
  options.constrained_slide_iterations = 9;
  const CompressResult plain = isotet::compress(s.candidate, s.sdm, options);
  options.constraints = constraints;
  const CompressResult constrained = isotet::compress(s.candidate, s.sdm, options);
  REQUIRE(plain.phases.size() >= 5);
  REQUIRE(constrained.phases.size() >= 5);
  REQUIRE(constrained.constrained_vertices > 0);
  CHECK(plain.phases[4].name == "sliding");
  CHECK(constrained.phases[4].name == "sliding");
  CHECK(plain.phases[4].iterations <= 3);
  CHECK(constrained.phases[4].iterations > 3);  // measured: the sphere's sliding takes 20+ when free
  CHECK(constrained.phases[4].iterations <= 9);
}

TEST_CASE("compress: step 4 moves constrained vertices through their constraints' slide, in the caller's numbering") {
  // The sphere case with the vertices above the centre's x constrained to the sphere (radial
  // projection). Held (smooth_constrained off), step 4 leaves them where step 3 put them; moved,
  // they stay on the sphere and no bound gets worse than step 4's start. (Moved is not always
  // better than held: here 41.7 against 42.2 deg, a different local optimum of the greedy search.)
  // A slide that refuses the vertices of odd index (the caller's numbering: compress renumbers
  // internally) keeps exactly those held.
  const SphereCase s = sphere_case();
  const Eigen::Vector3d centre = s.centre;
  const double radius = s.radius;
  const auto base = half_sphere_constraints(s);
  CompressOptions options;
  options.constraints = base;
  options.smooth_constrained = false;
  const CompressResult held = isotet::compress(s.candidate, s.sdm, options);
  options.smooth_constrained = true;
  const CompressResult moved = isotet::compress(s.candidate, s.sdm, options);
  // Constrained: the boundary vertices the classification marks (interior ones are free).
  std::vector<signed char> constrained = base->classify(s.candidate);
  std::vector<char> on_boundary(constrained.size(), 0);
  for (int v : isotet::boundary_vertices(isotet::boundary_faces(s.candidate))) on_boundary[std::size_t(v)] = 1;
  for (std::size_t v = 0; v < constrained.size(); ++v) constrained[v] = constrained[v] && on_boundary[v];
  std::size_t differ = 0;
  for (std::size_t v = 0; v < constrained.size(); ++v) {
    if (!constrained[v]) continue;
    CHECK(std::abs((moved.mesh.vertices[v] - centre).norm() - radius) < 1e-9);
    differ += moved.mesh.vertices[v] != held.mesh.vertices[v];
  }
  MESSAGE("sphere, constrained vertices: held MiDA " << held.min_dihedral_deg << ", MaDA " << held.max_dihedral_deg
                                                     << "; moved " << moved.min_dihedral_deg << ", " << moved.max_dihedral_deg
                                                     << " (" << differ << " moved)");
  CHECK(differ > 0);
  // Step 4 never makes a bound worse than where it started (the same start: steps 1-3 are alike).
  CHECK(moved.smoothing.min_dihedral_before == doctest::Approx(held.smoothing.min_dihedral_before));
  CHECK(moved.min_dihedral_deg >= moved.smoothing.min_dihedral_before - 1e-9);
  CHECK(moved.max_dihedral_deg <= moved.smoothing.max_dihedral_before + 1e-9);

  auto odd_held = std::make_shared<isotet::BoundaryConstraints>(*base);
  odd_held->slide = [base](int v, const Eigen::Vector3d&, Eigen::Vector3d& to) {
    if (v % 2) return false;
    to = base->project(v, to);
    return true;
  };
  options.constraints = odd_held;
  const CompressResult half = isotet::compress(s.candidate, s.sdm, options);
  std::size_t even_moved = 0;
  for (std::size_t v = 0; v < constrained.size(); ++v) {
    if (!constrained[v]) continue;
    if (v % 2) CHECK(half.mesh.vertices[v] == held.mesh.vertices[v]);
    else even_moved += half.mesh.vertices[v] != held.mesh.vertices[v];
  }
  CHECK(even_moved > 0);
}

TEST_CASE("compress: objective gradient matches central finite differences, +inf on inversion") {
  const SphereCase s = sphere_case();
  for (isotet::CovarianceMeasure measure :
       {isotet::CovarianceMeasure::Eig, isotet::CovarianceMeasure::Log, isotet::CovarianceMeasure::Tr}) {
    CAPTURE(std::string(isotet::covariance_measure_name(measure)));
    CompressOptions options;
    options.measure = measure;
    options.gamma = 0.7;
    isotet::CompressObjective objective(s.candidate, s.sdm, options);
    objective.set_fidelity_weight(3.0);
    CHECK(objective.spacing() == doctest::Approx(2.0));
    const std::ptrdiff_t n = std::ptrdiff_t(s.candidate.vertices.size());
    Eigen::VectorXd x(3 * n), g(3 * n), scratch(3 * n);
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> u(-0.2, 0.2);
    for (std::ptrdiff_t v = 0; v < n; ++v)
      x.segment<3>(3 * v) = s.candidate.vertices[std::size_t(v)] + Eigen::Vector3d(u(rng), u(rng), u(rng));
    const double f = objective.evaluate(x, g);
    REQUIRE(std::isfinite(f));
    double worst = 0;
    std::uniform_int_distribution<std::ptrdiff_t> pick(0, 3 * n - 1);
    for (int k = 0; k < 40; ++k) {
      const std::ptrdiff_t i = pick(rng);
      const double step = 1e-5;
      Eigen::VectorXd xp = x, xm = x;
      xp(i) += step;
      xm(i) -= step;
      const double fd = (objective.evaluate(xp, scratch) - objective.evaluate(xm, scratch)) / (2 * step);
      worst = std::max(worst, std::abs(fd - g(i)) / std::max(1.0, std::abs(fd)));
    }
    MESSAGE("objective r_" << std::string(isotet::covariance_measure_name(measure))
                           << ": worst gradient error vs finite differences " << worst);
    CHECK(worst < 1e-6);
    // Push vertex 0 of tet 0 through its opposite face: F becomes +inf.
    const auto& tet = s.candidate.tets[0];
    Eigen::VectorXd inverted = x;
    const Eigen::Vector3d face_centre =
        (x.segment<3>(3 * tet[1]) + x.segment<3>(3 * tet[2]) + x.segment<3>(3 * tet[3])) / 3.0;
    inverted.segment<3>(3 * tet[0]) = 2.0 * face_centre - x.segment<3>(3 * tet[0]);
    CHECK(std::isinf(objective.evaluate(inverted, scratch)));
  }
}

TEST_CASE("compress: an active set's objective is the whole one minus a constant, with the same gradient there") {
  const SphereCase s = sphere_case();
  isotet::CompressObjective objective(s.candidate, s.sdm);
  const std::size_t n = s.candidate.vertices.size();
  Eigen::VectorXd x0(3 * std::ptrdiff_t(n));
  for (std::size_t v = 0; v < n; ++v) x0.segment<3>(3 * std::ptrdiff_t(v)) = s.candidate.vertices[v];
  // Active: the vertices on one side of the sphere (boundary and interior ones); they move a little.
  std::vector<int> active;
  for (std::size_t v = 0; v < n; ++v)
    if (s.candidate.vertices[v](0) < s.centre(0) - 3.0) active.push_back(int(v));
  REQUIRE(active.size() > 20);
  REQUIRE(active.size() < n / 2);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  Eigen::VectorXd x1 = x0;
  for (int v : active)
    for (int c = 0; c < 3; ++c) x1(3 * v + c) += jitter(rng);
  for (double weight : {1.0, 100.0}) {
    CAPTURE(weight);
    objective.set_fidelity_weight(weight);
    Eigen::VectorXd g0(x0.size()), g1(x0.size()), a0(x0.size()), a1(x0.size());
    objective.set_active(nullptr);
    const double whole0 = objective.evaluate(x0, g0), whole1 = objective.evaluate(x1, g1);
    objective.set_active(&active);
    a1.setConstant(12345.0);
    const double part0 = objective.evaluate(x0, a0), part1 = objective.evaluate(x1, a1);
    objective.set_active(nullptr);
    CHECK(part0 < 0.9 * whole0);  // the frozen terms are a real part of F
    CHECK(part1 - part0 == doctest::Approx(whole1 - whole0).epsilon(1e-9));
    double worst = 0.0;
    for (int v : active) worst = std::max(worst, (a1.segment<3>(3 * v) - g1.segment<3>(3 * v)).norm());
    CHECK(worst <= 1e-12 * g1.norm());
    std::size_t untouched = 0;  // entries outside the set are not written
    for (std::ptrdiff_t i = 0; i < a1.size(); ++i) untouched += a1(i) == 12345.0;
    CHECK(untouched == 3 * (n - active.size()));
  }
  std::vector<int> unsorted{3, 1};
  CHECK_THROWS_AS(objective.set_active(&unsorted), isotet::InputError);
}

TEST_CASE("compress: the active-set solves end where whole solves do (sphere, torus)") {
  const SphereCase s = sphere_case();
  const TorusCase t = torus_case();
  struct Case {
    const char* name;
    const TetMesh* candidate;
    const isotet::Sdm* sdm;
    double h;
  };
  for (const Case& c : {Case{"sphere", &s.candidate, &s.sdm, s.h}, Case{"torus", &t.candidate, &t.sdm, 1.6}}) {
    CAPTURE(std::string(c.name));
    // The sanitizer build (about 10x slower) checks the sphere only: its torus took 100 s there.
    if (isotet::test::kSanitizerBuild && std::string(c.name) == "torus") continue;
    // The active set runs L-BFGS with its scalar start (no preconditioner): compared with whole
    // solves of the same kind.
    CompressOptions whole_options;  // active set off by default
    whole_options.precondition = false;
    const CompressResult whole = isotet::compress(*c.candidate, *c.sdm, whole_options);
    // These meshes are small: most vertices are near the surface and the active set holds more
    // than half of them, where compress would solve whole; here it keeps the active set.
    CompressOptions active_options;
    active_options.precondition = false;
    active_options.active_threshold = 0.01;
    active_options.active_max_fraction = 1.0;
    if (getenv("COMPRESS_LOG")) active_options.log = [](const std::string& l) { MESSAGE(l); };
    const CompressResult active = isotet::compress(*c.candidate, *c.sdm, active_options);
    int passes = 0;
    double evaluated_whole = 0, evaluated_active = 0;
    for (const auto& p : whole.phases) {
      CHECK(p.active_passes == 0);
      CHECK(p.tet_evaluations == doctest::Approx(p.evaluations));
      evaluated_whole += p.tet_evaluations;
    }
    for (const auto& p : active.phases) {
      passes += p.active_passes;
      evaluated_active += p.tet_evaluations;
    }
    double rms = 0;
    for (std::size_t v = 0; v < whole.mesh.vertices.size(); ++v)
      rms += (whole.mesh.vertices[v] - active.mesh.vertices[v]).squaredNorm();
    rms = std::sqrt(rms / double(whole.mesh.vertices.size()));
    MESSAGE(std::string(c.name) << ": whole F " << whole.objective << " MiDA " << whole.min_dihedral_deg << " MaDA "
                   << whole.max_dihedral_deg << ", " << evaluated_whole << " tet evaluations; active F "
                   << active.objective << " MiDA " << active.min_dihedral_deg << " MaDA " << active.max_dihedral_deg
                   << ", " << evaluated_active << " (" << passes << " passes); rms move " << rms / c.h << " h");
    CHECK(passes > 0);  // the active set was used
    CHECK(inverted_tets(active.mesh) == 0);
    // Stated tolerance: F within 5 %, the angle bounds within 1°, vertices within 0.1 h rms
    // (measured: sphere 0.07 %, 0.03 h; torus 2.4 %, 0.066 h; both angle bounds slightly better).
    CHECK(active.objective == doctest::Approx(whole.objective).epsilon(0.05));
    CHECK(active.min_dihedral_deg >= whole.min_dihedral_deg - 1.0);
    CHECK(active.max_dihedral_deg <= whole.max_dihedral_deg + 1.0);
    CHECK(active.max_abs_phi_voxels <= 0.1);
    CHECK(rms <= 0.1 * c.h);
  }
}
