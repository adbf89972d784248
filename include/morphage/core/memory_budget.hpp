/// \file memory_budget.hpp
/// Preflight memory checks: a command estimates what a job will allocate before it allocates
/// anything and refuses absurd sizes at once, with the estimate, instead of thrashing or dying of
/// std::bad_alloc minutes later.
#pragma once

#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>

#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#endif

#include "morphage/core/error.hpp"

namespace morphage {

/// Physical memory of this machine in bytes (0 when unknown).
inline std::uint64_t physicalMemoryBytes() noexcept {
#if defined(_SC_PHYS_PAGES) && defined(_SC_PAGE_SIZE)
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0) return std::uint64_t(pages) * std::uint64_t(page);
#endif
  return 0;
}

/// The default budget: 75% of physical memory, or 8 GiB when that is unknown.
inline std::uint64_t defaultMemoryBudget() noexcept {
  const std::uint64_t phys = physicalMemoryBytes();
  return phys ? phys / 4 * 3 : (std::uint64_t(8) << 30);
}

/// "1.5 GiB", "12 MiB", "512 bytes".
inline std::string formatBytes(double bytes) {
  char buf[64];
  const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB"};
  int u = 0;
  while (bytes >= 1024 && u < 5) bytes /= 1024, ++u;
  std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.1f %s", bytes, units[u]);
  return buf;
}

/// Product of sizes in bytes as a double (no overflow for absurd sizes).
inline double bytesFor(double count, double elementBytes) { return count * elementBytes; }

/// Throws InvalidArgument when `bytes` (an estimate of what `what` will allocate) exceeds
/// `budget`, naming both: "parzen 8192x8192x4: needs about 2.0 GiB, above the memory limit of
/// 1.0 GiB (--max-memory)".
inline void requireMemory(double bytes, std::uint64_t budget, const std::string& what,
                          const std::string& option = "--max-memory") {
  if (!(bytes >= 0)) throw InvalidArgument(what + ": size cannot be estimated");
  if (bytes > double(budget))
    throw InvalidArgument(what + ": needs about " + formatBytes(bytes) + ", above the memory limit of " +
                          formatBytes(double(budget)) + " (" + option + ")");
}

}  // namespace morphage
