/// \file config.hpp
/// Version macros and the overridable internal assertion.
#pragma once

#define MORPHAGE_VERSION_MAJOR 0
#define MORPHAGE_VERSION_MINOR 1
#define MORPHAGE_VERSION_PATCH 0
#define MORPHAGE_VERSION_STRING "0.1.0"

/// Internal invariants (never user input: that throws morphage::Error). Define MORPHAGE_ASSERT
/// before including morphage to route failures to your own handler.
#ifndef MORPHAGE_ASSERT
#include <cassert>
#define MORPHAGE_ASSERT(cond) assert(cond)
#endif

namespace morphage {
/// Version of the headers in use, e.g. for `--version`.
inline constexpr const char* versionString() noexcept { return MORPHAGE_VERSION_STRING; }

// One namespace for the whole library: everything public is `morphage::Name`, internals are in
// `morphage::detail`.
}  // namespace morphage
