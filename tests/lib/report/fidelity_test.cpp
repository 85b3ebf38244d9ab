#include "lib/report/fidelity.h"

#include <doctest/doctest.h>
#include <omp.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <vector>

#include "lib/core/error.h"
#include "lib/numerics/bvh.h"
#include "lib/numerics/marching_cubes.h"
#include "lib/core/tet_mesh.h"
#include "tests/support/sdm_test_meshes.h"
#include "tests/test_support.h"

using Eigen::Vector3d;
using isotet::TriMesh;

namespace {

// The test's own samples: split each triangle into its 3×3 subdivision explicitly (grid points
// a + (i·(b−a) + j·(c−a))/3) and take each sub-triangle's centroid.
std::vector<Vector3d> subdivision_centroids(const TriMesh& m) {
  std::vector<Vector3d> out;
  for (const auto& t : m.triangles) {
    const Vector3d a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
    auto g = [&](int i, int j) { return Vector3d(a + (i * (b - a) + j * (c - a)) / 3.0); };
    for (int i = 0; i < 3; ++i)
      for (int j = 0; i + j < 3; ++j) {
        out.push_back((g(i, j) + g(i + 1, j) + g(i, j + 1)) / 3.0);
        if (i + j < 2) out.push_back((g(i + 1, j) + g(i + 1, j + 1) + g(i, j + 1)) / 3.0);
      }
  }
  return out;
}

struct Stats {
  double max = 0, p999 = 0, mean = 0;
};
Stats stats_of(std::vector<double> d) {
  Stats s;
  long double sum = 0;
  for (double v : d) {
    s.max = std::max(s.max, v);
    sum += v;
  }
  s.mean = double(sum / d.size());
  std::sort(d.begin(), d.end());
  s.p999 = d[std::size_t(std::ceil(0.999 * d.size())) - 1];
  return s;
}

// Largest distance from a triangulation to the analytic surface, from dense samples (21 per face).
double surface_error(const TriMesh& m, const std::function<double(const Vector3d&)>& exact) {
  double e = 0;
  for (const auto& t : m.triangles)
    for (int i = 0; i <= 5; ++i)
      for (int j = 0; i + j <= 5; ++j) {
        const Vector3d p = m.vertices[t[0]] + (i * (m.vertices[t[1]] - m.vertices[t[0]]) +
                                               j * (m.vertices[t[2]] - m.vertices[t[0]])) / 5.0;
        e = std::max(e, exact(p));
      }
  return e;
}

}  // namespace

TEST_CASE("fidelity: the 9 samples per face are the centroids of the 3x3 subdivision") {
  TriMesh t;
  t.vertices = {{0, 0, 0}, {3, 0, 0}, {0, 3, 1}};
  t.triangles = {{0, 1, 2}};
  auto mine = isotet::face_samples(t);
  auto theirs = subdivision_centroids(t);
  REQUIRE(mine.size() == 9);
  auto less = [](const Vector3d& a, const Vector3d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  std::sort(mine.begin(), mine.end(), less);
  std::sort(theirs.begin(), theirs.end(), less);
  for (int i = 0; i < 9; ++i) CHECK((mine[i] - theirs[i]).norm() < 1e-14);
  // Their mean is the triangle's centroid.
  Vector3d mean = Vector3d::Zero();
  for (const auto& p : mine) mean += p / 9.0;
  CHECK((mean - Vector3d(1, 1, 1.0 / 3)).norm() < 1e-14);
}

TEST_CASE("fidelity: nearest-rank quantile") {
  std::vector<double> v;
  for (int i = 1000; i >= 1; --i) v.push_back(i);
  CHECK(isotet::nearest_rank_quantile(v, 0.999) == 999);
  std::vector<double> ten{5, 1, 9, 3, 7, 2, 8, 4, 6, 10};
  CHECK(isotet::nearest_rank_quantile(ten, 0.999) == 10);  // ceil(9.99) = 10th
  std::vector<double> twenty_k(20000, 1.0);
  twenty_k[17] = 5;  // one outlier in 20000: p99.9 (the 19980th) ignores it, max does not
  CHECK(isotet::nearest_rank_quantile(twenty_k, 0.999) == 1);
  std::vector<double> none;
  CHECK(isotet::nearest_rank_quantile(none, 0.999) == 0);
}

TEST_CASE("fidelity: an inscribed sphere mesh against a fine sphere, checked with |r - |p||") {
  const TriMesh coarse = isotet::test::icosphere(2, 1.0);
  const TriMesh fine = isotet::test::icosphere(5, 1.0);
  // The fine mesh's own distance to the sphere: its flat triangles' sagitta, 1 − √(1 − ρ²) for
  // circumradius ρ (vertices on the sphere): the tolerance of comparing with the analytic distance.
  double tol = 0;
  for (const auto& t : fine.triangles) {
    const Vector3d a = fine.vertices[t[0]], b = fine.vertices[t[1]], c = fine.vertices[t[2]];
    const double rho = (a - b).norm() * (b - c).norm() * (c - a).norm() / (2 * (b - a).cross(c - a).norm());
    tol = std::max(tol, 1 - std::sqrt(1 - rho * rho));
  }
  std::vector<double> forward;
  for (const auto& p : subdivision_centroids(coarse)) forward.push_back(std::abs(1 - p.norm()));
  const Stats expected = stats_of(forward);
  const auto f = isotet::surface_fidelity(coarse, isotet::enclosed_volume(coarse), fine);
  REQUIRE(f.computed);
  CHECK(f.mesh_to_reference.samples == 9 * coarse.triangles.size());
  CHECK(expected.max > 20 * tol);  // the comparison can tell a wrong figure
  CHECK(std::abs(f.mesh_to_reference.max - expected.max) <= tol);
  CHECK(std::abs(f.mesh_to_reference.p999 - expected.p999) <= tol);
  CHECK(std::abs(f.mesh_to_reference.mean - expected.mean) <= tol);
  // Backward: the fine samples lie within tol of the sphere, whose points are within the coarse
  // sagitta of the coarse mesh: the max is the coarse mesh's own error, up to tol.
  const double coarse_error = surface_error(coarse, [](const Vector3d& p) { return std::abs(1 - p.norm()); });
  CHECK(f.reference_to_mesh.max <= coarse_error + 2 * tol);
  CHECK(f.reference_to_mesh.max >= 0.8 * coarse_error);
  CHECK(f.hausdorff == std::max(f.mesh_to_reference.max, f.reference_to_mesh.max));
  // Relative to the reference's bbox diagonal (√12 for the unit sphere's icosphere up to its extent).
  CHECK(f.diagonal == doctest::Approx(2 * std::sqrt(3.0)).epsilon(0.02));
  CHECK(f.rel(f.mesh_to_reference.max) == doctest::Approx(f.mesh_to_reference.max / f.diagonal));
  // Volumes: the coarse mesh lies inside, so its volume is below the fine one's (close to 4π/3).
  CHECK(f.reference_volume == doctest::Approx(4 * M_PI / 3).epsilon(0.01));
  CHECK(f.volume_error < 0);
  CHECK(f.volume_error == doctest::Approx((isotet::enclosed_volume(coarse) - f.reference_volume) / f.reference_volume));
}

TEST_CASE("fidelity: a torus mesh against a fine torus, checked with the exact torus distance") {
  const double R = 1.0, r = 0.35;
  auto exact = [&](const Vector3d& p) {
    return std::abs(std::hypot(std::hypot(p.x(), p.y()) - R, p.z()) - r);
  };
  const TriMesh coarse = isotet::test::torus_mesh(R, r, 24, 10);
  // The sanitizer build takes a coarser reference (its 1.15M samples took 30 s there); the
  // tolerance follows the reference's own error, so the checks are the same.
  const TriMesh fine = isotet::test::kSanitizerBuild ? isotet::test::torus_mesh(R, r, 200, 80)
                                                     : isotet::test::torus_mesh(R, r, 400, 160);
  const double tol = 1.5 * surface_error(fine, exact);
  std::vector<double> forward;
  for (const auto& p : subdivision_centroids(coarse)) forward.push_back(exact(p));
  const Stats expected = stats_of(forward);
  const auto f = isotet::surface_fidelity(coarse, 0.0, fine);
  CHECK(expected.max > 20 * tol);
  CHECK(std::abs(f.mesh_to_reference.max - expected.max) <= tol);
  CHECK(std::abs(f.mesh_to_reference.p999 - expected.p999) <= tol);
  CHECK(std::abs(f.mesh_to_reference.mean - expected.mean) <= tol);
  CHECK(f.reference_to_mesh.max <= 1.2 * surface_error(coarse, exact) + tol);  // the torus is not convex: its points can be a little farther from the mesh than the mesh from it
  CHECK(f.reference_to_mesh.max >= 0.8 * surface_error(coarse, exact));
  // Enclosed volume of the fine torus ≈ 2π²Rr².
  CHECK(f.reference_volume == doctest::Approx(2 * M_PI * M_PI * R * r * r).epsilon(0.002));
  CHECK(f.volume_error == doctest::Approx(-1.0));  // the mesh volume given was 0
  CHECK(f.reference_euler == 0);
  CHECK(f.reference_components == 1);
  CHECK(f.topology_kept);
  // Against a sphere: genus 0 vs 1, not kept; against two tori: two components, not kept.
  const auto g = isotet::surface_fidelity(isotet::test::icosphere(2, 1.2), 0.0, fine);
  CHECK(g.mesh_euler == 2);
  CHECK(!g.topology_kept);
  TriMesh two = coarse;
  for (const auto& t : coarse.triangles)
    two.triangles.push_back({t[0] + int(coarse.vertices.size()), t[1] + int(coarse.vertices.size()), t[2] + int(coarse.vertices.size())});
  for (const auto& v : coarse.vertices) two.vertices.push_back(v + Vector3d(5, 0, 0));
  const auto h = isotet::surface_fidelity(two, 0.0, fine);
  CHECK(h.mesh_components == 2);
  CHECK(h.mesh_euler == 0);
  CHECK(!h.topology_kept);
}

TEST_CASE("fidelity: the unit cube against a differently triangulated cube is 0, a shifted sheet is the shift") {
  // Reference: the cube's faces split 2×2 (other triangles, same surface).
  TriMesh split;
  auto add_quad = [&](Vector3d o, Vector3d u, Vector3d v) {  // outward when u × v points out
    const int base = int(split.vertices.size());
    for (int j = 0; j <= 2; ++j)
      for (int i = 0; i <= 2; ++i) split.vertices.push_back(o + i * u / 2 + j * v / 2);
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        const int a = base + j * 3 + i;
        split.triangles.push_back({a, a + 1, a + 4});
        split.triangles.push_back({a, a + 4, a + 3});
      }
  };
  const Vector3d X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1), O(0, 0, 0);
  add_quad(O, Y, X);
  add_quad(Z, X, Y);
  add_quad(O, X, Z);
  add_quad(Y, Z, X);
  add_quad(O, Z, Y);
  add_quad(X, Y, Z);
  const TriMesh cube = isotet::test::box_mesh(O, Vector3d(1, 1, 1));
  const auto f = isotet::surface_fidelity(cube, 1.0, split);
  CHECK(f.hausdorff < 1e-15);
  CHECK(f.mesh_to_reference.mean < 1e-15);
  CHECK(f.reference_to_mesh.p999 < 1e-15);
  CHECK(f.reference_volume == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(std::abs(f.volume_error) < 1e-14);
  CHECK(f.diagonal == doctest::Approx(std::sqrt(3.0)).epsilon(1e-15));

  // An open sheet and its copy shifted by s along its normal: every sample is exactly s away.
  TriMesh sheet;
  sheet.vertices = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}, {1, 0.5, 0}};
  sheet.triangles = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  TriMesh shifted = sheet;
  const double s = 0.0625;
  for (auto& v : shifted.vertices) v.z() += s;
  isotet::FidelityOptions o;
  o.voxel_size = 0.25;
  const auto g = isotet::surface_fidelity(sheet, 0.0, shifted, o);
  for (const auto* d : {&g.mesh_to_reference, &g.reference_to_mesh}) {
    CHECK(d->max == doctest::Approx(s).epsilon(1e-14));
    CHECK(d->p999 == doctest::Approx(s).epsilon(1e-14));
    CHECK(d->mean == doctest::Approx(s).epsilon(1e-14));
    CHECK(d->samples == 36);
  }
  CHECK(g.voxel_size == 0.25);
  CHECK(g.diagonal == doctest::Approx(std::sqrt(5.0)).epsilon(1e-15));
}

TEST_CASE("fidelity: bad surfaces are rejected, results do not depend on the thread count") {
  const TriMesh sphere = isotet::test::icosphere(3, 1.0);
  TriMesh empty;
  CHECK_THROWS_AS(isotet::surface_fidelity(sphere, 0, empty), isotet::InputError);
  CHECK_THROWS_AS(isotet::surface_fidelity(empty, 0, sphere), isotet::InputError);
  TriMesh bad = sphere;
  bad.vertices[3].x() = NAN;
  CHECK_THROWS_AS(isotet::surface_fidelity(sphere, 0, bad), isotet::FormatError);
  TriMesh shifted = isotet::test::icosphere(4, 1.0, Vector3d(0.01, 0.02, -0.03));
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = isotet::surface_fidelity(sphere, 0, shifted);
  omp_set_num_threads(2);
  const auto two = isotet::surface_fidelity(sphere, 0, shifted);
  omp_set_num_threads(saved);
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  CHECK(same(one.mesh_to_reference.mean, two.mesh_to_reference.mean));
  CHECK(same(one.reference_to_mesh.p999, two.reference_to_mesh.p999));
  CHECK(same(one.hausdorff, two.hausdorff));
}

TEST_CASE("fidelity: the SDM's zero level of a sampled sphere is a closed surface on the sphere") {
  isotet::Sdm sdm;
  sdm.grid.size = {33, 33, 33};
  sdm.grid.origin = Vector3d(-1.6, -1.6, -1.6);
  sdm.grid.spacing = Vector3d(0.1, 0.1, 0.1);
  sdm.values.resize(sdm.grid.sample_count());
  for (int k = 0; k < 33; ++k)
    for (int j = 0; j < 33; ++j)
      for (int i = 0; i < 33; ++i) sdm.at(i, j, k) = sdm.grid.world(i, j, k).norm() - 1.0;
  const TriMesh z = isotet::sdm_zero_level(sdm);
  const auto topo = isotet::surface_topology(z.triangles);
  CHECK(topo.closed_manifold());
  CHECK(topo.euler_characteristic == 2);
  // Linear interpolation of |p| − 1 along an edge of length ≤ 0.1·√3: within its chord error.
  for (const auto& v : z.vertices) CHECK(std::abs(v.norm() - 1.0) < 0.01);
  CHECK(isotet::enclosed_volume(z) == doctest::Approx(4 * M_PI / 3).epsilon(0.02));
  sdm.values[0] = NAN;
  CHECK_THROWS_AS(isotet::sdm_zero_level(sdm), isotet::InputError);
}

TEST_CASE("fidelity: an object cut by the SDM's border gets caps on the voxel box") {
  // A unit ball sampled every 0.1 on a grid whose last k layer is at z = 0.5: the object is the
  // ball cut by the voxel box, whose face is half a spacing beyond, at z = 0.55.
  isotet::Sdm sdm;
  sdm.grid.size = {33, 33, 22};
  sdm.grid.origin = Vector3d(-1.6, -1.6, -1.6);
  sdm.grid.spacing = Vector3d(0.1, 0.1, 0.1);
  sdm.values.resize(sdm.grid.sample_count());
  for (int k = 0; k < 22; ++k)
    for (int j = 0; j < 33; ++j)
      for (int i = 0; i < 33; ++i) sdm.at(i, j, k) = sdm.grid.world(i, j, k).norm() - 1.0;
  const double cap = 0.55;
  const TriMesh z = isotet::sdm_zero_level(sdm);
  const auto topo = isotet::surface_topology(z.triangles);
  CHECK(topo.closed_manifold());
  CHECK(topo.euler_characteristic == 2);
  // Every vertex on the cut ball's surface (the sphere below the cap plane, or the cap's disc):
  // within the sphere's chord error away from the rim; on the rim, where the linear interpolation
  // of max(Φ, box) cuts the crease, within 0.3 of a spacing.
  const double rim_radius = std::sqrt(1.0 - cap * cap);
  double worst = 0, worst_off_rim = 0;
  for (const auto& v : z.vertices) {
    const double sphere = v.norm() - 1.0, plane = v.z() - cap;
    const double error = std::abs(std::max(sphere, plane));
    const double to_rim = std::hypot(v.head<2>().norm() - rim_radius, v.z() - cap);
    worst = std::max(worst, error);
    if (to_rim > 0.2) worst_off_rim = std::max(worst_off_rim, error);
  }
  CHECK(worst_off_rim < 0.01);
  CHECK(worst < 0.03);
  // Volume of the ball below z = c: the ball minus the cap of height 1 − c, π h²(3 − h)/3 for r = 1.
  const double h = 1.0 - cap;
  const double exact = 4 * M_PI / 3 - M_PI * h * h * (3 - h) / 3;
  CHECK(isotet::enclosed_volume(z) == doctest::Approx(exact).epsilon(0.02));
  // The cap is there: a vertex on the plane z = cap inside the disc of radius sqrt(1 - cap²).
  std::size_t on_cap = 0;
  for (const auto& v : z.vertices) on_cap += std::abs(v.z() - cap) < 1e-9 && v.head<2>().norm() < 0.8;
  CHECK(on_cap > 20);
  // A grid that holds the whole object is unchanged: the zero level of the samples alone.
  sdm.grid.size = {33, 33, 33};
  sdm.values.resize(sdm.grid.sample_count());
  for (int k = 0; k < 33; ++k)
    for (int j = 0; j < 33; ++j)
      for (int i = 0; i < 33; ++i) sdm.at(i, j, k) = sdm.grid.world(i, j, k).norm() - 1.0;
  isotet::IsoSurfaceOptions o;
  o.clamp = 1e-6;
  const TriMesh plain = isotet::iso_surface(sdm, o);
  const TriMesh closed = isotet::sdm_zero_level(sdm);
  CHECK(closed.vertices == plain.vertices);
  CHECK(closed.triangles == plain.triangles);
}

TEST_CASE("fidelity: the largest distance of each direction is located (the sample and its closest point)") {
  // A sphere with one vertex pushed out by 0.3: mesh -> ref is largest at the sample nearest that
  // vertex (weights 7/9 on it), and the closest reference point is that sample's radial projection.
  const TriMesh reference = isotet::test::icosphere(4, 1.0);
  TriMesh bumped = isotet::test::icosphere(2, 1.0);
  const Vector3d tip = bumped.vertices[0] * 1.3;
  bumped.vertices[0] = tip;
  for (auto& t : bumped.triangles)  // the tip second in its triangles (same orientation): its 7/9 sample is not the first
    while (t[1] != 0 && (t[0] == 0 || t[2] == 0)) std::rotate(t.begin(), t.begin() + 1, t.end());
  const auto f = isotet::surface_fidelity(bumped, 0.0, reference);
  const Vector3d at = f.mesh_to_reference.max_at;
  CHECK((at - tip).norm() < 0.2);
  CHECK(f.mesh_to_reference.max == doctest::Approx((at - f.mesh_to_reference.max_closest).norm()));
  // The reference is finely triangulated: its closest point lies on the unit sphere, radially below.
  CHECK(f.mesh_to_reference.max_closest.norm() == doctest::Approx(1.0).epsilon(0.01));
  CHECK(at.normalized().dot(f.mesh_to_reference.max_closest.normalized()) > 0.999);
  // No sample of the bumped mesh is farther than the located one (brute force over the samples).
  double brute = 0;
  for (const auto& p : isotet::face_samples(bumped)) brute = std::max(brute, p.norm() - 1.0);
  CHECK(f.mesh_to_reference.max >= brute - 0.01);
  // The other direction: the reference sample farthest from the bumped mesh lies on the same side.
  CHECK(f.reference_to_mesh.max_at.normalized().dot(tip.normalized()) > 0.8);
  // Both located points are face samples of their side, at the reported largest distance from
  // the other side (brute force over every triangle).
  auto brute_distance = [](const Vector3d& p, const TriMesh& m) {
    double best = INFINITY;
    for (const auto& t : m.triangles)
      best = std::min(best, isotet::squared_distance_to_triangle(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]));
    return std::sqrt(best);
  };
  const struct {
    const TriMesh &from, &to;
    const isotet::OneSidedDistance& d;
  } sides[2] = {{bumped, reference, f.mesh_to_reference}, {reference, bumped, f.reference_to_mesh}};
  for (const auto& side : sides) {
    const auto samples = isotet::face_samples(side.from);
    CHECK(std::find(samples.begin(), samples.end(), side.d.max_at) != samples.end());
    CHECK(brute_distance(side.d.max_at, side.to) == doctest::Approx(side.d.max).epsilon(1e-12));
  }
}

TEST_CASE("fidelity: both directions equal a brute-force search of every triangle for every sample") {
  // A bumpy fine sphere against a coarse one 10 % larger: the fine side's samples share tree walks
  // in groups (many small triangles within reach of one another), the coarse side's mostly do not.
  TriMesh fine = isotet::test::icosphere(3, 1.0);  // 1280 triangles, 4× finer than the coarse side's 320
  unsigned state = 12345;
  for (auto& v : fine.vertices) {
    state = state * 1103515245u + 12345u;
    v *= 1.0 + 0.12 * (double((state >> 8) % 1000) / 1000.0 - 0.5);  // radii 0.94-1.06, inside the coarse 1.1
  }
  const TriMesh coarse = isotet::test::icosphere(2, 1.1);
  const auto f = isotet::surface_fidelity(coarse, 0.0, fine);
  auto brute = [](const TriMesh& from, const TriMesh& to) {
    std::vector<double> d;
    for (const auto& p : isotet::face_samples(from)) {
      double best = INFINITY;
      for (const auto& t : to.triangles)
        best = std::min(best, isotet::squared_distance_to_triangle(p, to.vertices[t[0]], to.vertices[t[1]], to.vertices[t[2]]));
      d.push_back(std::sqrt(best));
    }
    return stats_of(d);
  };
  const Stats forward = brute(coarse, fine), backward = brute(fine, coarse);
  CHECK(forward.max > 0.05);
  CHECK(f.mesh_to_reference.max == forward.max);
  CHECK(f.mesh_to_reference.p999 == forward.p999);
  CHECK(f.mesh_to_reference.mean == doctest::Approx(forward.mean).epsilon(1e-12));
  CHECK(f.reference_to_mesh.max == backward.max);
  CHECK(f.reference_to_mesh.p999 == backward.p999);
  CHECK(f.reference_to_mesh.mean == doctest::Approx(backward.mean).epsilon(1e-12));
}
