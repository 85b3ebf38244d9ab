#include "lib/core/spatial_order.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "tests/support/compress_test_meshes.h"

using isotet::SpatialOrder;
using isotet::TetMesh;

namespace {

// Bit k of axis a goes to bit 3k + a, one bit at a time (the definition, not the shifts and masks).
std::uint64_t interleave_by_bits(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  std::uint64_t code = 0;
  const std::uint32_t axes[3] = {x, y, z};
  for (int k = 0; k < 21; ++k)
    for (int a = 0; a < 3; ++a) code |= std::uint64_t((axes[a] >> k) & 1u) << (3 * k + a);
  return code;
}

// The same mesh under a random numbering of its vertices and tets (corners keep their local order).
TetMesh shuffled(const TetMesh& mesh, unsigned seed) {
  std::mt19937 random(seed);
  std::vector<int> vertex_to(mesh.vertices.size()), tet_from(mesh.tets.size());
  std::iota(vertex_to.begin(), vertex_to.end(), 0);
  std::iota(tet_from.begin(), tet_from.end(), 0);
  std::shuffle(vertex_to.begin(), vertex_to.end(), random);
  std::shuffle(tet_from.begin(), tet_from.end(), random);
  TetMesh out;
  out.vertices.resize(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) out.vertices[std::size_t(vertex_to[v])] = mesh.vertices[v];
  for (int t : tet_from) {
    std::array<int, 4> tet = mesh.tets[std::size_t(t)];
    for (int& c : tet) c = vertex_to[std::size_t(c)];
    out.tets.push_back(tet);
    out.tet_labels.push_back(t % 7);
  }
  return out;
}

// Mean over tets of (largest − smallest corner index): how far apart in memory a tet's corners are.
double mean_index_spread(const TetMesh& mesh) {
  double sum = 0.0;
  for (const auto& t : mesh.tets) sum += *std::max_element(t.begin(), t.end()) - *std::min_element(t.begin(), t.end());
  return sum / double(mesh.tets.size());
}

}  // namespace

TEST_CASE("spatial_order: morton_code puts bit k of x, y, z at bits 3k, 3k+1, 3k+2") {
  CHECK(isotet::morton_code(1, 0, 0) == 1);
  CHECK(isotet::morton_code(0, 1, 0) == 2);
  CHECK(isotet::morton_code(0, 0, 1) == 4);
  CHECK(isotet::morton_code(0, 0, 1u << 20) == std::uint64_t(1) << 62);
  std::mt19937 random(7);
  for (int i = 0; i < 1000; ++i) {
    const std::uint32_t x = random() & 0x1fffff, y = random() & 0x1fffff, z = random() & 0x1fffff;
    REQUIRE(isotet::morton_code(x, y, z) == interleave_by_bits(x, y, z));
  }
}

TEST_CASE("spatial_order: the corners of a cube come in Z order, whatever their numbering") {
  TetMesh m;
  const int order_given[8] = {5, 2, 7, 0, 3, 6, 1, 4};  // cube corner i = x + 2y + 4z, numbered out of order
  for (int i : order_given) m.vertices.push_back(Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  const SpatialOrder order = isotet::spatial_order(m);
  REQUIRE(order.old_vertex.size() == 8);
  for (int i = 0; i < 8; ++i) {
    CHECK(order_given[order.old_vertex[std::size_t(i)]] == i);
    CHECK(order.new_vertex[std::size_t(order.old_vertex[std::size_t(i)])] == i);
  }
}

TEST_CASE("spatial_order: the renumbered mesh is the same mesh, oriented the same, labels following") {
  const TetMesh block = shuffled(isotet::test::bcc_block(Eigen::Vector3d(-1, -1, -1), 6, 1.0 / 3.0), 1);
  const SpatialOrder order = isotet::spatial_order(block);
  const TetMesh m = isotet::reordered(block, order);
  REQUIRE(m.tets.size() == block.tets.size());
  REQUIRE(m.vertices.size() == block.vertices.size());
  std::vector<int> seen(block.tets.size(), 0);
  for (int t : order.old_tet) ++seen[std::size_t(t)];
  CHECK(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
  for (std::size_t j = 0; j < m.tets.size(); ++j) {
    const auto& old = block.tets[std::size_t(order.old_tet[j])];
    for (int c = 0; c < 4; ++c)  // the same corner positions in the same local order
      REQUIRE(m.vertices[std::size_t(m.tets[j][std::size_t(c)])] == block.vertices[std::size_t(old[std::size_t(c)])]);
    CHECK(m.tet_labels[j] == block.tet_labels[std::size_t(order.old_tet[j])]);
    if (j > 0) {  // tets in the order of their sorted corners
      std::array<int, 4> a = m.tets[j - 1], b = m.tets[j];
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      CHECK(a < b);
    }
  }
}

TEST_CASE("spatial_order: any numbering of a mesh maps to the same order, and corners end up near each other") {
  const TetMesh block = isotet::test::bcc_block(Eigen::Vector3d(-1, -1, -1), 10, 0.2);
  const TetMesh a = shuffled(block, 2), b = shuffled(block, 3);
  const TetMesh ra = isotet::reordered(a, isotet::spatial_order(a)), rb = isotet::reordered(b, isotet::spatial_order(b));
  CHECK(ra.vertices == rb.vertices);
  CHECK(ra.tets == rb.tets);
  // A random numbering spreads a tet's corners over about half the index range; Z order keeps them close.
  const double random_spread = mean_index_spread(a), ordered_spread = mean_index_spread(ra);
  INFO("mean corner index spread: random " << random_spread << ", spatial order " << ordered_spread);
  CHECK(random_spread > 0.4 * double(a.vertices.size()));
  CHECK(ordered_spread < 0.2 * random_spread);  // 0.13 here
}
