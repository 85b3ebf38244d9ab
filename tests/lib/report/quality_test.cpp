#include "lib/report/quality.h"

#include <doctest/doctest.h>
#include <omp.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "lib/core/error.h"
#include "lib/numerics/tet_measures.h"

using Eigen::Vector3d;
using isotet::compute_quality;
using isotet::QualityReport;
using isotet::TetMesh;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRel = 1e-9;

void orient(TetMesh& m) {
  for (auto& t : m.tets)
    if (isotet::six_signed_volume(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], m.vertices[t[3]]) < 0)
      std::swap(t[0], t[1]);
}

TetMesh single_tet(const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& d) {
  TetMesh m;
  m.vertices = {a, b, c, d};
  m.tets = {{0, 1, 2, 3}};
  return m;
}

// Unit cube split into the six Kuhn tets around the diagonal 0-7 (vertex index x + 2y + 4z):
// (0, e_i, e_i + e_j, 7) for each ordering (i, j, k) of the axes. All six are congruent up to
// reflection to {0 ≤ z ≤ y ≤ x ≤ 1} (tet_measures_test derives its values), so
// MiDA 45, MaDA 90, MaAR = AvAR = √6, MaRE = AvRE = √3/2, volume 1.
TetMesh cube6(int nx = 1, int ny = 1, int nz = 1, double jitter = 0) {
  TetMesh m;
  auto id = [&](int i, int j, int k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        // Deterministic pseudo-random jitter so the measures differ from tet to tet.
        const double h = std::sin(12.9898 * i + 78.233 * j + 37.719 * k) * 43758.5453;
        const double r = h - std::floor(h);
        m.vertices.push_back(Vector3d(i + jitter * (r - 0.5), j + jitter * (0.5 - r * r), k + jitter * r * 0.3));
      }
  const int axes[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (const auto& order : axes) {
          int c[3] = {0, 0, 0};
          std::array<int, 4> tet;
          tet[0] = id(i, j, k);
          for (int s = 0; s < 3; ++s) {
            c[order[s]] = 1;
            tet[s + 1] = id(i + c[0], j + c[1], k + c[2]);
          }
          m.tets.push_back(tet);
        }
  orient(m);
  return m;
}

}  // namespace

TEST_CASE("quality: regular tet reports MiDA = MaDA = acos(1/3), AR sqrt(3/2), RE sqrt(6)/4") {
  const TetMesh m = single_tet({1, 1, 1}, {-1, 1, -1}, {1, -1, -1}, {-1, -1, 1});
  const QualityReport q = compute_quality(m);
  const double dihedral = std::acos(1.0 / 3.0) * 180.0 / kPi;
  CHECK(q.n_vertices == 4);
  CHECK(q.n_tets == 1);
  CHECK(q.n_inverted == 0);
  CHECK(q.MiDA == doctest::Approx(dihedral).epsilon(kRel));
  CHECK(q.MaDA == doctest::Approx(dihedral).epsilon(kRel));
  CHECK(q.MaAR == doctest::Approx(1.224744871391589).epsilon(kRel));
  CHECK(q.AvAR == doctest::Approx(std::sqrt(1.5)).epsilon(kRel));
  CHECK(q.MaRE == doctest::Approx(0.6123724356957945).epsilon(kRel));
  CHECK(q.AvRE == doctest::Approx(std::sqrt(6.0) / 4.0).epsilon(kRel));
  CHECK(q.volume == doctest::Approx(8.0 / 3.0).epsilon(kRel));
  CHECK(q.boundary_triangles == 4);
  CHECK(q.boundary.closed_manifold());
  CHECK(q.boundary.euler_characteristic == 2);
  CHECK(q.boundary.components == 1);
  REQUIRE(q.min_dihedral_histogram.size() == 18);
  CHECK(q.min_dihedral_histogram[7] == 1);  // 70.53° in [70, 80)
  CHECK(q.histogram_bin_deg == 10.0);
}

TEST_CASE("quality: BCC tet reports MiDA 60, MaDA 90, AR sqrt(2), RE sqrt(15)/6") {
  const TetMesh m = single_tet({0, 0, 0}, {1, 0, 0}, {0.5, 0.5, 0.5}, {0.5, -0.5, 0.5});
  const QualityReport q = compute_quality(m);
  CHECK(q.MiDA == doctest::Approx(60).epsilon(kRel));
  CHECK(q.MaDA == doctest::Approx(90).epsilon(kRel));
  CHECK(q.MaAR == doctest::Approx(1.4142135623730951).epsilon(kRel));
  CHECK(q.AvAR == doctest::Approx(std::sqrt(2.0)).epsilon(kRel));
  CHECK(q.MaRE == doctest::Approx(0.6454972243679028).epsilon(kRel));
  CHECK(q.AvRE == doctest::Approx(std::sqrt(15.0) / 6.0).epsilon(kRel));
  CHECK(q.volume == doctest::Approx(1.0 / 12.0).epsilon(kRel));
  CHECK(q.min_dihedral_histogram[6] == 1);  // exactly 60° lands in [60, 70), not a bin low
  CHECK(q.min_dihedral_histogram[5] == 0);
}

TEST_CASE("quality: unit cube in six Kuhn tets reports MiDA 45, MaDA 90, AR sqrt(6), RE sqrt(3)/2") {
  const TetMesh m = cube6();
  REQUIRE(m.tets.size() == 6);
  const QualityReport q = compute_quality(m);
  CHECK(q.n_vertices == 8);
  CHECK(q.n_tets == 6);
  CHECK(q.n_inverted == 0);
  CHECK(q.MiDA == doctest::Approx(45).epsilon(kRel));
  CHECK(q.MaDA == doctest::Approx(90).epsilon(kRel));
  CHECK(q.MaAR == doctest::Approx(std::sqrt(6.0)).epsilon(kRel));
  CHECK(q.AvAR == doctest::Approx(2.449489742783178).epsilon(kRel));
  CHECK(q.MaRE == doctest::Approx(std::sqrt(3.0) / 2.0).epsilon(kRel));
  CHECK(q.AvRE == doctest::Approx(0.8660254037844386).epsilon(kRel));
  CHECK(q.volume == doctest::Approx(1.0).epsilon(kRel));
  // The cube's six faces, two triangles each; a sphere.
  CHECK(q.boundary_triangles == 12);
  CHECK(q.boundary.closed_manifold());
  CHECK(q.boundary.euler_characteristic == 2);
  CHECK(q.boundary.components == 1);
  CHECK(q.boundary.vertices == 8);
  CHECK(q.boundary.edges == 18);
  CHECK(q.min_dihedral_histogram[4] == 6);  // all six at 45° in [40, 50)
}

TEST_CASE("quality: an inverted tet is counted and measured from |volume|") {
  TetMesh m = single_tet({1, 0, 0}, {0, 0, 0}, {0.5, 0.5, 0.5}, {0.5, -0.5, 0.5});  // BCC tet, 0↔1 swapped
  const QualityReport q = compute_quality(m);
  CHECK(q.n_inverted == 1);
  CHECK(q.volume == doctest::Approx(-1.0 / 12.0).epsilon(kRel));
  CHECK(q.MiDA == doctest::Approx(60).epsilon(kRel));
  CHECK(q.MaDA == doctest::Approx(90).epsilon(kRel));
  CHECK(q.MaAR == doctest::Approx(std::sqrt(2.0)).epsilon(kRel));
  CHECK(q.MaRE == doctest::Approx(std::sqrt(15.0) / 6.0).epsilon(kRel));
  // Inward-facing boundary: every edge is still traversed once each way, so it is a manifold.
  CHECK(q.boundary.closed_manifold());
}

TEST_CASE("quality: a flat tet counts as inverted with infinite AR/RE means and MiDA 0, MaDA 180") {
  TetMesh m = cube6();
  m.vertices.push_back({3, 0, 0});
  m.vertices.push_back({4, 0, 0});
  m.vertices.push_back({3, 1, 0});
  m.vertices.push_back({4, 1, 0});
  m.tets.push_back({8, 9, 10, 11});
  const QualityReport q = compute_quality(m);
  CHECK(q.n_inverted == 1);
  CHECK(q.MiDA == 0.0);
  CHECK(q.MaDA == 180.0);
  CHECK(q.MaAR == INFINITY);
  CHECK(q.AvAR == INFINITY);
  CHECK(q.MaRE == INFINITY);
  CHECK(q.AvRE == INFINITY);
  CHECK(q.min_dihedral_histogram[0] == 1);
  CHECK(q.min_dihedral_histogram[4] == 6);
}

TEST_CASE("quality: two tets sharing only an edge have 8 boundary triangles, not a manifold") {
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}, {0, 0, -1}};
  m.tets = {{0, 1, 2, 3}, {0, 1, 4, 5}};
  const QualityReport q = compute_quality(m);
  CHECK(q.n_inverted == 0);
  CHECK(q.boundary_triangles == 8);
  CHECK_FALSE(q.boundary.closed_manifold());
  CHECK(q.boundary.nonmanifold_edges == 1);
  CHECK(q.boundary.components == 1);  // edge-connected through the shared edge
  CHECK(q.volume == doctest::Approx(2.0 / 6.0).epsilon(kRel));
  // Both are corner tets of a cube: dihedrals 90 (three edges at the corner) and 60 / acos(1/√3).
  CHECK(q.MiDA == doctest::Approx(std::acos(1.0 / std::sqrt(3.0)) * 180.0 / kPi).epsilon(kRel));
  CHECK(q.MaDA == doctest::Approx(90).epsilon(kRel));
}

TEST_CASE("quality: a single corner tet encloses volume 1/6") {
  const TetMesh m = single_tet({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  const QualityReport q = compute_quality(m);
  CHECK(q.volume == doctest::Approx(1.0 / 6.0).epsilon(kRel));
  // Edges 1,1,1,√2,√2,√2; largest face √3/2 → altitude (1/2)/(√3/2) = 1/√3, AR = √2·√3 = √6.
  CHECK(q.MaAR == doctest::Approx(std::sqrt(6.0)).epsilon(kRel));
  // Circumcentre (1/2,1/2,1/2): R = √3/2, shortest edge 1.
  CHECK(q.MaRE == doctest::Approx(std::sqrt(3.0) / 2.0).epsilon(kRel));
}

TEST_CASE("quality: histogram counts each tet's minimum dihedral in its 10 or 5 degree bin") {
  TetMesh m = cube6();  // 6 tets at 45°
  const int base = int(m.vertices.size());
  const Vector3d regular[4] = {{1, 1, 1}, {-1, 1, -1}, {1, -1, -1}, {-1, -1, 1}};
  const Vector3d bcc[4] = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.5, 0.5}, {0.5, -0.5, 0.5}};
  for (int copy = 0; copy < 3; ++copy)
    for (const Vector3d& p : regular) m.vertices.push_back(p + Vector3d(5 + 5 * copy, 0, 0));
  for (const Vector3d& p : bcc) m.vertices.push_back(p + Vector3d(0, 5, 0));
  for (int t = 0; t < 4; ++t) m.tets.push_back({base + 4 * t, base + 4 * t + 1, base + 4 * t + 2, base + 4 * t + 3});
  QualityReport q = compute_quality(m);
  std::vector<std::size_t> expected(18, 0);
  expected[4] = 6;  // Kuhn 45°
  expected[6] = 1;  // BCC 60°
  expected[7] = 3;  // regular 70.53°
  CHECK(q.min_dihedral_histogram == expected);
  CHECK(q.boundary.components == 5);
  isotet::QualityOptions options;
  options.histogram_bins = 36;
  q = compute_quality(m, options);
  CHECK(q.histogram_bin_deg == 5.0);
  std::vector<std::size_t> expected5(36, 0);
  expected5[9] = 6;   // [45, 50)
  expected5[12] = 1;  // [60, 65)
  expected5[14] = 3;  // [70, 75)
  CHECK(q.min_dihedral_histogram == expected5);
}

TEST_CASE("quality: histogram bins put exact edges in the upper bin and 180 in the last") {
  CHECK(isotet::dihedral_histogram_bin(0.0, 18) == 0);
  CHECK(isotet::dihedral_histogram_bin(59.99999999999999, 18) == 6);
  CHECK(isotet::dihedral_histogram_bin(59.9999, 18) == 5);
  CHECK(isotet::dihedral_histogram_bin(179.9, 18) == 17);
  CHECK(isotet::dihedral_histogram_bin(180.0, 18) == 17);
  CHECK(isotet::dihedral_histogram_bin(std::nan(""), 18) == 0);
}

TEST_CASE("quality: metrics are invariant under rotation, translation and vertex renumbering") {
  const TetMesh m = cube6(3, 2, 2, 0.3);
  const QualityReport q = compute_quality(m);
  TetMesh moved = m;
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(1.1, Vector3d(-1, 0.5, 2).normalized()).toRotationMatrix();
  for (auto& v : moved.vertices) v = rotation * v + Vector3d(100, -20, 3);
  // Reverse the vertex numbering and rotate each tet's vertex list (an even permutation).
  const int n = int(moved.vertices.size());
  std::reverse(moved.vertices.begin(), moved.vertices.end());
  for (auto& t : moved.tets) t = {n - 1 - t[1], n - 1 - t[2], n - 1 - t[0], n - 1 - t[3]};
  std::reverse(moved.tets.begin(), moved.tets.end());
  const QualityReport r = compute_quality(moved);
  CHECK(r.n_inverted == q.n_inverted);
  CHECK(r.MiDA == doctest::Approx(q.MiDA).epsilon(1e-12));
  CHECK(r.MaDA == doctest::Approx(q.MaDA).epsilon(1e-12));
  CHECK(r.MaAR == doctest::Approx(q.MaAR).epsilon(1e-12));
  CHECK(r.AvAR == doctest::Approx(q.AvAR).epsilon(1e-12));
  CHECK(r.MaRE == doctest::Approx(q.MaRE).epsilon(1e-12));
  CHECK(r.AvRE == doctest::Approx(q.AvRE).epsilon(1e-12));
  CHECK(r.volume == doctest::Approx(q.volume).epsilon(1e-12));
  CHECK(r.min_dihedral_histogram == q.min_dihedral_histogram);
  CHECK(r.boundary_triangles == q.boundary_triangles);
  CHECK(q.volume == doctest::Approx(12.0).epsilon(0.2));  // a jittered 3×2×2 box
  CHECK(q.MiDA < 45.0);                                   // the jitter changed the shapes
}

TEST_CASE("quality: reports are bit-identical with 1 and 2 OpenMP threads") {
  const TetMesh m = cube6(20, 20, 12, 0.4);  // 28800 tets: several reduction blocks
  REQUIRE(m.tets.size() > 4 * isotet::kQualityBlock);
  // With a reference surface (the boundary, shifted) so the parallel distance queries are covered.
  isotet::TriMesh reference = isotet::boundary_surface(m);
  for (auto& v : reference.vertices) v += Vector3d(0.05, -0.02, 0.01);
  isotet::QualityOptions options;
  options.reference = &reference;
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const QualityReport one = compute_quality(m, options);
  omp_set_num_threads(2);
  const QualityReport two = compute_quality(m, options);
  omp_set_num_threads(saved);
  auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  CHECK(same_bits(one.MiDA, two.MiDA));
  CHECK(same_bits(one.MaDA, two.MaDA));
  CHECK(same_bits(one.MaAR, two.MaAR));
  CHECK(same_bits(one.AvAR, two.AvAR));
  CHECK(same_bits(one.MaRE, two.MaRE));
  CHECK(same_bits(one.AvRE, two.AvRE));
  CHECK(same_bits(one.volume, two.volume));
  CHECK(one.n_inverted == two.n_inverted);
  CHECK(one.min_dihedral_histogram == two.min_dihedral_histogram);
  CHECK(one.boundary_triangles == two.boundary_triangles);
  REQUIRE(one.distance.computed);
  CHECK(same_bits(one.distance.hausdorff, two.distance.hausdorff));
  CHECK(same_bits(one.distance.mesh_to_reference.mean, two.distance.mesh_to_reference.mean));
  CHECK(same_bits(one.distance.reference_to_mesh.p999, two.distance.reference_to_mesh.p999));
  CHECK(one.distance.hausdorff > 0.0);
  // The mean is accurate too: compare with a long-double sequential sum.
  long double sum = 0;
  for (const auto& t : m.tets)
    sum += isotet::tet_measures(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], m.vertices[t[3]]).aspect_ratio;
  CHECK(one.AvAR == doctest::Approx(double(sum / m.tets.size())).epsilon(1e-15));
}

TEST_CASE("quality: annotate_quality adds the per-tet fields") {
  TetMesh m = cube6();
  isotet::annotate_quality(m);
  const auto* f = m.find_cell_field("min_dihedral");
  REQUIRE(f != nullptr);
  REQUIRE(f->values.size() == 6);
  for (double v : f->values) CHECK(v == doctest::Approx(45).epsilon(kRel));
  REQUIRE(m.find_cell_field("aspect_ratio") != nullptr);
  CHECK(m.find_cell_field("aspect_ratio")->values[3] == doctest::Approx(std::sqrt(6.0)).epsilon(kRel));
  REQUIRE(m.find_cell_field("radius_edge") != nullptr);
  isotet::annotate_quality(m);  // again: replaced, not duplicated
  CHECK(m.cell_data.size() == 5);
  // Covariance measures (lib/numerics/covariance_measures.h): 0 for a regular tet, > 0 for the Kuhn tet.
  REQUIRE(m.find_cell_field("r_eig") != nullptr);
  REQUIRE(m.find_cell_field("r_log") != nullptr);
  CHECK(m.find_cell_field("r_log")->values[0] > 0.1);
  TetMesh regular = single_tet({1, 1, 1}, {-1, 1, -1}, {1, -1, -1}, {-1, -1, 1});
  isotet::annotate_quality(regular);
  CHECK(regular.find_cell_field("r_eig")->values[0] == doctest::Approx(0).epsilon(1e-12));
  CHECK(regular.find_cell_field("r_log")->values[0] == doctest::Approx(0).epsilon(1e-12));
  m.validate("annotated");
}

TEST_CASE("quality: a mesh without tets and a bad bin count are rejected") {
  TetMesh empty;
  CHECK_THROWS_AS(compute_quality(empty), isotet::InputError);
  isotet::QualityOptions options;
  options.histogram_bins = 0;
  CHECK_THROWS_AS(compute_quality(cube6(), options), isotet::InputError);
}

TEST_CASE("quality: SDM fidelity is |phi| of the B-spline at the boundary vertices, also in voxels") {
  const TetMesh m = cube6();
  isotet::Sdm sdm;
  sdm.grid.size = {21, 21, 21};
  sdm.grid.origin = Vector3d(-2, -2, -2);
  sdm.grid.spacing = Vector3d(0.25, 0.25, 0.5);
  sdm.values.assign(sdm.grid.sample_count(), -0.25);  // a constant is reproduced exactly
  isotet::QualityOptions options;
  options.sdm = &sdm;
  QualityReport q = compute_quality(m, options);
  REQUIRE(q.fidelity.computed);
  CHECK(q.fidelity.samples == 8);
  CHECK(q.fidelity.max_abs_phi == doctest::Approx(0.25).epsilon(1e-12));
  CHECK(q.fidelity.mean_abs_phi == doctest::Approx(0.25).epsilon(1e-12));
  CHECK(q.fidelity.max_abs_phi_voxels == doctest::Approx(1.0).epsilon(1e-12));  // min spacing 0.25
  CHECK(q.fidelity.mean_abs_phi_voxels == doctest::Approx(1.0).epsilon(1e-12));
  // Φ = x − 0.25 (linear, reproduced far from the grid border): |Φ| is 0.25 at x = 0 and 0.75 at x = 1.
  for (int k = 0; k < 21; ++k)
    for (int j = 0; j < 21; ++j)
      for (int i = 0; i < 21; ++i) sdm.at(i, j, k) = sdm.grid.world(i, j, k).x() - 0.25;
  q = compute_quality(m, options);
  CHECK(q.fidelity.max_abs_phi == doctest::Approx(0.75).epsilon(1e-6));
  CHECK(q.fidelity.mean_abs_phi == doctest::Approx(0.5).epsilon(1e-6));
  CHECK(q.fidelity.max_abs_phi_voxels == doctest::Approx(3.0).epsilon(1e-6));
  sdm.values[5] = NAN;
  CHECK_THROWS_AS(compute_quality(m, options), isotet::InputError);
}

TEST_CASE("quality: Hausdorff and mean distances between the unit cube and a cube twice its size") {
  // Reference: the boundary of the cube [-1/2, 3/2]³ (the unit cube scaled by 2 about its centre).
  // Mesh → reference: every point of the unit cube's surface is 1/2 from the big cube's surface.
  // Reference → mesh: each of the reference's 9 samples per face (centroids of the 3×3
  // subdivision, built here from the grid points) is outside [0, 1]³: the box distance
  // |max(lo − p, 0, p − hi)|.
  const TetMesh m = cube6();
  isotet::TriMesh reference = isotet::boundary_surface(m);
  for (auto& v : reference.vertices) v = 2.0 * (v - Vector3d(0.5, 0.5, 0.5)) + Vector3d(0.5, 0.5, 0.5);
  std::vector<double> backward;
  for (const auto& t : reference.triangles) {
    const Vector3d a = reference.vertices[t[0]], b = reference.vertices[t[1]], c = reference.vertices[t[2]];
    auto g = [&](int i, int j) { return Vector3d(a + (i * (b - a) + j * (c - a)) / 3.0); };
    std::vector<Vector3d> centroids;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; i + j < 3; ++j) {
        centroids.push_back((g(i, j) + g(i + 1, j) + g(i, j + 1)) / 3.0);
        if (i + j < 2) centroids.push_back((g(i + 1, j) + g(i + 1, j + 1) + g(i, j + 1)) / 3.0);
      }
    for (const Vector3d& p : centroids)
      backward.push_back((-p).cwiseMax(Vector3d::Zero()).cwiseMax(p - Vector3d(1, 1, 1)).norm());
  }
  REQUIRE(backward.size() == 108);
  const double back_max = *std::max_element(backward.begin(), backward.end());
  double back_mean = 0;
  for (double d : backward) back_mean += d / 108;
  std::sort(backward.begin(), backward.end());
  const double back_p999 = backward[107];  // ceil(0.999 · 108) = 108th
  isotet::QualityOptions options;
  options.reference = &reference;
  const QualityReport q = compute_quality(m, options);
  REQUIRE(q.distance.computed);
  CHECK(q.distance.mesh_to_reference.samples == 108);
  CHECK(q.distance.reference_to_mesh.samples == 108);
  CHECK(q.distance.mesh_to_reference.max == doctest::Approx(0.5).epsilon(1e-12));
  CHECK(q.distance.mesh_to_reference.p999 == doctest::Approx(0.5).epsilon(1e-12));
  CHECK(q.distance.mesh_to_reference.mean == doctest::Approx(0.5).epsilon(1e-12));
  CHECK(q.distance.reference_to_mesh.max == doctest::Approx(back_max).epsilon(1e-12));
  CHECK(q.distance.reference_to_mesh.p999 == doctest::Approx(back_p999).epsilon(1e-12));
  CHECK(q.distance.reference_to_mesh.mean == doctest::Approx(back_mean).epsilon(1e-12));
  CHECK(q.distance.hausdorff == doctest::Approx(back_max).epsilon(1e-12));
  CHECK(back_max < std::sqrt(3.0) / 2);  // the corners themselves are not sampled
  CHECK(q.distance.diagonal == doctest::Approx(2 * std::sqrt(3.0)).epsilon(1e-14));
  CHECK(q.distance.reference_volume == doctest::Approx(8.0).epsilon(1e-14));
  CHECK(q.distance.volume_error == doctest::Approx(-7.0 / 8).epsilon(1e-14));
  options.reference_options.reference_volume = 2.0;  // a given reference volume (a mask's)
  options.reference_options.voxel_size = 0.5;
  const QualityReport r = compute_quality(m, options);
  CHECK(r.distance.volume_error == doctest::Approx(-0.5).epsilon(1e-14));
  CHECK(r.distance.voxel_size == 0.5);
  const std::string table = isotet::format_quality_table({"m"}, {r});
  CHECK(table.find("reference voxel") != std::string::npos);
  const std::size_t row = table.find("volume error (relative)");
  REQUIRE(row != std::string::npos);
  const std::string line = table.substr(row, table.find('\n', row) - row);
  CHECK(line.substr(line.size() - 5) == " -0.5");
  const std::string json = isotet::format_quality_json("m", r);
  CHECK(json.find("\"volume_error\":-0.5,\"reference_components\":1,\"reference_euler\":2,\"topology_kept\":true,\"reference_voxel\":0.5}") != std::string::npos);
  isotet::TriMesh empty;
  options.reference = &empty;
  CHECK_THROWS_AS(compute_quality(m, options), isotet::InputError);
}

TEST_CASE("quality: the table and JSON show the exact values with fixed formatting") {
  // The cells of the row starting with `label`, split at runs of two or more spaces.
  auto cells = [](const std::string& table, const std::string& label) {
    std::vector<std::string> out;
    const std::size_t at = table.find("\n" + label + "  ");
    if (at == std::string::npos && table.rfind(label + "  ", 0) != 0) return out;
    const std::size_t begin = at == std::string::npos ? label.size() : at + 1 + label.size();
    const std::string line = table.substr(begin, table.find('\n', begin) - begin);
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && line[i] == ' ') ++i;
      std::size_t j = i;
      while (j < line.size() && !(line[j] == ' ' && (j + 1 == line.size() || line[j + 1] == ' '))) ++j;
      if (j > i) out.push_back(line.substr(i, j - i));
      i = j;
    }
    return out;
  };
  using Cells = std::vector<std::string>;
  const QualityReport q = compute_quality(cube6());
  const std::string table = isotet::format_quality_table({"cube6.vtk"}, {q});
  INFO(table);
  CHECK(cells(table, "file") == Cells{"cube6.vtk"});
  CHECK(cells(table, "MiDA (deg)") == Cells{"45.0000"});
  CHECK(cells(table, "MaDA (deg)") == Cells{"90.0000"});
  CHECK(cells(table, "MaAR") == Cells{"2.4495"});
  CHECK(cells(table, "AvRE") == Cells{"0.8660"});
  CHECK(cells(table, "closed 2-manifold") == Cells{"yes"});
  CHECK(cells(table, "volume") == Cells{"1"});
  CHECK(cells(table, "min dihedral [40,50)") == Cells{"6"});
  CHECK(cells(table, "min dihedral [170,180]") == Cells{"0"});
  CHECK(table.find("Hausdorff") == std::string::npos);
  const QualityReport bcc = compute_quality(single_tet({0, 0, 0}, {1, 0, 0}, {0.5, 0.5, 0.5}, {0.5, -0.5, 0.5}));
  const std::string two = isotet::format_quality_table({"cube6.vtk", "bcc"}, {q, bcc});
  CHECK(cells(two, "file") == Cells{"cube6.vtk", "bcc"});
  CHECK(cells(two, "MiDA (deg)") == Cells{"45.0000", "60.0000"});
  CHECK(cells(two, "MaAR") == Cells{"2.4495", "1.4142"});
  CHECK(cells(two, "MaRE") == Cells{"0.8660", "0.6455"});
  CHECK(cells(two, "min dihedral [60,70)") == Cells{"0", "1"});
  const std::string json = isotet::format_quality_json("a\"b.vtk", q);
  CHECK(json.find("{\"file\":\"a\\\"b.vtk\",\"n_vertices\":8,\"n_tets\":6,\"n_inverted\":0,\"MiDA\":45") == 0);
  CHECK(json.find("\"boundary_closed_manifold\":true") != std::string::npos);
  CHECK(json.find("\"min_dihedral_histogram\":[0,0,0,0,6,0,0,0,0,0,0,0,0,0,0,0,0,0]") != std::string::npos);
  const std::size_t volume = json.find("\"volume\":");
  REQUIRE(volume != std::string::npos);
  CHECK(std::strtod(json.c_str() + volume + 9, nullptr) == doctest::Approx(1.0).epsilon(1e-15));
  CHECK(json.find("phi_max") == std::string::npos);
  CHECK(json.back() == '}');
  QualityReport flat = q;
  flat.MaAR = INFINITY;
  CHECK(isotet::format_quality_json("f", flat).find("\"MaAR\":null") != std::string::npos);
  CHECK(isotet::format_quality_table({"f"}, {flat}).find("inf") != std::string::npos);
}

