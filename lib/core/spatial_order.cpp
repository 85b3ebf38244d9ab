#include "lib/core/spatial_order.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace isotet {

namespace {

// Spreads the low 21 bits of v so that bit k lands on bit 3k.
std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

std::uint64_t morton_code(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  return spread_bits(x) | spread_bits(y) << 1 | spread_bits(z) << 2;
}

SpatialOrder spatial_order(const TetMesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  SpatialOrder order;
  order.old_vertex.resize(n);
  std::iota(order.old_vertex.begin(), order.old_vertex.end(), 0);
  if (n > 0) {
    Eigen::Vector3d lo = mesh.vertices[0], hi = lo;
    for (const Eigen::Vector3d& v : mesh.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    const double extent = (hi - lo).maxCoeff();
    const double cells = double((1u << 21) - 1);
    const double scale = extent > 0.0 ? cells / extent : 0.0;
    std::vector<std::uint64_t> code(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d q = ((mesh.vertices[i] - lo) * scale).cwiseMax(0.0).cwiseMin(cells);
      code[i] = morton_code(std::uint32_t(q.x()), std::uint32_t(q.y()), std::uint32_t(q.z()));
    }
    std::sort(order.old_vertex.begin(), order.old_vertex.end(),
              [&](int a, int b) { return code[std::size_t(a)] != code[std::size_t(b)] ? code[std::size_t(a)] < code[std::size_t(b)] : a < b; });
  }
  order.new_vertex.resize(n);
  for (std::size_t i = 0; i < n; ++i) order.new_vertex[std::size_t(order.old_vertex[i])] = int(i);

  std::vector<std::array<int, 4>> keys(mesh.tets.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    for (int c = 0; c < 4; ++c) keys[t][std::size_t(c)] = order.new_vertex[std::size_t(mesh.tets[t][std::size_t(c)])];
    std::sort(keys[t].begin(), keys[t].end());
  }
  order.old_tet.resize(mesh.tets.size());
  std::iota(order.old_tet.begin(), order.old_tet.end(), 0);
  std::sort(order.old_tet.begin(), order.old_tet.end(), [&](int a, int b) {
    return keys[std::size_t(a)] != keys[std::size_t(b)] ? keys[std::size_t(a)] < keys[std::size_t(b)] : a < b;
  });
  return order;
}

TetMesh reordered(const TetMesh& mesh, const SpatialOrder& order) {
  TetMesh out;
  out.vertices.resize(mesh.vertices.size());
  for (std::size_t i = 0; i < out.vertices.size(); ++i) out.vertices[i] = mesh.vertices[std::size_t(order.old_vertex[i])];
  out.tets.resize(mesh.tets.size());
  for (std::size_t j = 0; j < out.tets.size(); ++j) {
    const std::array<int, 4>& old = mesh.tets[std::size_t(order.old_tet[j])];
    for (int c = 0; c < 4; ++c) out.tets[j][std::size_t(c)] = order.new_vertex[std::size_t(old[std::size_t(c)])];
  }
  if (!mesh.tet_labels.empty()) {
    out.tet_labels.resize(mesh.tet_labels.size());
    for (std::size_t j = 0; j < out.tets.size(); ++j) out.tet_labels[j] = mesh.tet_labels[std::size_t(order.old_tet[j])];
  }
  if (!mesh.vertex_labels.empty()) {
    out.vertex_labels.resize(mesh.vertex_labels.size());
    for (std::size_t i = 0; i < out.vertices.size(); ++i)
      out.vertex_labels[i] = mesh.vertex_labels[std::size_t(order.old_vertex[i])];
  }
  return out;
}

}  // namespace isotet
