// Large arrays filled right after their allocation (the fine levels of a hierarchy, stencil
// rows, stream layouts). Their first touch costs a page fault per 4 KiB page, which on virtual
// machines can cost more than filling them; where the kernel offers transparent huge pages on
// request (Linux "madvise" mode), asking for them takes one fault per 2 MiB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace srwave::detail {

// Reserves room for n elements of an empty or about to be refilled vector and asks for huge
// pages on the whole 2 MiB pages inside it. Contents and size are unchanged. The small pages at
// its two ends are faulted in by one call each where the kernel can (Linux 5.14): about half
// the cost of faulting them one by one on a virtual machine.
template <class T>
void reserve_fresh(std::vector<T>& v, size_t n) {
  v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t{1} << 21, kPage = 4096;
  if (v.capacity() * sizeof(T) < 2 * kHuge) return;
  const auto first = reinterpret_cast<uintptr_t>(v.data()), last = first + v.capacity() * sizeof(T);
  const auto begin = (first + kHuge - 1) & ~(kHuge - 1);
  const auto end = last & ~(kHuge - 1);
  if (end <= begin) return;
  ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#if defined(MADV_POPULATE_WRITE)
  const uintptr_t head = first & ~(kPage - 1), tail = (last + kPage - 1) & ~(kPage - 1);
  ::madvise(reinterpret_cast<void*>(head), begin - head, MADV_POPULATE_WRITE);
  ::madvise(reinterpret_cast<void*>(end), tail - end, MADV_POPULATE_WRITE);
#endif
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

// Zero-filled scratch of a trivial type in memory of its own. From 2 MiB on, on Linux: a mapping
// aligned to 2 MiB with its length rounded up and advised for huge pages, so no page of it is a
// 4 KiB page (a vector's partial 2 MiB ends are, and on virtual machines their faults can cost
// more than all the huge ones); the kernel's zeros need no fill. Else calloc.
template <class T>
class FreshArray {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);

 public:
  FreshArray() = default;
  explicit FreshArray(size_t n) : n_(n) {
    const size_t bytes = n * sizeof(T);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr size_t kHuge = size_t{1} << 21;
    if (bytes >= kHuge) {
      mapped_ = (bytes + kHuge - 1) & ~(kHuge - 1);
      // Map one huge page more and unmap the misaligned ends.
      void* raw = ::mmap(nullptr, mapped_ + kHuge, PROT_READ | PROT_WRITE,
                         MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (raw == MAP_FAILED) throw std::bad_alloc();
      const auto r = reinterpret_cast<uintptr_t>(raw);
      const auto a = (r + kHuge - 1) & ~(kHuge - 1);
      if (a > r) ::munmap(raw, a - r);
      ::munmap(reinterpret_cast<void*>(a + mapped_), r + kHuge - a);
      p_ = reinterpret_cast<T*>(a);
      ::madvise(p_, mapped_, MADV_HUGEPAGE);
      return;
    }
#endif
    p_ = static_cast<T*>(std::calloc(n ? n : 1, sizeof(T)));
    if (!p_) throw std::bad_alloc();
  }
  FreshArray(FreshArray&& o) noexcept
      : p_(std::exchange(o.p_, nullptr)),
        n_(std::exchange(o.n_, 0)),
        mapped_(std::exchange(o.mapped_, 0)) {}
  FreshArray& operator=(FreshArray&& o) noexcept {
    FreshArray(std::move(o)).swap(*this);
    return *this;
  }
  ~FreshArray() {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (mapped_) {
      ::munmap(p_, mapped_);
      return;
    }
#endif
    std::free(p_);
  }
  void swap(FreshArray& o) noexcept {
    std::swap(p_, o.p_);
    std::swap(n_, o.n_);
    std::swap(mapped_, o.mapped_);
  }

  T* data() const {
    return p_;
  }
  size_t size() const {
    return n_;
  }
  T& operator[](size_t i) const {
    return p_[i];
  }
  std::span<T> span() const {
    return {p_, n_};
  }

 private:
  T* p_ = nullptr;
  size_t n_ = 0;
  size_t mapped_ = 0;  // length of the mapping, 0 when calloc'd
};

}  // namespace srwave::detail
