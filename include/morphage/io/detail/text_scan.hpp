/// \file text_scan.hpp
/// Internals shared by the text mesh readers and writers (OBJ, PLY ascii, OFF): a line cursor
/// over a memory buffer, fast number parsing and printing, and path helpers. Not public API.
#pragma once

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>

#include "morphage/core/error.hpp"
#include "morphage/core/number_text.hpp"

namespace morphage {
namespace detail {

inline bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
inline bool isDigit(char c) { return c >= '0' && c <= '9'; }

/// Exact powers of ten representable in a double (Clinger's fast path).
inline double pow10Exact(int e) {
  static const double t[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                               1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  return t[e];
}

/// Slow but exact fallback for numbers outside the fast path (long mantissas, big exponents).
inline bool parseDoubleSlow(const char* b, const char* e, double& out) {
#if defined(__cpp_lib_to_chars) && __cpp_lib_to_chars >= 201611L
  if (b < e && *b == '+') ++b;
  const auto r = std::from_chars(b, e, out);
  return r.ec == std::errc() && r.ptr == e;
#else
  char buf[128];
  const std::size_t n = std::size_t(e - b);
  if (n == 0 || n >= sizeof(buf)) return false;
  std::memcpy(buf, b, n);
  buf[n] = 0;
  char* endp = nullptr;
  out = std::strtod(buf, &endp);
  return endp == buf + n;
#endif
}

/// Parses a decimal floating-point number at p (no leading spaces) and advances p past it.
/// Accepts [+-]digits[.digits][(e|E)[+-]digits]; returns false (p unchanged) if none is there.
/// Results are correctly rounded: the fast path is exact, everything else goes to from_chars.
inline bool parseDouble(const char*& p, const char* end, double& out) {
  const char* s = p;
  const char* q = p;
  bool neg = false;
  if (q < end && (*q == '-' || *q == '+')) neg = *q++ == '-';
  std::uint64_t mant = 0;
  int digits = 0, exp10 = 0;
  bool any = false;
  while (q < end && *q == '0') { ++q; any = true; }  // leading zeros do not count as digits
  while (q < end && isDigit(*q)) {
    if (digits < 19) mant = mant * 10 + std::uint64_t(*q - '0');
    else ++exp10;
    ++digits;
    ++q;
    any = true;
  }
  if (q < end && *q == '.') {
    ++q;
    if (digits == 0)
      while (q < end && *q == '0') { ++q; --exp10; any = true; }
    while (q < end && isDigit(*q)) {
      if (digits < 19) { mant = mant * 10 + std::uint64_t(*q - '0'); --exp10; }
      ++digits;
      ++q;
      any = true;
    }
  }
  if (!any) {
    // nan / inf words: let the slow parser decide, the caller rejects non-finite values
    const char* w = q;
    while (w < end && ((*w >= 'a' && *w <= 'z') || (*w >= 'A' && *w <= 'Z'))) ++w;
    if (w > q && parseDoubleSlow(s, w, out)) { p = w; return true; }
    return false;
  }
  if (q < end && (*q == 'e' || *q == 'E')) {
    const char* r = q + 1;
    bool eneg = false;
    if (r < end && (*r == '-' || *r == '+')) eneg = *r++ == '-';
    if (r < end && isDigit(*r)) {
      int ev = 0;
      while (r < end && isDigit(*r)) {
        if (ev < 100000) ev = ev * 10 + (*r - '0');
        ++r;
      }
      exp10 += eneg ? -ev : ev;
      q = r;
    }
  }
  if (digits <= 19 && mant <= (std::uint64_t(1) << 53) && exp10 >= -22 && exp10 <= 22) {
    double v = double(mant);
    v = exp10 < 0 ? v / pow10Exact(-exp10) : v * pow10Exact(exp10);
    out = neg ? -v : v;
    p = q;
    return true;
  }
  if (mant == 0) {
    out = neg ? -0.0 : 0.0;
    p = q;
    return true;
  }
  if (!parseDoubleSlow(s, q, out)) {
    // out of double range: from_chars reports it; treat as infinity so callers reject it
    out = neg ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  }
  p = q;
  return true;
}

/// Parses an optionally signed decimal integer into int64 (false on no digits or overflow).
inline bool parseInt(const char*& p, const char* end, std::int64_t& out) {
  const char* q = p;
  bool neg = false;
  if (q < end && (*q == '-' || *q == '+')) neg = *q++ == '-';
  if (q >= end || !isDigit(*q)) return false;
  std::uint64_t v = 0;
  while (q < end && isDigit(*q)) {
    v = v * 10 + std::uint64_t(*q - '0');
    if (v > (std::uint64_t(1) << 62)) return false;
    ++q;
  }
  out = neg ? -std::int64_t(v) : std::int64_t(v);
  p = q;
  return true;
}

/// Lower-case extension with the dot (".obj"), or "" when the name has none.
inline std::string extension(const std::string& path) {
  const std::size_t slash = path.find_last_of("/\\");
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot);
  for (char& c : e)
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  return e;
}
/// Folder part of a path with its trailing slash ("dir/"), or "" for a bare file name.
inline std::string directoryOf(const std::string& path) {
  const std::size_t slash = path.find_last_of("/\\");
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}
inline bool isAbsolute(const std::string& p) { return !p.empty() && (p[0] == '/' || p[0] == '\\' || (p.size() > 1 && p[1] == ':')); }

/// Shortens a printable excerpt of a token for error messages.
inline std::string excerpt(const char* b, const char* e, std::size_t maxLen = 24) {
  std::string s;
  for (const char* q = b; q < e && s.size() < maxLen && *q != '\n'; ++q) s.push_back((*q >= 32 && *q < 127) ? *q : '?');
  return s;
}

}  // namespace detail
}  // namespace morphage
