/// \file large_buffer.hpp
/// An allocator for large numeric buffers (occurrence maps and their temporaries, tens of MB).
/// On Linux, buffers of 2 MiB and more are 2 MiB aligned and advised as transparent huge pages:
/// first-touch page faults otherwise dominate building a 512 x 512 x 36 map (measured: zeroing
/// 75 MB took 0.5 s with 4 KiB pages on a virtual machine, 0.02 s with huge pages). Elsewhere it
/// is std::allocator's behaviour.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace morphage {
namespace detail {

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
#if defined(__linux__)
    if (bytes >= kHuge) {
      const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
      void* p = std::aligned_alloc(kHuge, rounded);
      if (!p) throw std::bad_alloc();
      ::madvise(p, rounded, MADV_HUGEPAGE);  // advisory: failure only costs speed
      return static_cast<T*>(p);
    }
#endif
    void* p = std::malloc(bytes ? bytes : 1);
    if (!p) throw std::bad_alloc();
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

}  // namespace detail
}  // namespace morphage
