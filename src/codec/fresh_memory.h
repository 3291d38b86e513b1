// Large arrays the encoder fills right after allocating them. On Linux, transparent huge pages
// (when the kernel grants them on request, "madvise" mode) take one page fault per 2 MiB
// instead of one per 4 KiB; on a virtual machine a fault costs more than filling its page.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace srwave::codec {

// Reserves room for n elements in an empty vector and asks for huge pages for it. Call before
// the first write (resize / assign then touch the pages).
template <class T>
void reserve_fresh(std::vector<T>& v, size_t n) {
  if (v.capacity() >= n) return;
  std::vector<T>().swap(v);
  v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t{1} << 21;
  const auto begin = (reinterpret_cast<uintptr_t>(v.data()) + kHuge - 1) & ~(kHuge - 1);
  const auto end = reinterpret_cast<uintptr_t>(v.data() + v.capacity()) & ~(kHuge - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#endif
}

}  // namespace srwave::codec
