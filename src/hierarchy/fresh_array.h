// Large arrays filled right after their allocation (the fine levels of a hierarchy, stencil
// rows, stream layouts). Their first touch costs a page fault per 4 KiB page, which on virtual
// machines can cost more than filling them; where the kernel offers transparent huge pages on
// request (Linux "madvise" mode), asking for them takes one fault per 2 MiB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace srwave::detail {

// Reserves room for n elements of an empty or about to be refilled vector and asks for huge
// pages on the whole 2 MiB pages inside it. Contents and size are unchanged.
template <class T>
void reserve_fresh(std::vector<T>& v, size_t n) {
  v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t{1} << 21;
  if (v.capacity() * sizeof(T) < 2 * kHuge) return;
  const auto begin = (reinterpret_cast<uintptr_t>(v.data()) + kHuge - 1) & ~(kHuge - 1);
  const auto end = reinterpret_cast<uintptr_t>(v.data() + v.capacity()) & ~(kHuge - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#endif
}

// Room for n elements for a vector about to be refilled whole: kept as it is when it has the
// room, else emptied first (no copy of contents about to be overwritten) and reserved fresh.
template <class T>
void renew_fresh(std::vector<T>& v, size_t n) {
  if (v.capacity() >= n) return;
  std::vector<T>().swap(v);
  reserve_fresh(v, n);
}

// A vector of n copies of `value` in fresh memory.
template <class T>
void assign_fresh(std::vector<T>& v, size_t n, const T& value) {
  renew_fresh(v, n);
  v.assign(n, value);
}

}  // namespace srwave::detail
