// Counting sort by a small integer key (a vertex index): groups the uses of each vertex or edge
// in O(n + keys) instead of an O(n log n) comparison sort of the whole list (surface_topology and
// feature_curves_of_surface on an 871K-triangle scan: 2.6M half-edges).
#pragma once
#include <cstddef>
#include <vector>

namespace isotet {

/// items = item_of(i) for i in [0, n), grouped by key_of(i) ∈ [0, keys): bucket k is
/// items[start[k], start[k+1]), in increasing i within a bucket (stable). Cost O(n + keys), two
/// passes over i; start has keys + 1 entries.
template <class Item, class Key, class Make>
void bucket_sort(std::size_t n, std::size_t keys, Key key_of, Make item_of, std::vector<std::size_t>& start,
                 std::vector<Item>& items) {
  start.assign(keys + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++start[key_of(i) + 1];
  for (std::size_t k = 0; k < keys; ++k) start[k + 1] += start[k];
  std::vector<std::size_t> next(start.begin(), start.end() - 1);
  items.resize(n);
  for (std::size_t i = 0; i < n; ++i) items[next[key_of(i)]++] = item_of(i);
}

}  // namespace isotet
