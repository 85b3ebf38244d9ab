#include "lib/candidate/bcc_lattice.h"

#include <cassert>
#include <utility>

namespace isotet::bcc {

PointKey midpoint(PointKey a, PointKey b) {
  const auto p = unpack(a), q = unpack(b);
  assert(((p[0] + q[0]) | (p[1] + q[1]) | (p[2] + q[2])) % 2 == 0 && "midpoint off the integer lattice");
  return pack((p[0] + q[0]) / 2, (p[1] + q[1]) / 2, (p[2] + q[2]) / 2);
}

std::int64_t squared_distance(PointKey a, PointKey b) {
  const auto p = unpack(a), q = unpack(b);
  std::int64_t sum = 0;
  for (int i = 0; i < 3; ++i) sum += (p[i] - q[i]) * (p[i] - q[i]);
  return sum;
}

std::int64_t orientation(PointKey a, PointKey b, PointKey c, PointKey d) {
  const auto pa = unpack(a), pb = unpack(b), pc = unpack(c), pd = unpack(d);
  std::int64_t u[3], v[3], w[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = pb[i] - pa[i];
    v[i] = pc[i] - pa[i];
    w[i] = pd[i] - pa[i];
  }
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

namespace {

// Positive orientation by swapping the last two vertices (keeps the axis-edge pairing).
LatticeTet oriented(PointKey a, PointKey b, PointKey c, PointKey d, int level) {
  if (orientation(a, b, c, d) < 0) std::swap(c, d);
  assert(orientation(a, b, c, d) > 0 && "degenerate lattice tet");
  return LatticeTet{{a, b, c, d}, level};
}

}  // namespace

double coarse_tet_count(const BccLattice& lattice) {
  const double nx = lattice.cells[0], ny = lattice.cells[1], nz = lattice.cells[2];
  // 4 tets per interior face; interior faces perpendicular to x: (nx-1)*ny*nz, etc.
  return 4.0 * ((nx - 1) * ny * nz + nx * (ny - 1) * nz + nx * ny * (nz - 1));
}

std::vector<LatticeTet> coarse_tets(const BccLattice& lattice, const std::function<bool(const LatticeTet&)>& keep) {
  const std::int64_t step = lattice.coarse_step(), half = step / 2;
  const int nz = lattice.cells[2];
  std::vector<std::vector<LatticeTet>> slabs(std::size_t(std::max(nz, 0)));
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < nz; ++k) {
    std::vector<LatticeTet>& out = slabs[std::size_t(k)];
    for (int j = 0; j < lattice.cells[1]; ++j)
      for (int i = 0; i < lattice.cells[0]; ++i) {
        const std::array<std::int64_t, 3> cube{i, j, k};
        const PointKey centre = pack(i * step + half, j * step + half, k * step + half);
        for (int axis = 0; axis < 3; ++axis) {
          if (cube[axis] == 0) continue;  // the face below has no cube on its other side
          std::array<std::int64_t, 3> other = cube;
          --other[axis];
          const PointKey centre_below = pack(other[0] * step + half, other[1] * step + half, other[2] * step + half);
          const int b = (axis + 1) % 3, c = (axis + 2) % 3;
          // Corner (s, t) of the face, s along axis b, t along axis c.
          auto corner = [&](int s, int t) {
            std::array<std::int64_t, 3> p{};
            p[axis] = cube[axis] * step;
            p[b] = (cube[b] + s) * step;
            p[c] = (cube[c] + t) * step;
            return pack(p[0], p[1], p[2]);
          };
          const std::pair<PointKey, PointKey> edges[4] = {{corner(0, 0), corner(1, 0)},
                                                          {corner(0, 1), corner(1, 1)},
                                                          {corner(0, 0), corner(0, 1)},
                                                          {corner(1, 0), corner(1, 1)}};
          for (const auto& [p, q] : edges) {
            const LatticeTet tet = oriented(p, q, centre_below, centre, 0);
            if (keep(tet)) out.push_back(tet);
          }
        }
      }
  }
  std::size_t total = 0;
  for (const auto& slab : slabs) total += slab.size();
  std::vector<LatticeTet> tets;
  tets.reserve(total);
  for (const auto& slab : slabs) tets.insert(tets.end(), slab.begin(), slab.end());
  return tets;
}

std::array<LatticeTet, 8> red_children(const LatticeTet& t) {
  const auto& v = t.v;
  const PointKey m01 = midpoint(v[0], v[1]), m02 = midpoint(v[0], v[2]), m03 = midpoint(v[0], v[3]);
  const PointKey m12 = midpoint(v[1], v[2]), m13 = midpoint(v[1], v[3]), m23 = midpoint(v[2], v[3]);
  const int level = t.level + 1;
  // Corner tets keep the pairing: the edge along an axis edge of the parent comes first, the
  // edge parallel to the other axis edge second.
  // The octahedron {m01, m23 | m02, m12, m13, m03} is cut along m01–m23 (both midpoints of axis
  // edges); the ring m02 → m12 → m13 → m03 alternates steps parallel to the two axis edges.
  return {oriented(v[0], m01, m02, m03, level), oriented(v[1], m01, m12, m13, level),
          oriented(v[2], m23, m02, m12, level), oriented(v[3], m23, m03, m13, level),
          oriented(m01, m23, m02, m12, level),  oriented(m01, m23, m12, m13, level),
          oriented(m01, m23, m13, m03, level),  oriented(m01, m23, m03, m02, level)};
}

}  // namespace isotet::bcc
