/// \file parallel_for.hpp
/// A minimal parallel loop: OpenMP when the consumer compiles with it, a plain loop otherwise.
/// Each index is processed exactly once by `body(i)`, so results that are written per index do
/// not depend on the number of threads; reductions must be done by the caller per index/chunk.
#pragma once

#include <algorithm>
#include <cstddef>
#include <exception>
#include <mutex>
#if defined(_OPENMP)
#include <omp.h>
#endif

namespace morphage {

/// Runs body(i) for i in [begin, end). Exceptions thrown by `body` are rethrown (the first one)
/// after the loop. `grain`: ranges shorter than this run serially (parallel overhead).
template <class Index, class Body>
void parallel_for(Index begin, Index end, Body&& body, Index grain = Index(1)) {
  if (end <= begin) return;
#if defined(_OPENMP)
  if (end - begin >= grain && end - begin > Index(1)) {
    std::exception_ptr error;
    std::mutex m;
    const long long b = static_cast<long long>(begin), e = static_cast<long long>(end);
    // About eight chunks per thread: a fixed chunk (say 16) would hand a short range of heavy
    // bodies (a few GEMM blocks) to one thread, a chunk of 1 would make cheap bodies pay for it.
    const long long chunk = std::max(1LL, (e - b) / (8LL * omp_get_max_threads()));
#pragma omp parallel for schedule(dynamic, chunk)
    for (long long i = b; i < e; ++i) {
      try {
        body(static_cast<Index>(i));
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!error) error = std::current_exception();
      }
    }
    if (error) std::rethrow_exception(error);
    return;
  }
#endif
  (void)grain;
  for (Index i = begin; i < end; ++i) body(i);
}

/// True on the thread that called the innermost enclosing parallel_for (inside its body) or
/// outside any: where a body may report progress to a caller that is not thread-safe.
inline bool onCallingThread() noexcept {
#if defined(_OPENMP)
  return omp_get_thread_num() == 0;
#else
  return true;
#endif
}

/// Number of threads parallel_for may use.
inline int parallelThreads() noexcept {
#if defined(_OPENMP)
  return omp_get_max_threads();
#else
  return 1;
#endif
}

}  // namespace morphage
