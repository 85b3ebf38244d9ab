// Large arrays on transparent huge pages: the big per-sample and per-triangle arrays ask Linux for
// 2 MiB pages, since first touches of 4 KiB pages are slow on some virtual machines
// (docs/decisions.md#core-huge-pages).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>
#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace isotet {

/// Empties `v` and reserves room for n elements, hinting huge pages for that block (a hint:
/// failure, or a system without them, is harmless). Fill it with assign/resize afterwards.
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  v.clear();
  v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t(1) << 21;
  const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(v.data()), end = begin + n * sizeof(T);
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1), last = end & ~(kHuge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#endif
}

/// `v` = n copies of `value`, on huge pages.
template <class T>
void fill_huge(std::vector<T>& v, std::size_t n, T value) {
  reserve_huge(v, n);
  v.assign(n, value);
}

}  // namespace isotet
