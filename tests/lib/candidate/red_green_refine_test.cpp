#include "lib/candidate/red_green_refine.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <set>

#include "lib/core/tet_mesh.h"

using namespace isotet;
using bcc::LatticeTet;
using bcc::PointKey;

namespace {

bcc::BccLattice lattice_of(int n, int levels) {
  bcc::BccLattice lattice;
  lattice.levels = levels;
  lattice.cells = {n, n, n};
  return lattice;
}

std::int64_t centroid_distance2(const LatticeTet& t, std::int64_t c) {
  std::int64_t d = 0;
  for (int a = 0; a < 3; ++a) {
    std::int64_t s = 0;
    for (PointKey v : t.v) s += bcc::unpack(v)[a];
    d += (s - 4 * c) * (s - 4 * c);
  }
  return d;
}

// Faces used at most twice, boundary faces the same set as the unrefined lattice's in area terms
// (checked through the total volume), positive orientation.
void check_conforming(const RedGreenMesh& m, std::int64_t expected_six_volume) {
  std::map<std::array<int, 3>, int> faces;
  std::int64_t volume = 0;
  int inverted = 0;
  for (const auto& t : m.tets) {
    const std::int64_t o = bcc::orientation(m.points[t[0]], m.points[t[1]], m.points[t[2]], m.points[t[3]]);
    inverted += o <= 0;
    volume += o;
    for (const auto& f : kTetFaces) {
      std::array<int, 3> key{t[f[0]], t[f[1]], t[f[2]]};
      std::sort(key.begin(), key.end());
      ++faces[key];
    }
  }
  CHECK(inverted == 0);
  CHECK(volume == expected_six_volume);
  int over = 0;
  for (const auto& [key, count] : faces) over += count > 2;
  CHECK(over == 0);
  // No hanging node: no point is the midpoint of an edge.
  std::set<PointKey> points(m.points.begin(), m.points.end());
  int hanging = 0;
  for (const auto& t : m.tets)
    for (const auto& e : kTetEdges) {
      const auto p = bcc::unpack(m.points[t[e[0]]]), q = bcc::unpack(m.points[t[e[1]]]);
      if ((p[0] + q[0]) % 2 == 0 && (p[1] + q[1]) % 2 == 0 && (p[2] + q[2]) % 2 == 0)
        hanging += points.count(bcc::midpoint(m.points[t[e[0]]], m.points[t[e[1]]])) > 0;
    }
  CHECK(hanging == 0);
}

std::int64_t six_volume(const std::vector<LatticeTet>& tets) {
  std::int64_t v = 0;
  for (const auto& t : tets) v += bcc::orientation(t.v[0], t.v[1], t.v[2], t.v[3]);
  return v;
}

}  // namespace

TEST_CASE("red_green_refine: one refined tet gives 8 red, 4 face neighbours x 4 and 14 edge neighbours x 2 greens") {
  const auto lattice = lattice_of(4, 2);
  const auto coarse = bcc::coarse_tets(lattice, [](const LatticeTet&) { return true; });
  const std::int64_t centre = 2 * lattice.coarse_step();
  const LatticeTet target = *std::min_element(coarse.begin(), coarse.end(), [&](const LatticeTet& a, const LatticeTet& b) {
    return centroid_distance2(a, centre) < centroid_distance2(b, centre);
  });
  const auto m = red_green_refine(coarse, 2, [&](const LatticeTet& t) { return t.level == 0 && t.v == target.v; });
  CHECK(m.refined_by_rule == 1);
  CHECK(m.refined_by_closure == 0);
  std::map<int, int> by_pattern;
  for (int g : m.green) ++by_pattern[g];
  CHECK(by_pattern[0] == int(coarse.size()) - 1 - 4 - 14 + 8);
  CHECK(by_pattern[3] == 4 * 4);
  CHECK(by_pattern[1] == 14 * 2);
  CHECK(by_pattern.count(2) == 0);
  check_conforming(m, six_volume(coarse));
}

TEST_CASE("red_green_refine: refining inside a refined tet forces its neighbours: levels differ by at most one") {
  const auto lattice = lattice_of(4, 2);
  const auto coarse = bcc::coarse_tets(lattice, [](const LatticeTet&) { return true; });
  const std::int64_t c = 2 * lattice.coarse_step(), half = lattice.coarse_step() / 2;
  // Level 0: the star of the centre node; level 1: the tets touching the midpoint of one of its
  // axis edges, which reach the star's outer boundary, so the closure must refine tets outside.
  const PointKey centre = bcc::pack(c, c, c), mid = bcc::pack(c + half, c, c);
  auto touches = [](const LatticeTet& t, PointKey p) { return std::count(t.v.begin(), t.v.end(), p) > 0; };
  const auto m = red_green_refine(coarse, 2, [&](const LatticeTet& t) {
    return t.level == 0 ? touches(t, centre) : touches(t, mid);
  });
  CHECK(m.refined_by_rule > 0);
  CHECK(m.refined_by_closure > 0);
  check_conforming(m, six_volume(coarse));
  std::set<int> levels(m.level.begin(), m.level.end());
  CHECK(levels == std::set<int>{0, 1, 2});
  // Tets sharing an edge differ by at most one level.
  std::map<std::pair<int, int>, std::pair<int, int>> edge_levels;  // edge -> (min, max) level
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (const auto& e : kTetEdges) {
      const auto key = std::minmax(m.tets[t][e[0]], m.tets[t][e[1]]);
      auto it = edge_levels.find(key);
      if (it == edge_levels.end())
        edge_levels[key] = {m.level[t], m.level[t]};
      else
        it->second = {std::min(it->second.first, m.level[t]), std::max(it->second.second, m.level[t])};
    }
  int jumps = 0;
  for (const auto& [key, range] : edge_levels) jumps += range.second - range.first > 1;
  CHECK(jumps == 0);
  // Red tets are BCC tets of their level: 6·volume = h_l³/2.
  int misshapen = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    if (m.green[t]) continue;
    const std::int64_t h = lattice.coarse_step() >> m.level[t];
    misshapen += 2 * bcc::orientation(m.points[m.tets[t][0]], m.points[m.tets[t][1]], m.points[m.tets[t][2]],
                                      m.points[m.tets[t][3]]) != h * h * h;
  }
  CHECK(misshapen == 0);
}

TEST_CASE("red_green_refine: two split edges on a face give three greens, the quad cut along its shorter diagonal") {
  const auto lattice = lattice_of(4, 1);
  const auto coarse = bcc::coarse_tets(lattice, [](const LatticeTet&) { return true; });
  const std::int64_t centre = 2 * lattice.coarse_step();
  const LatticeTet target = *std::min_element(coarse.begin(), coarse.end(), [&](const LatticeTet& a, const LatticeTet& b) {
    return centroid_distance2(a, centre) < centroid_distance2(b, centre);
  });
  auto shared = [](const LatticeTet& a, const LatticeTet& b) {
    std::vector<PointKey> common;
    for (PointKey v : a.v)
      if (std::count(b.v.begin(), b.v.end(), v)) common.push_back(v);
    return common;
  };
  // Two tets sharing only an edge with the target, the two edges meeting at a vertex, chosen so
  // that the closure needs no extra refinement: the target then has exactly those two split edges.
  std::vector<const LatticeTet*> edge_neighbours;
  for (const auto& a : coarse)
    if (shared(a, target).size() == 2) edge_neighbours.push_back(&a);
  REQUIRE(edge_neighbours.size() == 14);
  bool found = false;
  for (std::size_t i = 0; i < edge_neighbours.size(); ++i)
    for (std::size_t j = i + 1; j < edge_neighbours.size(); ++j) {
      const auto ea = shared(*edge_neighbours[i], target), eb = shared(*edge_neighbours[j], target);
      if (std::count(eb.begin(), eb.end(), ea[0]) + std::count(eb.begin(), eb.end(), ea[1]) != 1) continue;
      const auto m = red_green_refine(coarse, 1, [&](const LatticeTet& t) {
        return t.v == edge_neighbours[i]->v || t.v == edge_neighbours[j]->v;
      });
      if (m.refined_by_closure != 0) continue;
      found = true;
      CHECK(m.refined_by_rule == 2);
      check_conforming(m, six_volume(coarse));
      std::map<int, int> by_pattern;
      for (int g : m.green) ++by_pattern[g];
      CHECK(by_pattern[2] >= 3);  // at least the target, cut in three
      CHECK(by_pattern[2] % 3 == 0);
      // The target's quad (mab, b, c, mac) is cut along its shorter diagonal, computed here from
      // the lattice points (ties: the diagonal with the smaller endpoint key). Every pair that
      // needs no closure refinement here has a at the face's apex, so the diagonals tie.
      const PointKey a = std::count(eb.begin(), eb.end(), ea[0]) ? ea[0] : ea[1];
      const PointKey b = ea[0] == a ? ea[1] : ea[0], c = eb[0] == a ? eb[1] : eb[0];
      const PointKey mab = bcc::midpoint(a, b), mac = bcc::midpoint(a, c);
      const std::int64_t l1 = bcc::squared_distance(mab, c), l2 = bcc::squared_distance(mac, b);
      const bool expect_mab_c = l1 != l2 ? l1 < l2 : std::min(mab, c) < std::min(mac, b);
      std::set<std::pair<PointKey, PointKey>> edges;
      for (const auto& t : m.tets)
        for (const auto& e : kTetEdges) edges.insert(std::minmax(m.points[std::size_t(t[e[0]])], m.points[std::size_t(t[e[1]])]));
      CHECK(edges.count(std::minmax(mab, c)) == (expect_mab_c ? 1u : 0u));
      CHECK(edges.count(std::minmax(mac, b)) == (expect_mab_c ? 0u : 1u));
    }
  CHECK(found);
}

namespace {

// A rule that refines scattered tets on every level (a hash of the tet's keys), so the closure has
// many patches to close, some of them meeting.
bool scattered(const LatticeTet& t, std::uint64_t seed, int percent) {
  std::uint64_t h = seed;
  for (PointKey v : t.v) h = (h ^ v) * 0x9e3779b97f4a7c15ULL;
  return (h >> 40) % 100 < std::uint64_t(percent);
}

bool same_mesh(const RedGreenMesh& a, const RedGreenMesh& b) {
  return a.points == b.points && a.tets == b.tets && a.level == b.level && a.green == b.green &&
         a.refined_by_rule == b.refined_by_rule && a.refined_by_closure == b.refined_by_closure;
}

}  // namespace

TEST_CASE("red_green_refine: scattered refinement over three levels closes to a conforming mesh with level jumps of one") {
  const auto lattice = lattice_of(5, 3);
  const auto coarse = bcc::coarse_tets(lattice, [](const LatticeTet&) { return true; });
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    CAPTURE(seed);
    const auto m = red_green_refine(coarse, 3, [&](const LatticeTet& t) { return scattered(t, seed, 12); });
    CHECK(m.refined_by_closure > 0);
    CHECK(m.closure_rounds > 2);
    check_conforming(m, six_volume(coarse));
    std::map<std::pair<int, int>, std::pair<int, int>> edge_levels;
    for (std::size_t t = 0; t < m.tets.size(); ++t)
      for (const auto& e : kTetEdges) {
        const auto key = std::minmax(m.tets[t][e[0]], m.tets[t][e[1]]);
        auto [it, fresh] = edge_levels.emplace(key, std::make_pair(m.level[t], m.level[t]));
        if (!fresh) it->second = {std::min(it->second.first, m.level[t]), std::max(it->second.second, m.level[t])};
      }
    int jumps = 0;
    for (const auto& [key, range] : edge_levels) jumps += range.second - range.first > 1;
    CHECK(jumps == 0);
  }
}

TEST_CASE("RedGreenRefinement: refining more later gives the mesh of one refinement with both rules, asking the rule once per tet") {
  const auto lattice = lattice_of(5, 3);
  const auto coarse = bcc::coarse_tets(lattice, [](const LatticeTet&) { return true; });
  auto rule = [](const LatticeTet& t) { return scattered(t, 7, 15); };
  auto more = [](const LatticeTet& t) { return scattered(t, 8, 6); };
  const RedGreenMesh at_once = red_green_refine(coarse, 3, [&](const LatticeTet& t) { return rule(t) || more(t); });

  std::map<std::pair<std::array<PointKey, 4>, int>, int> asked;  // tet -> calls of rule
  auto counted_rule = [&](const LatticeTet& t) {
#pragma omp critical
    ++asked[{t.v, t.level}];
    return rule(t);
  };
  RedGreenRefinement refinement(coarse, 3);
  refinement.refine(counted_rule);
  const RedGreenMesh first = refinement.mesh();
  CHECK(same_mesh(first, red_green_refine(coarse, 3, rule)));
  refinement.refine(counted_rule, more);
  const RedGreenMesh later = refinement.mesh();
  CHECK(later.tets.size() > first.tets.size());
  CHECK(same_mesh(later, at_once));
  int twice = 0;
  for (const auto& [tet, calls] : asked) twice += calls > 1;
  CHECK(twice == 0);
  // A second mesh() with nothing new gives the same mesh.
  CHECK(same_mesh(refinement.mesh(), at_once));
}
