/// \file progress.hpp
/// Progress reporting and cooperative cancellation for long operations.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

#include "morphage/core/error.hpp"

namespace morphage {

/// What a long operation tells its caller: a stage name and how far it is.
struct Progress {
  std::string stage;       ///< e.g. "stiffness 20", "build Gram matrix"
  std::size_t done = 0;    ///< work units finished
  std::size_t total = 0;   ///< work units in all (0 when unknown)
  double fraction() const noexcept { return total ? double(done) / double(total) : 0.0; }
};

/// Return false to cancel; the operation then throws morphage::Cancelled.
using ProgressCallback = std::function<bool(const Progress&)>;

/// Calls `cb` (when set) and throws Cancelled when it asks to stop.
inline void reportProgress(const ProgressCallback& cb, const std::string& stage, std::size_t done,
                           std::size_t total) {
  if (cb && !cb(Progress{stage, done, total})) throw Cancelled(stage);
}

}  // namespace morphage
