#include "lib/candidate/bcc_lattice.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <map>

#include "lib/core/tet_mesh.h"

using namespace isotet::bcc;

namespace {

BccLattice small_lattice(int n, int levels) {
  BccLattice lattice;
  lattice.levels = levels;
  lattice.cells = {n, n, n};
  lattice.unit = 1.0;
  return lattice;
}

bool axis_aligned(PointKey a, PointKey b) {
  const auto p = unpack(a), q = unpack(b);
  int differing = 0;
  for (int i = 0; i < 3; ++i) differing += p[i] != q[i];
  return differing == 1;
}

// The tet has the BCC shape of spacing h (in lattice units): axis edges v0v1, v2v3 of length h,
// four edges of length (√3/2) h, 6·volume = h³/2.
void check_bcc_shape(const LatticeTet& t, std::int64_t h) {
  CHECK(axis_aligned(t.v[0], t.v[1]));
  CHECK(axis_aligned(t.v[2], t.v[3]));
  CHECK(squared_distance(t.v[0], t.v[1]) == h * h);
  CHECK(squared_distance(t.v[2], t.v[3]) == h * h);
  for (int a : {0, 1})
    for (int b : {2, 3}) CHECK(4 * squared_distance(t.v[a], t.v[b]) == 3 * h * h);
  CHECK(2 * orientation(t.v[0], t.v[1], t.v[2], t.v[3]) == h * h * h);
}

}  // namespace

TEST_CASE("bcc_lattice: keys pack, unpack and take exact midpoints") {
  const PointKey a = pack(4, 8, 2000000), b = pack(10, 0, 12);
  CHECK(unpack(a) == std::array<std::int64_t, 3>{4, 8, 2000000});
  CHECK(unpack(midpoint(a, b)) == std::array<std::int64_t, 3>{7, 4, 1000006});
  CHECK(squared_distance(a, b) == 36 + 64 + std::int64_t(1999988) * 1999988);
  CHECK(pack(0, 0, 1) > pack(5, 5, 0));  // keys sort by z first
}

TEST_CASE("bcc_lattice: the coarse lattice has 12 BCC tets per interior cube and is conforming") {
  const BccLattice lattice = small_lattice(3, 1);
  const auto tets = coarse_tets(lattice, [](const LatticeTet&) { return true; });
  CHECK(coarse_tet_count(lattice) == 216.0);  // 4 tets x 3 axes x 2*3*3 interior faces
  REQUIRE(tets.size() == 216);
  std::map<std::array<PointKey, 3>, int> faces;
  for (const auto& t : tets) {
    CHECK(t.level == 0);
    check_bcc_shape(t, lattice.coarse_step());
    for (const auto& f : isotet::kTetFaces) {
      std::array<PointKey, 3> key{t.v[f[0]], t.v[f[1]], t.v[f[2]]};
      std::sort(key.begin(), key.end());
      ++faces[key];
    }
  }
  int over = 0;
  for (const auto& [key, count] : faces) over += count > 2;
  CHECK(over == 0);
  // The centre cube's 6 faces are interior, 4 tets each; each cube is 12 tets' worth of volume.
  const auto kept = coarse_tets(lattice, [&](const LatticeTet& t) { return t.v[3] == pack(6, 6, 6) || t.v[2] == pack(6, 6, 6); });
  CHECK(kept.size() == 24);
}

TEST_CASE("bcc_lattice: red children are eight BCC tets of half the spacing filling the parent") {
  const BccLattice lattice = small_lattice(2, 2);
  const auto tets = coarse_tets(lattice, [](const LatticeTet&) { return true; });
  REQUIRE(!tets.empty());
  for (const LatticeTet& parent : {tets.front(), tets.back()}) {
    const auto children = red_children(parent);
    std::int64_t volume = 0;
    for (const LatticeTet& child : children) {
      CHECK(child.level == 1);
      check_bcc_shape(child, lattice.coarse_step() / 2);
      volume += orientation(child.v[0], child.v[1], child.v[2], child.v[3]);
      for (int k = 0; k < 4; ++k) {
        // Every child vertex is a parent vertex or an edge midpoint.
        bool found = false;
        for (int a = 0; a < 4; ++a)
          for (int b = a; b < 4; ++b) found = found || child.v[k] == midpoint(parent.v[a], parent.v[b]);
        CHECK(found);
      }
    }
    CHECK(volume == orientation(parent.v[0], parent.v[1], parent.v[2], parent.v[3]));
    // Grandchildren stay BCC.
    for (const LatticeTet& grandchild : red_children(children[5])) check_bcc_shape(grandchild, lattice.coarse_step() / 4);
  }
}
