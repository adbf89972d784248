/// \file parallel_progress.hpp
/// Progress of a parallel_for loop, reported to a caller that is not thread-safe.
#pragma once

#include <atomic>
#include <cstddef>
#include <string>

#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"

namespace morphage {

/// Counts finished work units from any thread and reports them from the calling thread only,
/// strictly increasing. The calling thread may finish no unit at all (another thread can take
/// every chunk), so finish() after the loop always reports the total: a callback that cancels
/// is therefore always heard. Once it has cancelled, tick() throws on every thread so the loop
/// stops early.
class ParallelProgress {
 public:
  ParallelProgress(ProgressCallback cb, std::string stage, std::size_t total)
      : cb_(std::move(cb)), stage_(std::move(stage)), total_(total) {}

  /// One unit done; call inside the loop body.
  void tick() {
    const std::size_t d = ++done_;
    if (!cb_) return;
    if (cancelled_.load(std::memory_order_relaxed)) throw Cancelled(stage_);
    if (onCallingThread() && d > reported_) report(d);
  }

  /// Reports the total (once) after the loop, from the calling thread.
  void finish() {
    if (cb_ && reported_ < total_) report(total_);
  }

 private:
  void report(std::size_t d) {
    reported_ = d;
    if (!cb_(Progress{stage_, d, total_})) {
      cancelled_.store(true, std::memory_order_relaxed);
      throw Cancelled(stage_);
    }
  }

  ProgressCallback cb_;  // a copy: callers pass temporaries
  std::string stage_;
  std::size_t total_;
  std::atomic<std::size_t> done_{0};
  std::atomic<bool> cancelled_{false};
  std::size_t reported_ = 0;  // touched by the calling thread only
};

}  // namespace morphage
