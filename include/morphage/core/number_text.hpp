/// \file number_text.hpp
/// Numbers to text for the writers of every text format (OBJ, OFF, PLY ascii, LIBSVM models,
/// JSON): the shortest decimal that reads back to exactly the same value (std::to_chars), several
/// times faster than printf's %.17g and just as exact, independent of the C locale.
#pragma once

#include <charconv>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>

namespace morphage {

/// Appends the shortest text that reads back to the same value of type T.
template <class T>
inline void appendShortest(std::string& s, T v) {
  char buf[64];
#if defined(__cpp_lib_to_chars) && __cpp_lib_to_chars >= 201611L
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  s.append(buf, std::size_t(r.ptr - buf));
#else
  const int n = std::snprintf(buf, sizeof(buf), "%.*g", std::numeric_limits<T>::max_digits10, double(v));
  s.append(buf, std::size_t(n));
#endif
}

/// Appends a decimal integer.
inline void appendInteger(std::string& s, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  s.append(buf, std::size_t(r.ptr - buf));
}

}  // namespace morphage
