/// \file error.hpp
/// The error hierarchy: everything the library throws for bad input, bad files or failed numerics
/// derives from morphage::Error, so `catch (const morphage::Error&)` catches all of it.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "morphage/config.hpp"

namespace morphage {

/// Root of all morphage exceptions.
class Error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// An argument is out of range, of the wrong size, non-finite or otherwise unusable.
class InvalidArgument : public Error {
public:
  using Error::Error;
};

/// A file could not be opened, read, written or renamed.
class IOError : public Error {
public:
  IOError(const std::string& path, const std::string& what)
      : Error(path + ": " + what), path_(path) {}
  const std::string& path() const noexcept { return path_; }

private:
  std::string path_;
};

/// A file's contents do not follow its format. Carries the file name and either a 1-based line
/// (text formats) or a byte offset (binary formats); the other is -1.
class ParseError : public Error {
public:
  ParseError(const std::string& file, std::int64_t line, std::int64_t byteOffset, const std::string& what)
      : Error(format(file, line, byteOffset, what)), file_(file), line_(line), offset_(byteOffset) {}

  static ParseError atLine(const std::string& file, std::int64_t line, const std::string& what) {
    return ParseError(file, line, -1, what);
  }
  static ParseError atByte(const std::string& file, std::int64_t offset, const std::string& what) {
    return ParseError(file, -1, offset, what);
  }

  const std::string& file() const noexcept { return file_; }
  std::int64_t line() const noexcept { return line_; }        ///< 1-based, or -1
  std::int64_t byteOffset() const noexcept { return offset_; } ///< 0-based, or -1

private:
  static std::string format(const std::string& file, std::int64_t line, std::int64_t off,
                            const std::string& what) {
    std::string s = file;
    if (line >= 0) s += ":" + std::to_string(line);
    if (off >= 0) s += ": byte " + std::to_string(off);
    return s + ": " + what;
  }
  std::string file_;
  std::int64_t line_;
  std::int64_t offset_;
};

/// A computation failed numerically (singular system, non-finite intermediate, no convergence
/// where convergence is required).
class NumericalError : public Error {
public:
  using Error::Error;
};

/// A progress callback asked to stop.
class Cancelled : public Error {
public:
  Cancelled() : Error("operation cancelled") {}
  explicit Cancelled(const std::string& what) : Error(what + ": cancelled") {}
};

// ---- Argument checks: the one set every module uses, so a message reads the same everywhere. ----

/// Throws InvalidArgument(what) when `cond` is false.
inline void require(bool cond, const std::string& what) {
  if (!cond) throw InvalidArgument(what);
}

/// Throws InvalidArgument when any of the n values is NaN or infinite, naming the first index.
template <class Scalar>
inline void requireFinite(const Scalar* data, std::size_t n, const std::string& what) {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(static_cast<double>(data[i])))
      throw InvalidArgument(what + ": non-finite value at index " + std::to_string(i));
}

/// Throws InvalidArgument when an Eigen matrix or array holds NaN or infinity, naming the
/// first offending (row, column).
template <class Derived>
inline void requireFinite(const Eigen::DenseBase<Derived>& m, const std::string& what) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (!std::isfinite(static_cast<double>(m(r, c))))
        throw InvalidArgument(what + ": non-finite value at (" + std::to_string(r) + ", " +
                              std::to_string(c) + ")");
}

/// Throws InvalidArgument unless 0 <= value < count: "<what> references <element> <value>,
/// expected 0..<count-1> (<count> <countName>)".
inline void requireIndexInRange(long long value, long long count, const std::string& what,
                                const char* element = "vertex", const char* countName = "vertices") {
  if (value < 0 || value >= count)
    throw InvalidArgument(what + " references " + element + " " + std::to_string(value) + ", expected 0.." +
                          std::to_string(count - 1) + " (" + std::to_string(count) + " " + countName + ")");
}

/// Throws InvalidArgument unless every entry of `indices` (one element per row: a triangle, an
/// edge, ...) lies in [0, count), naming the first bad one, e.g.
/// "TriangleMesh: face 12 corner 2 references vertex 530, expected 0..467 (468 vertices)".
template <class Derived>
inline void requireIndicesInRange(const Eigen::DenseBase<Derived>& indices, long long count, const std::string& what,
                                  const char* rowName = "face", const char* element = "vertex",
                                  const char* countName = "vertices") {
  for (Eigen::Index r = 0; r < indices.rows(); ++r)
    for (Eigen::Index c = 0; c < indices.cols(); ++c) {
      const long long v = static_cast<long long>(indices(r, c));
      if (v < 0 || v >= count)
        requireIndexInRange(v, count, what + ": " + rowName + " " + std::to_string(r) + " corner " + std::to_string(c),
                            element, countName);
    }
}

/// The same for a plain list of indices ("what: index 3 references vertex -1, expected ...").
template <class Int>
inline void requireIndicesInRange(const std::vector<Int>& indices, long long count, const std::string& what,
                                  const char* element = "vertex", const char* countName = "vertices") {
  for (std::size_t i = 0; i < indices.size(); ++i) {
    const long long v = static_cast<long long>(indices[i]);
    if (v < 0 || v >= count) requireIndexInRange(v, count, what + ": index " + std::to_string(i), element, countName);
  }
}

namespace detail {
// Deprecated spellings of the checks above (morphage 0.1 had them here); removed in 0.3.
using ::morphage::require;
using ::morphage::requireFinite;
}  // namespace detail
}  // namespace morphage
