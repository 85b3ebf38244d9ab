#include "lib/numerics/tet_measures.h"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

using Eigen::Vector3d;
using isotet::tet_measures;
using isotet::TetMeasures;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRel = 1e-9;

// Regular tet inscribed in the cube [-1, 1]³ (edge 2√2), positively oriented.
const Vector3d kRegular[4] = {{1, 1, 1}, {-1, 1, -1}, {1, -1, -1}, {-1, -1, 1}};
// The BCC lattice tet of METHOD.md.
const Vector3d kBcc[4] = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.5, 0.5}, {0.5, -0.5, 0.5}};
// One Kuhn (Freudenthal) tet of the unit cube: {0 ≤ z ≤ y ≤ x ≤ 1}.
const Vector3d kKuhn[4] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {1, 1, 1}};

TetMeasures measure(const Vector3d (&p)[4]) { return tet_measures(p[0], p[1], p[2], p[3]); }

}  // namespace

TEST_CASE("tet_measures: regular tet has dihedral acos(1/3), AR sqrt(3/2), RE sqrt(6)/4") {
  const TetMeasures m = measure(kRegular);
  const double dihedral = std::acos(1.0 / 3.0) * 180.0 / kPi;  // 70.528779...
  for (double angle : m.dihedral_deg) CHECK(angle == doctest::Approx(dihedral).epsilon(kRel));
  CHECK(m.min_dihedral_deg == doctest::Approx(70.52877936550931).epsilon(kRel));
  CHECK(m.max_dihedral_deg == doctest::Approx(dihedral).epsilon(kRel));
  CHECK(m.aspect_ratio == doctest::Approx(std::sqrt(1.5)).epsilon(kRel));
  CHECK(m.radius_edge == doctest::Approx(std::sqrt(6.0) / 4.0).epsilon(kRel));
  // Edge 2√2: volume = a³/(6√2) = 8/3, six times that is 16.
  CHECK(m.six_signed_volume == doctest::Approx(16.0).epsilon(kRel));
}

TEST_CASE("tet_measures: BCC tet has dihedrals 90 at its two long edges and 60 at the four short ones") {
  // Edges 01 and 23 have length 1, the others √3/2. The faces opposite 2 and 3 are the planes
  // through edge 01: normals (0,1,-1)/√2 and (0,-1,-1)/√2 (outward), orthogonal → 90°.
  // The shortest altitude is 3V/A = (1/4)/(√2/4) = 1/√2 with all four faces of area √2/4,
  // so AR = 1·√2. The circumcentre is (1/2, 0, 1/4): R = √5/4, RE = (√5/4)/(√3/2) = √15/6.
  const TetMeasures m = measure(kBcc);
  const double expected[6] = {90, 60, 60, 60, 60, 90};  // edges 01 02 03 12 13 23
  for (int e = 0; e < 6; ++e) CHECK(m.dihedral_deg[e] == doctest::Approx(expected[e]).epsilon(kRel));
  CHECK(m.min_dihedral_deg == doctest::Approx(60).epsilon(kRel));
  CHECK(m.max_dihedral_deg == doctest::Approx(90).epsilon(kRel));
  CHECK(m.aspect_ratio == doctest::Approx(std::sqrt(2.0)).epsilon(kRel));
  CHECK(m.radius_edge == doctest::Approx(std::sqrt(15.0) / 6.0).epsilon(kRel));
  CHECK(m.six_signed_volume == doctest::Approx(0.5).epsilon(kRel));
}

TEST_CASE("tet_measures: Kuhn tet of the cube has dihedrals 45,45,60,90,90,90, AR sqrt(6), RE sqrt(3)/2") {
  // {0 ≤ z ≤ y ≤ x ≤ 1} has outward facet normals (0,0,-1) [z≥0], (0,-1,1)/√2 [z≤y],
  // (-1,1,0)/√2 [y≤x], (1,0,0) [x≤1]. θ = 180° − angle between outward normals:
  //   z≥0 & z≤y: 45°   z≥0 & y≤x: 90°   z≥0 & x≤1: 90°
  //   z≤y & y≤x: 60°   z≤y & x≤1: 90°   y≤x & x≤1: 45°
  // Facets by opposite vertex: v0 ↔ x≤1, v1 ↔ y≤x, v2 ↔ z≤y, v3 ↔ z≥0; edge (i,j) lies on the
  // facets opposite the other two vertices: 01 → {v2,v3} 45, 02 → {v1,v3} 90, 03 → {v1,v2} 60,
  // 12 → {v0,v3} 90, 13 → {v0,v2} 90, 23 → {v0,v1} 45.
  // Edges 1,1,1,√2,√2,√3; largest faces (opposite v1, v2) have area √2/2, V = 1/6, so the
  // shortest altitude is (1/2)/(√2/2) = 1/√2 and AR = √3·√2 = √6. All four vertices are cube
  // corners: R = √3/2 (the cube's circumradius), shortest edge 1, RE = √3/2.
  const TetMeasures m = measure(kKuhn);
  const double expected[6] = {45, 90, 60, 90, 90, 45};
  for (int e = 0; e < 6; ++e) CHECK(m.dihedral_deg[e] == doctest::Approx(expected[e]).epsilon(kRel));
  CHECK(m.aspect_ratio == doctest::Approx(std::sqrt(6.0)).epsilon(kRel));
  CHECK(m.radius_edge == doctest::Approx(std::sqrt(3.0) / 2.0).epsilon(kRel));
  CHECK(m.six_signed_volume == doctest::Approx(1.0).epsilon(kRel));
}

TEST_CASE("tet_measures: an inverted tet has a negative volume and the measures of its mirror image") {
  const TetMeasures good = measure(kBcc);
  const TetMeasures bad = tet_measures(kBcc[1], kBcc[0], kBcc[2], kBcc[3]);  // two vertices swapped
  CHECK(bad.six_signed_volume == doctest::Approx(-0.5).epsilon(kRel));
  CHECK(bad.min_dihedral_deg == doctest::Approx(60).epsilon(kRel));
  CHECK(bad.max_dihedral_deg == doctest::Approx(90).epsilon(kRel));
  CHECK(bad.aspect_ratio == doctest::Approx(good.aspect_ratio).epsilon(1e-14));
  CHECK(bad.radius_edge == doctest::Approx(good.radius_edge).epsilon(1e-14));
}

TEST_CASE("tet_measures: a flat tet has infinite AR and RE and dihedral angles 0 and 180") {
  // Convex quadrilateral in z = 0.
  const TetMeasures quad = tet_measures({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0});
  CHECK(quad.six_signed_volume == 0.0);
  CHECK(quad.aspect_ratio == INFINITY);
  CHECK(quad.radius_edge == INFINITY);
  CHECK(quad.min_dihedral_deg == 0.0);
  CHECK(quad.max_dihedral_deg == 180.0);
  for (double angle : quad.dihedral_deg) CHECK((angle == 0.0 || angle == 180.0));
  // A point inside a triangle: the three small faces agree with each other (180° between them).
  const TetMeasures inner = tet_measures({0, 0, 0}, {3, 0, 0}, {0, 3, 0}, {1, 1, 0});
  CHECK(inner.min_dihedral_deg == 0.0);
  CHECK(inner.max_dihedral_deg == 180.0);
  // Two coincident vertices: faces through both have zero area, their angles count as 0.
  const TetMeasures collapsed = tet_measures({0, 0, 0}, {0, 0, 0}, {0, 1, 0}, {0, 0, 1});
  CHECK(collapsed.aspect_ratio == INFINITY);
  CHECK(collapsed.min_dihedral_deg == 0.0);
}

TEST_CASE("tet_measures: invariant under vertex permutation, rotation, translation and scaling") {
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Vector3d shift(10.5, -3.25, 7);
  const double scale = 3.7;
  for (const auto* tet : {&kRegular, &kBcc, &kKuhn}) {
    const TetMeasures reference = measure(*tet);
    Vector3d moved[4];
    for (int i = 0; i < 4; ++i) moved[i] = scale * (rotation * (*tet)[i]) + shift;
    int order[4] = {0, 1, 2, 3};
    int permutations = 0;
    do {
      const TetMeasures m = tet_measures(moved[order[0]], moved[order[1]], moved[order[2]], moved[order[3]]);
      CHECK(m.min_dihedral_deg == doctest::Approx(reference.min_dihedral_deg).epsilon(1e-12));
      CHECK(m.max_dihedral_deg == doctest::Approx(reference.max_dihedral_deg).epsilon(1e-12));
      CHECK(m.aspect_ratio == doctest::Approx(reference.aspect_ratio).epsilon(1e-12));
      CHECK(m.radius_edge == doctest::Approx(reference.radius_edge).epsilon(1e-12));
      CHECK(std::abs(m.six_signed_volume) ==
            doctest::Approx(std::abs(reference.six_signed_volume) * scale * scale * scale).epsilon(1e-12));
      // The sorted multiset of the six angles is invariant too.
      auto a = m.dihedral_deg, b = reference.dihedral_deg;
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      for (int e = 0; e < 6; ++e) CHECK(a[e] == doctest::Approx(b[e]).epsilon(1e-12));
      ++permutations;
    } while (std::next_permutation(order, order + 4));
    CHECK(permutations == 24);
  }
}

TEST_CASE("tet_measures: tet_shape extreme angles are bit-identical to the min and max of the six, slivers too") {
  // Pseudo-random tets, including nearly flat ones.
  unsigned state = 12345;
  auto next = [&]() {
    state = state * 1664525u + 1013904223u;
    return double(state >> 8) / double(1u << 24) - 0.5;
  };
  for (int trial = 0; trial < 2000; ++trial) {
    Vector3d p[4];
    for (auto& x : p) x = Vector3d(next(), next(), next());
    if (trial % 4 == 0) p[3] = (p[0] + p[1] + p[2]) / 3 + 1e-6 * Vector3d(next(), next(), next());
    const TetMeasures m = tet_measures(p[0], p[1], p[2], p[3]);
    const isotet::TetShape s = isotet::tet_shape(p[0], p[1], p[2], p[3]);
    const double lo = *std::min_element(m.dihedral_deg.begin(), m.dihedral_deg.end());
    const double hi = *std::max_element(m.dihedral_deg.begin(), m.dihedral_deg.end());
    CHECK(s.min_dihedral_deg == lo);
    CHECK(s.max_dihedral_deg == hi);
    CHECK(m.min_dihedral_deg == s.min_dihedral_deg);
    CHECK(m.aspect_ratio == s.aspect_ratio);
    CHECK(m.radius_edge == s.radius_edge);
    // Interior angles of a tet: each in (0, 180), and their sum lies in (360, 540) degrees.
    double sum = 0;
    for (double a : m.dihedral_deg) sum += a;
    CHECK(sum > 360.0 - 1e-9);
    CHECK(sum < 540.0 + 1e-9);
  }
}

namespace {

// Random tets (fixed seed), half of them mirrored, none near flat (volume ≥ 1e-3 of the cube).
std::vector<std::array<Vector3d, 4>> random_tets(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::array<Vector3d, 4>> out;
  while (int(out.size()) < n) {
    std::array<Vector3d, 4> p;
    for (Vector3d& x : p)
      for (int a = 0; a < 3; ++a) {
        const double c = u(rng);
        x[a] = c;
      }
    const double v = (p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0]));
    if (std::abs(v) < 1e-2) continue;
    if ((out.size() % 2 == 0) != (v > 0)) std::swap(p[0], p[1]);  // alternate the orientations
    out.push_back(p);
  }
  return out;
}

// Central differences at tet p: for each corner c and axis a, visit(c, a, measure(p + h e), measure(p − h e))
// with e the unit step of corner c along axis a.
template <class Measure, class Visit>
void central_differences(const std::array<Vector3d, 4>& p, double h, Measure measure, Visit visit) {
  for (int c = 0; c < 4; ++c)
    for (int a = 0; a < 3; ++a) {
      std::array<Vector3d, 4> plus = p, minus = p;
      plus[std::size_t(c)][a] += h;
      minus[std::size_t(c)][a] -= h;
      visit(c, a, measure(plus), measure(minus));
    }
}

}  // namespace

TEST_CASE("tet_measures: dihedral angle gradients are the central differences of tet_measures' angles") {
  double worst = 0;
  for (const auto& p : random_tets(200, 11)) {
    double angle[6];
    Vector3d gradient[6][4];
    isotet::dihedral_angles_with_gradients(p.data(), angle, gradient);
    const TetMeasures m = tet_measures(p[0], p[1], p[2], p[3]);
    for (int e = 0; e < 6; ++e) CHECK(angle[e] * 180.0 / kPi == doctest::Approx(m.dihedral_deg[std::size_t(e)]).epsilon(1e-12));
    const double h = 1e-6;
    central_differences(
        p, h, [](const std::array<Vector3d, 4>& q) { return tet_measures(q[0], q[1], q[2], q[3]); },
        [&](int c, int a, const TetMeasures& mp, const TetMeasures& mm) {
          for (int e = 0; e < 6; ++e) {
            const double fd = (mp.dihedral_deg[std::size_t(e)] - mm.dihedral_deg[std::size_t(e)]) * kPi / 180.0 / (2 * h);
            worst = std::max(worst, std::abs(fd - gradient[e][c][a]) / (1.0 + std::abs(fd)));
          }
        });
  }
  MESSAGE("largest relative difference " << worst);
  CHECK(worst < 1e-6);
}

TEST_CASE("tet_measures: aspect and radius-edge gradients are the central differences of tet_shape's ratios") {
  double worst_ar = 0, worst_re = 0;
  for (auto p : random_tets(200, 12)) {
    if ((p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0])) < 0) std::swap(p[0], p[1]);  // positively oriented
    double ar = 0, re = 0;
    Vector3d gar[4], gre[4];
    isotet::ratios_with_gradients(p.data(), ar, gar, re, gre);
    const isotet::TetShape s = isotet::tet_shape(p[0], p[1], p[2], p[3]);
    CHECK(ar == doctest::Approx(s.aspect_ratio).epsilon(1e-12));
    CHECK(re == doctest::Approx(s.radius_edge).epsilon(1e-12));
    const double h = 1e-7;
    central_differences(
        p, h, [](const std::array<Vector3d, 4>& q) { return isotet::tet_shape(q[0], q[1], q[2], q[3]); },
        [&](int c, int a, const isotet::TetShape& sp, const isotet::TetShape& sm) {
          const double fa = (sp.aspect_ratio - sm.aspect_ratio) / (2 * h), fr = (sp.radius_edge - sm.radius_edge) / (2 * h);
          worst_ar = std::max(worst_ar, std::abs(fa - gar[c][a]) / (1.0 + std::abs(fa)));
          worst_re = std::max(worst_re, std::abs(fr - gre[c][a]) / (1.0 + std::abs(fr)));
        });
  }
  MESSAGE("largest relative differences: AR " << worst_ar << ", RE " << worst_re);
  CHECK(worst_ar < 1e-5);
  CHECK(worst_re < 1e-5);
}
