/// \file large_buffer.hpp
/// Large numeric buffers (occurrence maps, sample matrices, PCA bases: tens to hundreds of MB).
/// On Linux, buffers of 2 MiB and more are advised as transparent huge pages (their 2 MiB-aligned interior):
/// first-touch page faults otherwise dominate building a 512 x 512 x 36 map (measured: zeroing
/// 75 MB took 0.5 s with 4 KiB pages on a virtual machine, 0.02 s with huge pages). Elsewhere it
/// is std::allocator's behaviour.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "morphage/core/parallel_for.hpp"

namespace morphage {

/// Advises the 2 MiB-aligned interior of a freshly allocated, not yet touched buffer (an Eigen
/// matrix after resize, say) as transparent huge pages. Advisory and harmless elsewhere.
inline void adviseHugePages(void* p, std::size_t bytes) noexcept {
#if defined(__linux__)
  constexpr std::size_t huge = std::size_t(2) << 20;
  const auto a = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t lo = (a + huge - 1) / huge * huge, hi = (a + bytes) / huge * huge;
  if (hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

/// Touches every page of a fresh buffer from parallel_for's threads, so the first-touch faults
/// (the kernel zeroing pages) run on all cores instead of inside a serial read() later.
inline void prefaultPages(void* p, std::size_t bytes) {
  constexpr std::size_t chunk = std::size_t(2) << 20, page = 4096;
  auto* c = static_cast<volatile char*>(p);
  const long long chunks = static_cast<long long>((bytes + chunk - 1) / chunk);
  parallel_for(0LL, chunks, [&](long long i) {
    const std::size_t b = std::size_t(i) * chunk, e = std::min(bytes, b + chunk);
    for (std::size_t q = b; q < e; q += page) c[q] = 0;
  });
}

/// adviseHugePages for an Eigen dense object's storage.
template <class Dense>
void adviseHugePages(Dense& m) noexcept {
  adviseHugePages(static_cast<void*>(m.data()), std::size_t(m.size()) * sizeof(typename Dense::Scalar));
}

template <class T>
struct LargeBufferAllocator {
  using value_type = T;
  LargeBufferAllocator() noexcept = default;
  template <class U>
  LargeBufferAllocator(const LargeBufferAllocator<U>&) noexcept {}

  static constexpr std::size_t kHuge = std::size_t(2) << 20;

  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T);
    // Plain malloc (not 2 MiB-aligned allocation): a freed block is then reused by the next
    // request of its size (an aligned request needs the alignment as slack and skips it, so a
    // loop over big images grew the heap and page-faulted afresh every round). The 2 MiB-aligned
    // interior is advised, which is all but two partial huge pages of a big block.
    void* p = std::malloc(bytes ? bytes : 1);
    if (!p) throw std::bad_alloc();
    if (bytes >= kHuge) {
      adviseHugePages(p, bytes);  // advisory: failure only costs speed
      // First-touch faults on all cores before the (serial) construction of the elements: on a
      // virtual machine that hands freed memory back to its host, fresh memory costs about
      // 2 s per GB touched from one thread, half that from two (measured); pages that are
      // already mapped cost one store each.
      prefaultPages(p, bytes);
    }
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) noexcept { std::free(p); }

  template <class U>
  bool operator==(const LargeBufferAllocator<U>&) const noexcept { return true; }
  template <class U>
  bool operator!=(const LargeBufferAllocator<U>&) const noexcept { return false; }
};

/// std::vector with LargeBufferAllocator.
template <class T>
using LargeVector = std::vector<T, LargeBufferAllocator<T>>;

}  // namespace morphage
