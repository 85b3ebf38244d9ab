#include "lib/numerics/marching_cubes.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "lib/core/error.h"

namespace isotet {

TriMesh iso_surface(const Volume& volume, const IsoSurfaceOptions& options) {
  volume.validate("iso-surface volume");
  if (options.stride < 1) throw InputError("iso-surface: stride must be at least 1");
  if (!(options.clamp >= 0.0 && options.clamp < 0.5)) throw InputError("iso-surface: clamp must be in [0, 0.5)");
  if (!std::isfinite(options.iso)) throw InputError("iso-surface: the iso value must be finite");
  const int s = options.stride;
  std::array<int, 3> n{};
  for (int a = 0; a < 3; ++a) {
    n[a] = (volume.grid.size[a] - 1) / s + 1;
    if (n[a] < 2) throw InputError("iso-surface: the grid needs at least 2 samples along each axis");
  }
  auto value = [&](int i, int j, int k) { return volume.at(i * s, j * s, k * s); };

  TriMesh out;
  // Surface vertex of each grid edge met so far, keyed by the edge's lower corner and its
  // direction (hi ^ lo, 1..7): the corners of a cell layer k lie in point layers k and k + 1, so
  // two layers of n₀·n₁·8 slots, rolled forward with k, hold every edge a cell can share.
  const std::size_t layer_slots = std::size_t(n[0]) * std::size_t(n[1]) * 8;
  std::vector<int> edge_vertex[2] = {std::vector<int>(layer_slots, -1), std::vector<int>(layer_slots, -1)};
  // Kuhn split: for each permutation of the axes, the path 0 → e_p0 → e_p0+e_p1 → (1,1,1).
  static constexpr int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  const double iso = options.iso;
  const double clamp = options.clamp;

  for (int k = 0; k + 1 < n[2]; ++k) {
    if (k > 0) {
      std::swap(edge_vertex[0], edge_vertex[1]);
      std::fill(edge_vertex[1].begin(), edge_vertex[1].end(), -1);
    }
    for (int j = 0; j + 1 < n[1]; ++j)
      for (int i = 0; i + 1 < n[0]; ++i) {
        double f[8];
        bool any_in = false, any_out = false;
        for (int b = 0; b < 8; ++b) {
          f[b] = value(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
          (f[b] < iso ? any_in : any_out) = true;
        }
        if (!any_in || !any_out) continue;
        auto corner_world = [&](int b) {
          return volume.grid.world(Eigen::Vector3d((i + (b & 1)) * s, (j + ((b >> 1) & 1)) * s, (k + ((b >> 2) & 1)) * s));
        };
        // Vertex on the edge between corners a (inside) and b (outside).
        auto edge_point = [&](int a, int b) {
          const int lo = std::min(a, b), hi = std::max(a, b);  // lo's bits are a subset of hi's
          const std::size_t slot =
              (std::size_t(i + (lo & 1)) + std::size_t(n[0]) * std::size_t(j + ((lo >> 1) & 1))) * 8 + std::size_t(hi ^ lo);
          int& vertex = edge_vertex[(lo >> 2) & 1][slot];
          if (vertex < 0) {
            vertex = int(out.vertices.size());
            double t = (iso - f[a]) / (f[b] - f[a]);
            t = std::clamp(t, clamp, 1.0 - clamp);
            const Eigen::Vector3d pa = corner_world(a), pb = corner_world(b);
            out.vertices.push_back(pa + t * (pb - pa));
          }
          return vertex;
        };
        for (const auto& p : kPerm) {
          const int c[4] = {0, 1 << p[0], (1 << p[0]) | (1 << p[1]), 7};
          int in[4], out_v[4], nin = 0, nout = 0;
          for (int v : c) (f[v] < iso ? in[nin++] : out_v[nout++]) = v;
          if (nin == 0 || nout == 0) continue;
          Eigen::Vector3d cin = Eigen::Vector3d::Zero(), cout = Eigen::Vector3d::Zero();
          for (int q = 0; q < nin; ++q) cin += corner_world(in[q]);
          for (int q = 0; q < nout; ++q) cout += corner_world(out_v[q]);
          const Eigen::Vector3d dir = cout / nout - cin / nin;
          auto emit = [&](int a, int b, int c2) {
            const Eigen::Vector3d normal =
                (out.vertices[b] - out.vertices[a]).cross(out.vertices[c2] - out.vertices[a]);
            if (normal.dot(dir) < 0) std::swap(b, c2);
            out.triangles.push_back({a, b, c2});
          };
          if (nin == 1) {
            emit(edge_point(in[0], out_v[0]), edge_point(in[0], out_v[1]), edge_point(in[0], out_v[2]));
          } else if (nin == 3) {
            emit(edge_point(in[0], out_v[0]), edge_point(in[1], out_v[0]), edge_point(in[2], out_v[0]));
          } else {
            const int ac = edge_point(in[0], out_v[0]), ad = edge_point(in[0], out_v[1]);
            const int bd = edge_point(in[1], out_v[1]), bc = edge_point(in[1], out_v[0]);
            emit(ac, ad, bd);
            emit(ac, bd, bc);
          }
        }
      }
  }
  return out;
}

}  // namespace isotet
