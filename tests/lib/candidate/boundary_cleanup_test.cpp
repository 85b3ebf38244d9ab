#include "lib/candidate/boundary_cleanup.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>

#include "lib/candidate/bcc_lattice.h"
#include "lib/candidate/red_green_refine.h"
#include "lib/core/tet_mesh.h"

using namespace isotet;

namespace {

TetMesh tets_from(const std::vector<Eigen::Vector3d>& vertices, const std::vector<std::array<int, 4>>& tets) {
  TetMesh m;
  m.vertices = vertices;
  m.tets = tets;
  return m;
}

// An unrefined coarse BCC lattice of n^3 cubes as a TetMesh (unit spacing 4 lattice units).
TetMesh lattice_mesh(int n) {
  bcc::BccLattice lattice;
  lattice.levels = 1;
  lattice.cells = {n, n, n};
  const auto rg = red_green_refine(bcc::coarse_tets(lattice, [](const bcc::LatticeTet&) { return true; }), 1,
                                   [](const bcc::LatticeTet&) { return false; });
  TetMesh m;
  for (auto p : rg.points) m.vertices.push_back(lattice.world(p));
  m.tets = rg.tets;
  return m;
}

// The same lattice with scattered tets red-refined over two levels and the green closure: a graded
// pool of red and green tets.
TetMesh graded_lattice_mesh(int n) {
  bcc::BccLattice lattice;
  lattice.levels = 2;
  lattice.cells = {n, n, n};
  const auto rg = red_green_refine(bcc::coarse_tets(lattice, [](const bcc::LatticeTet&) { return true; }), 2,
                                   [](const bcc::LatticeTet& t) {
                                     std::uint64_t h = 0;
                                     for (bcc::PointKey v : t.v) h = (h ^ v) * 0x9e3779b97f4a7c15ULL;
                                     return (h >> 40) % 100 < 35;
                                   });
  TetMesh m;
  for (auto p : rg.points) m.vertices.push_back(lattice.world(p) / 2.0);
  m.tets = rg.tets;
  return m;
}

// Violations of (i)-(iii) counted by brute force from the definitions (maps of faces and edges),
// independently of the library's ViolationSearch: the truth the clean-up tests compare against.
struct BruteViolations {
  std::size_t nonmanifold_edges = 0, nonmanifold_vertices = 0, four_boundary_node_tets = 0, interior_boundary_edges = 0;
};
BruteViolations brute_violations(const TetMesh& m, const std::vector<char>& keep) {
  std::map<std::array<int, 3>, int> face_count;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    if (!keep[t]) continue;
    for (const auto& f : kTetFaces) {
      std::array<int, 3> key{m.tets[t][f[0]], m.tets[t][f[1]], m.tets[t][f[2]]};
      std::sort(key.begin(), key.end());
      ++face_count[key];
    }
  }
  std::vector<std::array<int, 3>> faces;
  for (const auto& [f, c] : face_count)
    if (c == 1) faces.push_back(f);
  std::set<int> boundary;
  std::map<std::pair<int, int>, int> edge_faces;
  for (const auto& f : faces) {
    boundary.insert(f.begin(), f.end());
    for (int k = 0; k < 3; ++k) ++edge_faces[{std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3])}];
  }
  BruteViolations out;
  std::set<int> on_bad_edge;
  for (const auto& [e, c] : edge_faces)
    if (c != 2) {
      ++out.nonmanifold_edges;
      on_bad_edge.insert({e.first, e.second});
    }
  // A vertex's boundary faces, joined when they share an edge at the vertex: one component = a disc.
  for (int v : boundary) {
    if (on_bad_edge.count(v)) continue;
    std::vector<std::array<int, 3>> fan;
    for (const auto& f : faces)
      if (std::find(f.begin(), f.end(), v) != f.end()) fan.push_back(f);
    std::vector<int> component(fan.size(), -1);
    int components = 0;
    for (std::size_t s = 0; s < fan.size(); ++s) {
      if (component[s] >= 0) continue;
      std::vector<std::size_t> stack{s};
      component[s] = components;
      while (!stack.empty()) {
        const std::size_t a = stack.back();
        stack.pop_back();
        for (std::size_t b = 0; b < fan.size(); ++b) {
          if (component[b] >= 0) continue;
          int shared = 0;
          for (int x : fan[a]) shared += std::count(fan[b].begin(), fan[b].end(), x);
          if (shared == 2) {  // v and one more vertex: an edge at v
            component[b] = components;
            stack.push_back(b);
          }
        }
      }
      ++components;
    }
    out.nonmanifold_vertices += components > 1;
  }
  std::set<std::pair<int, int>> interior_edges;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    if (!keep[t]) continue;
    int count = 0;
    for (int v : m.tets[t]) count += int(boundary.count(v));
    out.four_boundary_node_tets += count == 4;
    for (const auto& e : kTetEdges) {
      const int u = std::min(m.tets[t][e[0]], m.tets[t][e[1]]), v = std::max(m.tets[t][e[0]], m.tets[t][e[1]]);
      if (boundary.count(u) && boundary.count(v) && !edge_faces.count({u, v})) interior_edges.insert({u, v});
    }
  }
  out.interior_boundary_edges = interior_edges.size();
  return out;
}

}  // namespace

TEST_CASE("boundary_cleanup: violation counts of small meshes") {
  const std::vector<Eigen::Vector3d> v = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1},
                                          {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}, {1, 1, -1}};
  // One tet: all four nodes on the boundary.
  auto one = boundary_violations(tets_from(v, {{0, 1, 2, 3}}));
  CHECK(one.four_boundary_node_tets == 1);
  CHECK(one.nonmanifold_edges == 0);
  CHECK(one.nonmanifold_vertices == 0);
  CHECK(one.interior_boundary_edges == 0);
  // Two tets sharing only vertex 0: a pinched vertex.
  auto pinched = boundary_violations(tets_from(v, {{0, 1, 2, 3}, {0, 4, 6, 5}}));
  CHECK(pinched.nonmanifold_vertices == 1);
  CHECK(pinched.nonmanifold_edges == 0);
  CHECK(pinched.four_boundary_node_tets == 2);
  // Two tets sharing only edge 0-1: the edge has four boundary faces.
  auto edge = boundary_violations(tets_from(v, {{0, 1, 2, 3}, {0, 1, 6, 5}}));
  CHECK(edge.nonmanifold_edges == 1);
}

TEST_CASE("boundary_cleanup: an interior lattice node's star has no violation except the boundary edges test") {
  const TetMesh m = lattice_mesh(4);
  // The whole lattice: closed manifold boundary.
  const auto all = boundary_violations(m);
  CHECK(all.nonmanifold_edges == 0);
  CHECK(all.nonmanifold_vertices == 0);
}

TEST_CASE("boundary_cleanup: keep rule keeps tets with a node inside or that may cross, drops the certain outside") {
  const TetMesh m = tets_from({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 1, 2, 3}});
  // Reach of vertex 0 is 1, of the others sqrt(2).
  CHECK(keep_possibly_inside(m, {-0.1, 5, 5, 5})[0] == 1);
  CHECK(keep_possibly_inside(m, {0.9, 1.3, 1.3, 1.3})[0] == 1);
  CHECK(keep_possibly_inside(m, {1.0, 0.1, 0.1, 0.1})[0] == 0);  // vertex 0's unit ball holds the tet
  CHECK(keep_possibly_inside(m, {0.5, 1.5, 0.1, 0.1})[0] == 0);
}

TEST_CASE("boundary_cleanup: growing two edge-sharing tets of a lattice fixes all violations and only adds tets") {
  const TetMesh m = lattice_mesh(6);
  // Two tets that share exactly one edge near the middle of the lattice.
  const Eigen::Vector3d middle = Eigen::Vector3d::Constant(12.0);
  std::vector<int> order(m.tets.size());
  for (std::size_t t = 0; t < order.size(); ++t) order[t] = int(t);
  auto centroid = [&](int t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int v : m.tets[std::size_t(t)]) c += m.vertices[std::size_t(v)] / 4.0;
    return c;
  };
  std::sort(order.begin(), order.end(), [&](int a, int b) { return (centroid(a) - middle).norm() < (centroid(b) - middle).norm(); });
  const int first = order[0];
  int second = -1;
  for (int t : order) {
    int shared = 0;
    for (int v : m.tets[std::size_t(t)]) shared += std::count(m.tets[std::size_t(first)].begin(), m.tets[std::size_t(first)].end(), v);
    if (shared == 2) {
      second = t;
      break;
    }
  }
  REQUIRE(second >= 0);
  std::vector<char> keep(m.tets.size(), 0);
  keep[std::size_t(first)] = keep[std::size_t(second)] = 1;
  std::vector<double> phi(m.vertices.size());
  for (std::size_t v = 0; v < phi.size(); ++v) phi[v] = (m.vertices[v] - middle).norm() - 1.0;
  const auto stats = enforce_boundary_topology(m, phi, keep);
  CHECK(stats.rounds >= 1);
  CHECK(stats.fixed_nonmanifold_edges >= 1);
  CHECK(stats.added > 0);
  CHECK(keep[std::size_t(first)] == 1);
  CHECK(keep[std::size_t(second)] == 1);
  TetMesh kept;
  kept.vertices = m.vertices;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    if (keep[t]) kept.tets.push_back(m.tets[t]);
  CHECK(std::size_t(std::count(keep.begin(), keep.end(), 1)) == 2 + stats.added);
  CHECK(boundary_violations(kept).total() == 0);
  CHECK(surface_topology(boundary_faces(kept)).closed_manifold());
}

TEST_CASE("boundary_cleanup: a thin enclosed pocket is filled, a deep void stays") {
  const TetMesh m = lattice_mesh(6);
  const Eigen::Vector3d middle = Eigen::Vector3d::Constant(12.0);
  std::vector<char> keep(m.tets.size(), 1);
  std::vector<std::size_t> pocket;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int v : m.tets[t]) c += m.vertices[std::size_t(v)] / 4.0;
    if ((c - middle).norm() < 6.0) pocket.push_back(t);
  }
  REQUIRE(pocket.size() > 10);
  SUBCASE("thin: Φ below 4 edges everywhere") {
    for (std::size_t t : pocket) keep[t] = 0;
    std::vector<double> phi(m.vertices.size(), -1.0);
    CHECK(fill_thin_cavities(m, phi, keep) == pocket.size());
    CHECK(std::count(keep.begin(), keep.end(), 1) == std::ptrdiff_t(m.tets.size()));
  }
  SUBCASE("deep: Φ of 100 at the centre") {
    for (std::size_t t : pocket) keep[t] = 0;
    std::vector<double> phi(m.vertices.size(), -1.0);
    for (std::size_t v = 0; v < phi.size(); ++v)
      if ((m.vertices[v] - middle).norm() < 1e-9) phi[v] = 100.0;
    CHECK(fill_thin_cavities(m, phi, keep) == 0);
    for (std::size_t t : pocket) CHECK(keep[t] == 0);
  }
}

TEST_CASE("boundary_cleanup: on scattered kept sets the local passes give the result of passes over everything, with no violation or thin pocket left") {
  const TetMesh m = graded_lattice_mesh(10);
  const Eigen::Vector3d middle = Eigen::Vector3d::Constant(20.0);
  std::vector<double> phi(m.vertices.size());
  for (std::size_t v = 0; v < phi.size(); ++v) {
    const Eigen::Vector3d& x = m.vertices[v];
    phi[v] = (x - middle).norm() - 10.0 + 3.0 * std::sin(1.1 * x.x()) * std::cos(0.9 * x.y()) * std::sin(0.7 * x.z());
  }
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    CAPTURE(seed);
    // Tets with a vertex inside, some of those near the surface (a vertex outside) dropped: ragged
    // holes open to the outside.
    std::vector<char> keep(m.tets.size(), 0);
    for (std::size_t t = 0; t < m.tets.size(); ++t) {
      std::uint64_t h = (seed * 1000003 + t) * 0x9e3779b97f4a7c15ULL;
      h ^= h >> 29;
      bool inside = false, outside = false;
      for (int v : m.tets[t]) {
        inside = inside || phi[std::size_t(v)] < 0;
        outside = outside || phi[std::size_t(v)] >= 0;
      }
      keep[t] = inside && (!outside || (h >> 40) % 100 < 50);
    }
    const std::vector<char> before = keep;
    std::vector<char> reference = keep;
    const auto stats = enforce_boundary_topology(m, phi, keep);
    const auto reference_stats = enforce_boundary_topology(m, phi, reference, nullptr, CleanupSearch::Everywhere);
    CHECK(stats.rounds > 2);
    CHECK(stats.filled_cavity_tets > 0);
    CHECK(keep == reference);
    CHECK(stats.rounds == reference_stats.rounds);
    CHECK(stats.added == reference_stats.added);
    int removed = 0;
    for (std::size_t t = 0; t < keep.size(); ++t) removed += before[t] && !keep[t];
    CHECK(removed == 0);
    TetMesh kept;
    kept.vertices = m.vertices;
    for (std::size_t t = 0; t < m.tets.size(); ++t)
      if (keep[t]) kept.tets.push_back(m.tets[t]);
    CHECK(boundary_violations(kept).total() == 0);
    std::vector<char> again = keep;
    CHECK(fill_thin_cavities(m, phi, again) == 0);
  }
}


TEST_CASE("boundary_cleanup: each rule (i) edge, (i) vertex, (ii), (iii) provoked alone, counted by brute force, then fixed") {
  // Kept sets of the 6^3 coarse lattice (cube side 4 units) that break exactly one rule: the
  // union of the stars of two lattice vertices a and b (a one tet). Where b sits relative to a
  // decides which rule: found by enumerating vertex pairs with the brute-force count above.
  const TetMesh m = lattice_mesh(6);
  auto vertex_at = [&](const Eigen::Vector3d& p) {
    for (std::size_t v = 0; v < m.vertices.size(); ++v)
      if ((m.vertices[v] - p).norm() < 1e-9) return int(v);
    return -1;
  };
  const Eigen::Vector3d middle = Eigen::Vector3d::Constant(12.0);
  const int a = vertex_at(middle);
  REQUIRE(a >= 0);
  std::vector<double> phi(m.vertices.size());
  for (std::size_t v = 0; v < phi.size(); ++v) phi[v] = (m.vertices[v] - middle).norm() - 1.0;
  auto star_of = [&](int v, std::vector<char>& keep) {
    for (std::size_t t = 0; t < m.tets.size(); ++t)
      if (std::find(m.tets[t].begin(), m.tets[t].end(), v) != m.tets[t].end()) keep[t] = 1;
  };
  struct Case {
    const char* rule;
    Eigen::Vector3d offset;  // b - a; zero: a single tet at a instead
  };
  const Case cases[] = {
      {"(i) non-manifold edge: the stars share one edge", {2, 2, -6}},
      {"(i) non-manifold vertex: the stars share one vertex", {0, 0, -8}},
      {"(ii) a lone tet has four boundary nodes", {0, 0, 0}},
      {"(iii) the stars meet along a face-diagonal gap: an interior edge joins two boundary nodes", {0, 4, -4}},
  };
  for (const Case& c : cases) {
    CAPTURE(std::string(c.rule));
    std::vector<char> keep(m.tets.size(), 0);
    if (c.offset.isZero()) {
      for (std::size_t t = 0; t < m.tets.size() && std::count(keep.begin(), keep.end(), 1) == 0; ++t)
        if (std::find(m.tets[t].begin(), m.tets[t].end(), a) != m.tets[t].end()) keep[t] = 1;
    } else {
      const int b = vertex_at(middle + c.offset);
      REQUIRE(b >= 0);
      star_of(a, keep);
      star_of(b, keep);
    }
    const BruteViolations before = brute_violations(m, keep);
    const std::size_t counts[4] = {before.nonmanifold_edges, before.nonmanifold_vertices, before.four_boundary_node_tets,
                                   before.interior_boundary_edges};
    const std::size_t rule = std::size_t(&c - cases);
    for (std::size_t r = 0; r < 4; ++r) {
      CAPTURE(r);
      if (r == rule) CHECK(counts[r] >= 1);
      else CHECK(counts[r] == 0);
    }
    // The library's own count of the same kept set agrees with the brute force.
    TetMesh kept_before;
    kept_before.vertices = m.vertices;
    for (std::size_t t = 0; t < m.tets.size(); ++t)
      if (keep[t]) kept_before.tets.push_back(m.tets[t]);
    const BoundaryViolations library = boundary_violations(kept_before);
    CHECK(library.nonmanifold_edges == before.nonmanifold_edges);
    CHECK(library.nonmanifold_vertices == before.nonmanifold_vertices);
    CHECK(library.four_boundary_node_tets == before.four_boundary_node_tets);
    CHECK(library.interior_boundary_edges == before.interior_boundary_edges);

    const std::vector<char> original = keep;
    const auto stats = enforce_boundary_topology(m, phi, keep);
    const BruteViolations after = brute_violations(m, keep);
    CHECK(after.nonmanifold_edges == 0);
    CHECK(after.nonmanifold_vertices == 0);
    CHECK(after.four_boundary_node_tets == 0);
    CHECK(after.interior_boundary_edges == 0);
    CHECK(keep != original);  // the mesh changed
    CHECK(stats.added > 0);
    for (std::size_t t = 0; t < keep.size(); ++t)
      if (original[t]) CHECK(keep[t] == 1);  // only additions
    const std::size_t fixed[4] = {stats.fixed_nonmanifold_edges, stats.fixed_nonmanifold_vertices,
                                  stats.fixed_four_boundary_node_tets, stats.fixed_interior_boundary_edges};
    CHECK(fixed[rule] >= counts[rule]);  // the rule that was broken did the first fix
  }
}

TEST_CASE("boundary_cleanup: an interior edge whose tets hold only its two boundary nodes is counted (rule iii)") {
  // The whole lattice with two tets removed: T_u at vertex u and T_v at its neighbour v, chosen
  // so that neither touches the other's vertex or any common neighbour of u and v. The cavities
  // make u and v boundary nodes; the edge u-v stays interior, and every tet around it has only
  // u and v on the boundary: a violation that only a search of such tets finds.
  const TetMesh m = lattice_mesh(6);
  std::vector<std::set<int>> neighbours(m.vertices.size());
  for (const auto& t : m.tets)
    for (const auto& e : kTetEdges) {
      neighbours[std::size_t(t[e[0]])].insert(t[e[1]]);
      neighbours[std::size_t(t[e[1]])].insert(t[e[0]]);
    }
  int u = -1;
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if ((m.vertices[v] - Eigen::Vector3d::Constant(12.0)).norm() < 1e-9) u = int(v);
  REQUIRE(u >= 0);
  const int v = *neighbours[std::size_t(u)].rbegin();
  // A tet at `at` whose other vertices are not neighbours of `other` (so none is a common
  // neighbour of u and v, i.e. a vertex of the tets around u-v).
  auto far_tet = [&](int at, int other, const std::set<int>& avoid) {
    for (std::size_t t = 0; t < m.tets.size(); ++t) {
      const auto& tet = m.tets[t];
      if (std::find(tet.begin(), tet.end(), at) == tet.end()) continue;
      bool ok = true;
      for (int x : tet) ok = ok && x != other && !avoid.count(x) && (x == at || !neighbours[std::size_t(other)].count(x));
      if (ok) return int(t);
    }
    return -1;
  };
  const int tu = far_tet(u, v, {});
  REQUIRE(tu >= 0);
  const std::set<int> used(m.tets[std::size_t(tu)].begin(), m.tets[std::size_t(tu)].end());
  const int tv = far_tet(v, u, used);
  REQUIRE(tv >= 0);
  std::vector<char> keep(m.tets.size(), 1);
  keep[std::size_t(tu)] = keep[std::size_t(tv)] = 0;
  const BruteViolations brute = brute_violations(m, keep);
  CHECK(brute.interior_boundary_edges >= 1);
  TetMesh kept;
  kept.vertices = m.vertices;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    if (keep[t]) kept.tets.push_back(m.tets[t]);
  const BoundaryViolations library = boundary_violations(kept);
  CHECK(library.interior_boundary_edges == brute.interior_boundary_edges);
  CHECK(library.four_boundary_node_tets == brute.four_boundary_node_tets);
  CHECK(library.nonmanifold_edges == brute.nonmanifold_edges);
  CHECK(library.nonmanifold_vertices == brute.nonmanifold_vertices);
  // The edge u-v itself is one of them, and no tet around it has a third boundary node.
  std::set<int> boundary;
  for (const auto& f : boundary_faces(kept)) boundary.insert(f.begin(), f.end());
  CHECK(boundary.count(u) == 1);
  CHECK(boundary.count(v) == 1);
  for (const auto& t : kept.tets)
    if (std::find(t.begin(), t.end(), u) != t.end() && std::find(t.begin(), t.end(), v) != t.end()) {
      int count = 0;
      for (int x : t) count += int(boundary.count(x));
      CHECK(count == 2);
    }
}
