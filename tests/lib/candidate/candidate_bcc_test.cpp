#include "lib/candidate/candidate_bcc.h"

#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <map>
#include <numeric>
#include <set>

#include "lib/candidate/boundary_cleanup.h"
#include "lib/numerics/bspline.h"
#include "lib/core/error.h"
#include "lib/core/tet_mesh.h"

using isotet::CandidateBccOptions;
using isotet::CandidateBccResult;
using isotet::Sdm;
using isotet::TetMesh;

namespace {

// A cubic grid of n^3 samples of `phi` over [lo, lo + (n-1)*step]^3.
Sdm sample(int n, double lo, double step, const std::function<double(const Eigen::Vector3d&)>& phi) {
  Sdm sdm;
  sdm.grid.size = {n, n, n};
  sdm.grid.origin = Eigen::Vector3d::Constant(lo);
  sdm.grid.spacing = Eigen::Vector3d::Constant(step);
  sdm.values.resize(sdm.grid.sample_count());
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) sdm.at(i, j, k) = phi(sdm.grid.world(i, j, k));
  return sdm;
}

Sdm sphere_sdm(double radius = 1.0, int n = 41) {
  return sample(n, -1.5, 3.0 / (n - 1), [radius](const Eigen::Vector3d& x) { return x.norm() - radius; });
}

Sdm torus_sdm(double big = 1.0, double small = 0.35, int n = 49) {
  return sample(n, -1.6, 3.2 / (n - 1), [big, small](const Eigen::Vector3d& x) {
    const double q = std::hypot(x.x(), x.y()) - big;
    return std::hypot(q, x.z()) - small;
  });
}

// A box [-b, b]^3 seen from its corner region: exact signed distance.
Sdm box_sdm(double b = 0.8, int n = 33) {
  return sample(n, -1.2, 2.4 / (n - 1), [b](const Eigen::Vector3d& x) {
    const Eigen::Vector3d q = x.cwiseAbs() - Eigen::Vector3d::Constant(b);
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  });
}

// The six interior dihedral angles of a tet, degrees.
std::array<double, 6> dihedral_angles(const Eigen::Vector3d p[4]) {
  std::array<double, 6> angles{};
  for (int e = 0; e < 6; ++e) {
    const int a = isotet::kTetEdges[e][0], b = isotet::kTetEdges[e][1];
    int c = -1, d = -1;
    for (int i = 0; i < 4; ++i)
      if (i != a && i != b) (c < 0 ? c : d) = i;
    const Eigen::Vector3d axis = (p[b] - p[a]).normalized();
    Eigen::Vector3d u = p[c] - p[a], w = p[d] - p[a];
    u -= axis * axis.dot(u);
    w -= axis * axis.dot(w);
    angles[e] = std::acos(std::clamp(u.normalized().dot(w.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
  }
  return angles;
}

std::array<std::int64_t, 3> lattice_point(const CandidateBccResult& r, const Eigen::Vector3d& x) {
  const Eigen::Vector3d p = (x - r.lattice_origin) / r.lattice_unit;
  std::array<std::int64_t, 3> q{};
  for (int a = 0; a < 3; ++a) q[a] = std::llround(p[a]);
  return q;
}

struct Checked {
  std::set<int> green_patterns;
  double max_boundary_phi = 0;
};

// Everything the issue asks of a candidate: conformity, orientation, (i)-(iii), BCC red tets.
Checked check_candidate(const CandidateBccResult& r, int components = 1) {
  const TetMesh& m = r.mesh;
  REQUIRE_NOTHROW(m.validate("candidate"));
  REQUIRE(m.tets.size() > 0);
  const auto* level = m.find_cell_field("level");
  const auto* green = m.find_cell_field("green");
  const auto* pattern = m.find_cell_field("green_pattern");
  REQUIRE(level);
  REQUIRE(green);
  REQUIRE(pattern);
  CHECK(r.red_tets + r.green_tets == m.tets.size());

  // Vertices sit exactly on the integer lattice.
  std::map<std::array<std::int64_t, 3>, int> index_of;
  std::size_t off_lattice = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    const auto q = lattice_point(r, m.vertices[v]);
    const Eigen::Vector3d back = r.lattice_origin + r.lattice_unit * Eigen::Vector3d(double(q[0]), double(q[1]), double(q[2]));
    if ((back - m.vertices[v]).norm() > 1e-9) ++off_lattice;
    index_of[q] = int(v);
  }
  CHECK(off_lattice == 0);
  CHECK(index_of.size() == m.vertices.size());

  // Orientation and red tets' shape.
  std::size_t inverted = 0, misshapen_red = 0, green_count = 0;
  Checked out;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    Eigen::Vector3d p[4];
    for (int k = 0; k < 4; ++k) p[k] = m.vertices[std::size_t(m.tets[t][k])];
    if (!(isotet::six_signed_volume(p[0], p[1], p[2], p[3]) > 0)) ++inverted;
    if (green->values[t] == 0) {
      for (double angle : dihedral_angles(p))
        if (std::abs(angle - 60.0) > 1e-7 && std::abs(angle - 90.0) > 1e-7) ++misshapen_red;
      // Size: edges h_l and (√3/2) h_l with h_l = h / 2^level.
      const double hl = r.spacing / std::ldexp(1.0, int(level->values[t]));
      if (std::abs((p[1] - p[0]).norm() - hl) > 1e-9 * r.spacing && std::abs((p[2] - p[0]).norm() - hl) > 1e-9 * r.spacing &&
          std::abs((p[3] - p[0]).norm() - hl) > 1e-9 * r.spacing)
        ++misshapen_red;
    } else {
      ++green_count;
      out.green_patterns.insert(int(pattern->values[t]));
    }
  }
  CHECK(inverted == 0);
  CHECK(misshapen_red == 0);
  CHECK(green_count == r.green_tets);

  // Every face used by one or two tets.
  std::map<std::array<int, 3>, int> face_use;
  for (const auto& t : m.tets)
    for (const auto& f : isotet::kTetFaces) {
      std::array<int, 3> key{t[f[0]], t[f[1]], t[f[2]]};
      std::sort(key.begin(), key.end());
      ++face_use[key];
    }
  std::size_t overused = 0, single = 0;
  for (const auto& [key, count] : face_use) {
    overused += count > 2;
    single += count == 1;
  }
  CHECK(overused == 0);
  const auto faces = isotet::boundary_faces(m);
  CHECK(faces.size() == single);

  // No hanging node: no vertex strictly inside an edge (lattice points on a segment are the
  // gcd-spaced ones).
  std::set<std::pair<int, int>> edges;
  for (const auto& t : m.tets)
    for (const auto& e : isotet::kTetEdges) edges.insert({std::min(t[e[0]], t[e[1]]), std::max(t[e[0]], t[e[1]])});
  std::size_t hanging = 0;
  for (const auto& [a, b] : edges) {
    const auto pa = lattice_point(r, m.vertices[std::size_t(a)]), pb = lattice_point(r, m.vertices[std::size_t(b)]);
    std::int64_t d[3], g = 0;
    for (int i = 0; i < 3; ++i) {
      d[i] = pb[i] - pa[i];
      g = std::gcd(g, std::abs(d[i]));
    }
    for (std::int64_t s = 1; s < g; ++s)
      if (index_of.count({pa[0] + d[0] / g * s, pa[1] + d[1] / g * s, pa[2] + d[2] / g * s})) ++hanging;
  }
  CHECK(hanging == 0);

  // (i) closed manifold boundary, (ii) no tet with four boundary nodes, (iii) no interior edge
  // between two boundary nodes.
  const auto topo = isotet::surface_topology(faces);
  CHECK(topo.closed_manifold());
  CHECK(topo.components == components);  // one surface per part: no enclosed pockets
  const auto violations = isotet::boundary_violations(m);
  CHECK(violations.nonmanifold_edges == 0);
  CHECK(violations.nonmanifold_vertices == 0);
  CHECK(violations.four_boundary_node_tets == 0);
  CHECK(violations.interior_boundary_edges == 0);
  return out;
}

}  // namespace

TEST_CASE("candidate_bcc: sphere candidate is conforming, oriented, BCC-red and topologically clean") {
  CandidateBccOptions o;
  o.cells = 8;
  o.levels = 2;
  o.uniform = true;
  const auto r = candidate_bcc(sphere_sdm(), o);
  const Checked c = check_candidate(r);
  // Uniform refinement of a sphere is symmetric: no two-edge greens are needed.
  CHECK(c.green_patterns == std::set<int>{1, 3});
  CHECK(r.levels == 2);
  CHECK(r.finest_spacing == doctest::Approx(r.spacing / 4));
  CHECK(r.tets_per_level.size() == 3);
  CHECK(r.tets_per_level[2] > 0);
  // The volume covers the ball (boundary just outside the surface) but not much more.
  const double ball = 4.0 / 3.0 * M_PI;
  CHECK(isotet::mesh_volume(r.mesh) > ball);
  CHECK(isotet::mesh_volume(r.mesh) < ball * 2.5);
}

TEST_CASE("candidate_bcc: torus candidate passes the checks and has genus one") {
  CandidateBccOptions o;
  o.cells = 10;
  o.levels = 2;
  const auto r = candidate_bcc(torus_sdm(), o);
  check_candidate(r);
  // Genus one: Euler characteristic 0 of the boundary.
  CHECK(isotet::surface_topology(isotet::boundary_faces(r.mesh)).euler_characteristic == 0);
}

TEST_CASE("candidate_bcc: curvature-graded box candidate passes the checks and uses all three green patterns") {
  CandidateBccOptions o;
  o.cells = 7;
  o.levels = 2;
  o.curvature_threshold = 0.3;  // flat faces stay coarse, edges and corners are refined
  const auto r = candidate_bcc(box_sdm(), o);
  const Checked c = check_candidate(r);
  CHECK(c.green_patterns == std::set<int>{1, 2, 3});
  CHECK(r.green_by_pattern[1] > 0);
  CHECK(r.green_by_pattern[2] > 0);
  CHECK(r.green_by_pattern[3] > 0);
}

TEST_CASE("candidate_bcc: box corner candidate passes the checks") {
  CandidateBccOptions o;
  o.cells = 7;
  o.levels = 2;
  o.curvature_threshold = 0.3;
  const auto r = candidate_bcc(box_sdm(), o);
  check_candidate(r);
}

TEST_CASE("candidate_bcc: the graded sphere has fewer tets than the full lattice at the finest spacing") {
  CandidateBccOptions o;
  o.cells = 6;
  o.levels = 2;
  const auto graded = candidate_bcc(sphere_sdm(1.0, 49), o);
  CHECK(graded.tets_per_level[2] > 0);
  o.cells = 0;
  o.levels = 0;
  o.spacing = graded.finest_spacing;
  const auto flat = candidate_bcc(sphere_sdm(1.0, 49), o);
  CHECK(graded.mesh.tets.size() < flat.mesh.tets.size());
  // Same boundary: the finest layer is the same lattice.
  CHECK(graded.boundary_vertices == flat.boundary_vertices);
  MESSAGE("graded ", graded.mesh.tets.size(), " tets, finest lattice ", flat.mesh.tets.size());
}

TEST_CASE("candidate_bcc: the same input gives the same mesh with 1 and 2 threads") {
  CandidateBccOptions o;
  o.cells = 8;
  o.levels = 2;
  o.curvature_threshold = 0.6;
  const Sdm sdm = torus_sdm();
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto a = candidate_bcc(sdm, o);
  omp_set_num_threads(2);
  const auto b = candidate_bcc(sdm, o);
  omp_set_num_threads(threads);
  CHECK(a.mesh.vertices == b.mesh.vertices);
  CHECK(a.mesh.tets == b.mesh.tets);
  REQUIRE(a.mesh.cell_data.size() == b.mesh.cell_data.size());
  for (std::size_t i = 0; i < a.mesh.cell_data.size(); ++i) CHECK(a.mesh.cell_data[i].values == b.mesh.cell_data[i].values);
}

TEST_CASE("candidate_bcc: an SDM with nothing inside, NaN samples or bad options is an InputError") {
  Sdm outside = sphere_sdm(1.0, 9);
  for (double& v : outside.values) v = std::abs(v) + 0.1;
  CHECK_THROWS_WITH_AS(candidate_bcc(outside), "SDM: the SDM has no negative sample, so nothing is inside",
                       isotet::InputError);
  Sdm nan = sphere_sdm(1.0, 9);
  nan.values[17] = NAN;
  CHECK_THROWS_AS(candidate_bcc(nan), isotet::InputError);
  CandidateBccOptions o;
  o.levels = 11;
  CHECK_THROWS_AS(candidate_bcc(sphere_sdm(1.0, 9), o), isotet::InputError);
  o.levels = 1;
  o.spacing = -1;
  CHECK_THROWS_AS(candidate_bcc(sphere_sdm(1.0, 9), o), isotet::InputError);
}

TEST_CASE("candidate_bcc: a spacing finer than the memory allows is refused up front") {
  const char* old = std::getenv("ISOTET_MEMORY_LIMIT");
  const std::string saved = old ? old : "";
  setenv("ISOTET_MEMORY_LIMIT", "1M", 1);
  CandidateBccOptions o;
  o.spacing = 0.01;  // 300+ cells per axis: ~ 4e8 coarse tets
  o.levels = 1;
  CHECK_THROWS_AS(candidate_bcc(sphere_sdm(1.0, 9), o), isotet::ResourceError);
  if (old)
    setenv("ISOTET_MEMORY_LIMIT", saved.c_str(), 1);
  else
    unsetenv("ISOTET_MEMORY_LIMIT");
}

namespace {

// Boundary figures recomputed from the mesh alone: green / below-finest tets with a boundary
// vertex, and the largest `phi` at a boundary vertex.
struct BoundaryLayer {
  std::size_t green_touching = 0, coarse_touching = 0, boundary_vertices = 0;
  double max_phi = -INFINITY, min_phi = INFINITY;
};
BoundaryLayer boundary_layer(const CandidateBccResult& r, const std::function<double(const Eigen::Vector3d&)>& phi) {
  const TetMesh& m = r.mesh;
  const auto bverts = isotet::boundary_vertices(isotet::boundary_faces(m));
  std::vector<char> on(m.vertices.size(), 0);
  for (int v : bverts) on[std::size_t(v)] = 1;
  BoundaryLayer out;
  out.boundary_vertices = bverts.size();
  for (int v : bverts) {
    out.max_phi = std::max(out.max_phi, phi(m.vertices[std::size_t(v)]));
    out.min_phi = std::min(out.min_phi, phi(m.vertices[std::size_t(v)]));
  }
  const auto* level = m.find_cell_field("level");
  const auto* green = m.find_cell_field("green");
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    bool touches = false;
    for (int v : m.tets[t]) touches = touches || on[std::size_t(v)];
    if (!touches) continue;
    out.green_touching += green->values[t] != 0;
    out.coarse_touching += int(level->values[t]) < r.levels;
  }
  return out;
}

double sphere_phi(const Eigen::Vector3d& x) { return x.norm() - 1.0; }
double torus_phi(const Eigen::Vector3d& x) { return std::hypot(std::hypot(x.x(), x.y()) - 1.0, x.z()) - 0.35; }

}  // namespace

TEST_CASE("candidate_bcc: by default no green or coarse tet touches the boundary, graded inside (sphere, torus)") {
  for (int shape = 0; shape < 2; ++shape) {
    CAPTURE(shape);
    CandidateBccOptions o;
    o.cells = 6;
    o.levels = 2;
    const Sdm sdm = shape == 0 ? sphere_sdm(1.0, 49) : torus_sdm(1.0, 0.35, 65);
    const auto r = candidate_bcc(sdm, o);
    check_candidate(r);
    const BoundaryLayer b = boundary_layer(r, shape == 0 ? sphere_phi : torus_phi);
    CHECK(b.boundary_vertices > 100);
    CHECK(b.green_touching == 0);
    CHECK(b.coarse_touching == 0);
    CHECK(r.green_boundary_tets == 0);
    CHECK(r.coarse_boundary_tets == 0);
    CHECK(r.boundary_vertices == b.boundary_vertices);
    // Graded: the sphere's interior holds coarser tets and green closure tets (the thin torus is
    // all boundary layer).
    if (shape == 0) {
      CHECK(r.tets_per_level[0] + r.tets_per_level[1] > 0);
      CHECK(r.green_tets > 0);
    }
    MESSAGE("tets ", r.mesh.tets.size(), " per level ", r.tets_per_level[0], " ", r.tets_per_level[1], " ",
            r.tets_per_level[2], ", green ", r.green_tets);
  }
}

TEST_CASE("candidate_bcc: the vertex-inside rule puts the boundary within one finest edge of the surface") {
  CandidateBccOptions o;
  o.cells = 6;
  o.levels = 2;
  const Sdm sdm = sphere_sdm(1.0, 49);
  const auto r = candidate_bcc(sdm, o);
  const BoundaryLayer b = boundary_layer(r, sphere_phi);
  // Every boundary vertex belongs to a kept tet with a vertex inside, at most one finest edge
  // away (the clean-up may add a ring: then up to two).
  CHECK(b.max_phi / r.finest_spacing < 2.0);
  CHECK(b.min_phi / r.finest_spacing > -1.0);
  CHECK(r.boundary_phi_max < 2.0);
  CHECK(r.boundary_phi_mean < 0.6);
  // The old rule (a vertex inside or may cross) reaches farther out.
  o.keep = isotet::CandidateKeep::PossiblyInside;
  const auto wide = candidate_bcc(sdm, o);
  check_candidate(wide);
  CHECK(boundary_layer(wide, sphere_phi).max_phi > b.max_phi);
  CHECK(wide.boundary_phi_mean > r.boundary_phi_mean);
  // Centroid rule: the boundary straddles the surface.
  o.keep = isotet::CandidateKeep::CentroidInside;
  const auto mid = candidate_bcc(sdm, o);
  check_candidate(mid);
  CHECK(boundary_layer(mid, sphere_phi).min_phi < 0);
  MESSAGE("boundary Φ (finest h): vertex ", b.min_phi / r.finest_spacing, " .. ", b.max_phi / r.finest_spacing,
          " mean |Φ| ", r.boundary_phi_mean, "; possibly ", wide.boundary_phi_mean, "; centroid ", mid.boundary_phi_mean);
}

TEST_CASE("candidate_bcc: principal curvatures of an analytic cylinder and saddle") {
  // Cylinder of radius 0.5 along z: κ = 2 and 0.
  const Sdm cylinder = sample(41, -1.0, 0.05, [](const Eigen::Vector3d& x) { return std::hypot(x.x(), x.y()) - 0.5; });
  const isotet::BsplineVolume cyl(cylinder);
  const auto c = isotet::surface_curvatures(cyl, Eigen::Vector3d(0.52, 0.03, 0.1));
  CHECK(c.max_abs == doctest::Approx(2.0).epsilon(0.01));
  CHECK(c.mean == doctest::Approx(1.0).epsilon(0.01));
  CHECK(std::abs(c.gaussian) < 0.02);
  // Saddle z = (x² − y²)/2 at the origin: κ = ±1, mean 0 (which the old mean-curvature rule saw as flat).
  const Sdm saddle = sample(41, -1.0, 0.05, [](const Eigen::Vector3d& x) { return x.z() - 0.5 * (x.x() * x.x() - x.y() * x.y()); });
  const isotet::BsplineVolume sad(saddle);
  const auto s = isotet::surface_curvatures(sad, Eigen::Vector3d(0, 0, 0.02));
  CHECK(s.max_abs == doctest::Approx(1.0).epsilon(0.01));
  CHECK(std::abs(s.mean) < 0.01);
  CHECK(s.gaussian == doctest::Approx(-1.0).epsilon(0.02));
  // Sphere of radius 1: κ = 1, 1, positive on a convex surface.
  const isotet::BsplineVolume sph(sphere_sdm(1.0, 49));
  const auto p = isotet::surface_curvatures(sph, Eigen::Vector3d(0.3, 0.5, 0.75));
  CHECK(p.max_abs == doctest::Approx(1.0).epsilon(0.02));
  CHECK(p.mean == doctest::Approx(1.0).epsilon(0.02));
  CHECK(p.gaussian == doctest::Approx(1.0).epsilon(0.04));
}

TEST_CASE("candidate_bcc: the curvature option coarsens the boundary layer where the surface is flat") {
  // A box: its faces are flat (κ = 0), its rounded edges and corners are not.
  CandidateBccOptions o;
  o.cells = 7;
  o.levels = 2;
  o.curvature_threshold = 0.3;
  const auto graded = candidate_bcc(box_sdm(), o);
  check_candidate(graded);
  o.curvature_threshold = 0;
  const auto uniform = candidate_bcc(box_sdm(), o);
  o.uniform = true;
  o.curvature_threshold = 0.3;
  const auto uniform_flag = candidate_bcc(box_sdm(), o);
  CHECK(uniform_flag.mesh.tets == uniform.mesh.tets);
  CHECK(graded.mesh.tets.size() < uniform.mesh.tets.size());
  CHECK(graded.coarse_boundary_tets > 0);
  CHECK(uniform.coarse_boundary_tets == 0);
  MESSAGE("box: curvature-graded ", graded.mesh.tets.size(), " tets, uniform layer ", uniform.mesh.tets.size());
}

TEST_CASE("candidate_bcc: where the clean-up bridges a slot narrower than the coarse tets, step 5 refines it") {
  // Two boxes facing each other across a slot 0.24 wide: flat faces, so the curvature rule leaves
  // the boundary coarse (tets ~0.3), and the clean-up must add tets across the slot, whose
  // interior vertices then lie outside the surface.
  auto box = [](const Eigen::Vector3d& x, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    const Eigen::Vector3d q = (x - 0.5 * (lo + hi)).cwiseAbs() - 0.5 * (hi - lo);
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  };
  const Sdm slot = sample(49, -1.2, 2.4 / 48, [&](const Eigen::Vector3d& x) {
    return std::min(box(x, {-0.85, -0.6, -0.6}, {-0.12, 0.6, 0.6}), box(x, {0.12, -0.6, -0.6}, {0.85, 0.6, 0.6}));
  });
  CandidateBccOptions o;
  o.cells = 7;
  o.levels = 2;
  o.curvature_threshold = 0.3;
  o.refine_outside_interior = false;
  const auto plain = candidate_bcc(slot, o);
  o.refine_outside_interior = true;
  const auto refined = candidate_bcc(slot, o);
  check_candidate(refined, 2);  // the slot now parts the two boxes
  // Without step 5 the clean-up's tets across the slot join them into one part.
  CHECK(isotet::surface_topology(isotet::boundary_faces(plain.mesh)).components == 1);
  MESSAGE("slot: interior vertices outside the surface ", plain.outside_interior_left, " without step 5, ",
          refined.outside_interior_left, " with it (", refined.outside_refinement_builds, " more builds, ",
          refined.outside_interior_refined, " refined around); tets ", plain.mesh.tets.size(), " -> ", refined.mesh.tets.size());
  CHECK(plain.outside_interior_left > 0);
  CHECK(plain.outside_refinement_builds == 0);
  CHECK(refined.outside_refinement_builds >= 1);
  CHECK(refined.outside_interior_refined > 0);
  CHECK(refined.outside_interior_left == 0);
  CHECK(refined.mesh.tets.size() > plain.mesh.tets.size());
}

TEST_CASE("candidate_bcc: feature points get one level more than the layer, and only near them") {
  // Uniform layer at level 1 of a sphere, level 2 around one point on it: the tets at level 2 are
  // the children of level-1 tets whose box, padded by one level-1 spacing h1, holds the point (all
  // their vertices within h1 + the tet's box diagonal, √3·h1, of it), and the closure's neighbours.
  CandidateBccOptions o;
  o.cells = 8;
  o.levels = 2;
  o.uniform = true;
  o.feature_levels = 1;
  const Eigen::Vector3d point(1.0, 0.0, 0.0);
  o.feature_points = {point};
  const auto r = candidate_bcc(sphere_sdm(), o);
  check_candidate(r);
  const double h1 = r.spacing / 2;
  const auto& level = r.mesh.cell_data[0].values;
  REQUIRE(r.mesh.cell_data[0].name == "level");
  std::size_t fine = 0;
  double farthest = 0;
  for (std::size_t t = 0; t < r.mesh.tets.size(); ++t) {
    if (level[t] != 2) continue;
    ++fine;
    for (int v : r.mesh.tets[t]) farthest = std::max(farthest, (r.mesh.vertices[std::size_t(v)] - point).norm());
  }
  CHECK(fine >= 8);
  CHECK(farthest <= 4 * h1);
  // Elsewhere the layer is at level 1: the same boundary as a uniform layer at one level less
  // far from the point (boundary vertices beyond 5 h1 of it coincide).
  CandidateBccOptions coarser = o;
  coarser.levels = 1;
  coarser.feature_levels = 0;
  coarser.feature_points.clear();
  coarser.spacing = r.spacing;
  coarser.cells = 0;
  const auto c = candidate_bcc(sphere_sdm(), coarser);
  auto far_boundary = [&](const TetMesh& m) {
    std::set<std::array<double, 3>> out;
    for (int v : isotet::boundary_vertices(isotet::boundary_faces(m)))
      if ((m.vertices[std::size_t(v)] - point).norm() > 5 * h1)
        out.insert({m.vertices[std::size_t(v)].x(), m.vertices[std::size_t(v)].y(), m.vertices[std::size_t(v)].z()});
    return out;
  };
  CHECK(far_boundary(r.mesh) == far_boundary(c.mesh));
  CHECK(r.tets_per_level[2] == fine);
  // Bad options.
  o.feature_levels = 3;
  CHECK_THROWS_AS(candidate_bcc(sphere_sdm(1.0, 9), o), isotet::InputError);
  o.feature_levels = 1;
  o.feature_points = {Eigen::Vector3d(NAN, 0, 0)};
  CHECK_THROWS_AS(candidate_bcc(sphere_sdm(1.0, 9), o), isotet::InputError);
}
