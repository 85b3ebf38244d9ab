// The body-centred cubic (BCC) lattice of Molino et al. 2003 on exact integer coordinates:
// the coarse lattice over a box, and red refinement of a lattice tet into 8 half-size lattice tets.
//
// Coordinates are integers in units of the finest half-spacing, unit = h / 2^(levels+1), so a
// coarse cube has side 2^(levels+1) units, its centre sits at +2^levels on every axis, and every
// edge midpoint met down to `levels` red refinements is again an integer point. A point is packed
// into one 64-bit key (21 bits per axis), which makes hashing and sorting exact and deterministic.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

namespace isotet::bcc {

/// Bits per axis of a packed point key: coordinates lie in [0, 2^21).
constexpr int kCoordBits = 21;
constexpr std::int64_t kCoordLimit = std::int64_t(1) << kCoordBits;

/// A lattice point packed as x | y << 21 | z << 42 (so keys sort by z, then y, then x).
using PointKey = std::uint64_t;

inline PointKey pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  return PointKey(x) | (PointKey(y) << kCoordBits) | (PointKey(z) << (2 * kCoordBits));
}
inline std::array<std::int64_t, 3> unpack(PointKey key) {
  constexpr PointKey mask = (PointKey(1) << kCoordBits) - 1;
  return {std::int64_t(key & mask), std::int64_t((key >> kCoordBits) & mask),
          std::int64_t((key >> (2 * kCoordBits)) & mask)};
}
/// Midpoint of two points whose coordinate sums are even (asserted).
PointKey midpoint(PointKey a, PointKey b);
/// Squared distance in lattice units (exact).
std::int64_t squared_distance(PointKey a, PointKey b);
/// det[b−a, c−a, d−a] in lattice units (exact; coordinates < 2^21 keep it inside int64).
std::int64_t orientation(PointKey a, PointKey b, PointKey c, PointKey d);

/// A lattice tet: v[0]–v[1] and v[2]–v[3] are its two axis-aligned edges (one from each
/// sub-lattice), and the tet is positively oriented. `level` 0 is the coarse lattice.
struct LatticeTet {
  std::array<PointKey, 4> v;
  int level = 0;
};

/// Where the lattice sits: world = origin + unit * (x, y, z).
struct BccLattice {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< world position of lattice point (0,0,0)
  double unit = 1.0;              ///< world length of one integer step: spacing / 2^(levels+1)
  int levels = 0;                 ///< red refinement levels the coordinates can hold
  std::array<int, 3> cells{0, 0, 0};  ///< coarse cubes along x, y, z

  /// Coarse cube side in integer units, 2^(levels+1).
  std::int64_t coarse_step() const { return std::int64_t(1) << (levels + 1); }
  /// Coarse spacing h in world units.
  double spacing() const { return unit * double(coarse_step()); }
  Eigen::Vector3d world(PointKey key) const {
    const auto p = unpack(key);
    return origin + unit * Eigen::Vector3d(double(p[0]), double(p[1]), double(p[2]));
  }
};

/// Number of tets of the full coarse lattice (12 per cube, less the half-octahedra on the
/// box faces): a bound used to refuse lattices that would not fit in memory.
double coarse_tet_count(const BccLattice& lattice);

/// The coarse BCC tets of the lattice box for which `keep` returns true, in a deterministic
/// order (slab by slab along z, then y, x, face axis, face edge). Each tet is the octahedron
/// piece spanned by one edge of an interior cube face and the two cube centres beside that face.
/// `keep` is called concurrently from several threads.
std::vector<LatticeTet> coarse_tets(const BccLattice& lattice, const std::function<bool(const LatticeTet&)>& keep);

/// Red refinement: the 4 corner tets and the 4 tets around the octahedron's diagonal joining the
/// midpoints of the two axis-aligned edges, so that the children are BCC tets of the next level.
std::array<LatticeTet, 8> red_children(const LatticeTet& tet);

}  // namespace isotet::bcc
