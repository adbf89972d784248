/// \file npy.hpp
/// NumPy .npy files (format versions 1.0, 2.0 and 3.0): read float32/float64/int32/int64/uint8
/// (little or big endian, C or Fortran order) and write them, atomically. Matrices convert to
/// and from Eigen with numpy's row-per-sample convention.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/io/atomic_file.hpp"

namespace morphage {
namespace io {

/// Element types .npy files may hold here (Bool is numpy's '|b1', read only: masks).
enum class NpyType { Float32, Float64, Int32, Int64, UInt8, Bool };

/// numpy's name for a type ("float32", ...), for messages and `morphage info`.
inline const char* npyTypeName(NpyType t) {
  switch (t) {
    case NpyType::Float32: return "float32";
    case NpyType::Float64: return "float64";
    case NpyType::Int32: return "int32";
    case NpyType::Int64: return "int64";
    case NpyType::UInt8: return "uint8";
    case NpyType::Bool: return "bool";
  }
  return "?";
}
inline std::size_t npyTypeSize(NpyType t) {
  switch (t) {
    case NpyType::Float32: case NpyType::Int32: return 4;
    case NpyType::Float64: case NpyType::Int64: return 8;
    case NpyType::UInt8: case NpyType::Bool: return 1;
  }
  return 0;
}

template <class T> struct npy_type_of;
template <> struct npy_type_of<float> { static constexpr NpyType value = NpyType::Float32; };
template <> struct npy_type_of<double> { static constexpr NpyType value = NpyType::Float64; };
template <> struct npy_type_of<std::int32_t> { static constexpr NpyType value = NpyType::Int32; };
template <> struct npy_type_of<std::int64_t> { static constexpr NpyType value = NpyType::Int64; };
template <> struct npy_type_of<std::uint8_t> { static constexpr NpyType value = NpyType::UInt8; };

/// A loaded array: element type, shape, and the elements in native byte order, in the file's
/// storage order (see `fortranOrder`). Use `toVector<T>()` for C-order values of any type.
struct NpyArray {
  NpyType type = NpyType::Float64;
  std::vector<std::size_t> shape;
  bool fortranOrder = false;
  std::vector<unsigned char> bytes;

  std::size_t numElements() const {
    std::size_t n = 1;
    for (auto s : shape) n *= s;
    return n;
  }
  /// Element i in storage order, converted to T.
  template <class T>
  T element(std::size_t i) const {
    const unsigned char* p = bytes.data() + i * npyTypeSize(type);
    switch (type) {
      case NpyType::Float32: { float v; std::memcpy(&v, p, 4); return T(v); }
      case NpyType::Float64: { double v; std::memcpy(&v, p, 8); return T(v); }
      case NpyType::Int32: { std::int32_t v; std::memcpy(&v, p, 4); return T(v); }
      case NpyType::Int64: { std::int64_t v; std::memcpy(&v, p, 8); return T(v); }
      case NpyType::UInt8: return T(*p);
      case NpyType::Bool: return T(*p != 0);
    }
    return T(0);
  }
  /// All elements converted to T, in C (row-major) order whatever the file's order.
  template <class T>
  std::vector<T> toVector() const {
    const std::size_t n = numElements();
    std::vector<T> out(n);
    if (!fortranOrder || shape.size() <= 1) {
      for (std::size_t i = 0; i < n; ++i) out[i] = element<T>(i);
      return out;
    }
    // Fortran order: storage index of C index (i0..ik) is sum i_d * prod_{e<d} shape_e.
    const std::size_t nd = shape.size();
    std::vector<std::size_t> idx(nd, 0), fstride(nd, 1);
    for (std::size_t d = 1; d < nd; ++d) fstride[d] = fstride[d - 1] * shape[d - 1];
    for (std::size_t c = 0; c < n; ++c) {
      std::size_t f = 0;
      for (std::size_t d = 0; d < nd; ++d) f += idx[d] * fstride[d];
      out[c] = element<T>(f);
      for (std::size_t d = nd; d-- > 0;) {
        if (++idx[d] < shape[d]) break;
        idx[d] = 0;
      }
    }
    return out;
  }
  std::string shapeString() const {
    std::string s = "(";
    for (std::size_t d = 0; d < shape.size(); ++d) s += (d ? ", " : "") + std::to_string(shape[d]);
    return s + (shape.size() == 1 ? ",)" : ")");
  }
};

namespace detail_npy {
inline std::size_t skipSpace(const std::string& h, std::size_t p) {
  while (p < h.size() && (h[p] == ' ' || h[p] == '\t' || h[p] == '\n')) ++p;
  return p;
}
/// Finds the value that follows 'key': in the header dict; npos when absent.
inline std::size_t findValue(const std::string& h, const std::string& key) {
  for (const char q : {'\'', '"'}) {
    const std::string k = std::string(1, q) + key + std::string(1, q);
    std::size_t p = h.find(k);
    if (p == std::string::npos) continue;
    p = skipSpace(h, p + k.size());
    if (p >= h.size() || h[p] != ':') return std::string::npos;
    return skipSpace(h, p + 1);
  }
  return std::string::npos;
}
}  // namespace detail_npy

/// Parses .npy bytes; `name` is used in error messages. Throws ParseError with a byte offset.
inline NpyArray parseNpy(const std::string& data, const std::string& name = "<npy>") {
  auto fail = [&](std::int64_t off, const std::string& what) { return ParseError::atByte(name, off, what); };
  if (data.size() < 10 || std::memcmp(data.data(), "\x93NUMPY", 6) != 0)
    throw fail(0, "not a .npy file (magic \\x93NUMPY missing)");
  const unsigned major = (unsigned char)data[6];
  std::size_t headerLen = 0, headerStart = 0;
  if (major == 1) {
    headerLen = (unsigned char)data[8] | (std::size_t((unsigned char)data[9]) << 8);
    headerStart = 10;
  } else if (major == 2 || major == 3) {
    if (data.size() < 12) throw fail(8, "truncated header length");
    headerLen = 0;
    for (int b = 0; b < 4; ++b) headerLen |= std::size_t((unsigned char)data[8 + b]) << (8 * b);
    headerStart = 12;
  } else {
    throw fail(6, "unsupported .npy format version " + std::to_string(major));
  }
  if (headerLen > data.size() - headerStart)
    throw fail(std::int64_t(headerStart), "header length " + std::to_string(headerLen) + " exceeds file size " +
                                              std::to_string(data.size()));
  const std::string h = data.substr(headerStart, headerLen);
  const std::int64_t hoff = std::int64_t(headerStart);

  NpyArray a;
  // descr
  std::size_t p = detail_npy::findValue(h, "descr");
  if (p == std::string::npos || p >= h.size() || (h[p] != '\'' && h[p] != '"'))
    throw fail(hoff, "header has no 'descr' string");
  const std::size_t e = h.find(h[p], p + 1);
  if (e == std::string::npos) throw fail(hoff + std::int64_t(p), "unterminated 'descr'");
  const std::string descr = h.substr(p + 1, e - p - 1);
  if (descr.size() < 2) throw fail(hoff + std::int64_t(p), "bad dtype '" + descr + "'");
  const char endian = descr[0];
  const std::string code = descr.substr(1);
  bool bigEndian = false;
  if (endian == '>') bigEndian = true;
  else if (endian != '<' && endian != '|' && endian != '=')
    throw fail(hoff + std::int64_t(p), "bad byte-order mark in dtype '" + descr + "'");
  if (code == "f4") a.type = NpyType::Float32;
  else if (code == "f8") a.type = NpyType::Float64;
  else if (code == "i4") a.type = NpyType::Int32;
  else if (code == "i8") a.type = NpyType::Int64;
  else if (code == "u1") a.type = NpyType::UInt8;
  else if (code == "b1") a.type = NpyType::Bool;
  else throw fail(hoff + std::int64_t(p), "unsupported dtype '" + descr +
                                          "' (expected float32, float64, int32, int64, uint8 or bool)");
  // fortran_order
  p = detail_npy::findValue(h, "fortran_order");
  if (p == std::string::npos) throw fail(hoff, "header has no 'fortran_order'");
  if (h.compare(p, 4, "True") == 0) a.fortranOrder = true;
  else if (h.compare(p, 5, "False") == 0) a.fortranOrder = false;
  else throw fail(hoff + std::int64_t(p), "'fortran_order' is neither True nor False");
  // shape
  p = detail_npy::findValue(h, "shape");
  if (p == std::string::npos || p >= h.size() || h[p] != '(') throw fail(hoff, "header has no 'shape' tuple");
  const std::size_t close = h.find(')', p);
  if (close == std::string::npos) throw fail(hoff + std::int64_t(p), "unterminated 'shape' tuple");
  std::size_t q = p + 1;
  std::size_t total = 1;
  while (true) {
    q = detail_npy::skipSpace(h, q);
    if (q >= close) break;
    if (h[q] < '0' || h[q] > '9') throw fail(hoff + std::int64_t(q), "bad character in 'shape'");
    std::size_t v = 0;
    while (q < close && h[q] >= '0' && h[q] <= '9') {
      if (v > (std::numeric_limits<std::size_t>::max() - 9) / 10) throw fail(hoff + std::int64_t(q), "shape overflows");
      v = v * 10 + std::size_t(h[q] - '0');
      ++q;
    }
    if (v != 0 && total > std::numeric_limits<std::size_t>::max() / v) throw fail(hoff + std::int64_t(q), "shape overflows");
    total *= v;
    a.shape.push_back(v);
    if (a.shape.size() > 32) throw fail(hoff + std::int64_t(q), "more than 32 dimensions");
    q = detail_npy::skipSpace(h, q);
    if (q < close && h[q] == ',') ++q;
    else if (q < close) throw fail(hoff + std::int64_t(q), "expected ',' in 'shape'");
  }
  const std::size_t isz = npyTypeSize(a.type);
  const std::size_t dataStart = headerStart + headerLen;
  const std::size_t avail = data.size() - dataStart;
  if (total > avail / isz || total * isz != avail)
    throw fail(std::int64_t(dataStart), "shape " + a.shapeString() + " of " + npyTypeName(a.type) + " needs " +
                                            std::to_string(total) + " elements, the file holds " +
                                            std::to_string(avail) + " bytes of data");
  a.bytes.assign(data.begin() + std::ptrdiff_t(dataStart), data.end());
  if (bigEndian && isz > 1)
    for (std::size_t i = 0; i < total; ++i)
      for (std::size_t b = 0; b < isz / 2; ++b) std::swap(a.bytes[i * isz + b], a.bytes[i * isz + isz - 1 - b]);
  return a;
}

/// Reads a .npy file. Throws IOError or ParseError.
inline NpyArray readNpy(const std::string& path) { return parseNpy(readFileBytes(path), path); }

/// Reads a 1-D (n) or 2-D (r x c) array as a row-major matrix of T (1-D gives n x 1), converting
/// the element type. Non-finite floating values are rejected with their index.
template <class T>
Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> readNpyMatrix(const std::string& path) {
  const NpyArray a = readNpy(path);
  if (a.shape.empty() || a.shape.size() > 2)
    throw InvalidArgument(path + ": expected a 1-D or 2-D array, got shape " + a.shapeString());
  const std::size_t rows = a.shape[0], cols = a.shape.size() == 2 ? a.shape[1] : 1;
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> M(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  const std::vector<T> v = a.toVector<T>();
  if (!v.empty()) std::memcpy(M.data(), v.data(), v.size() * sizeof(T));
  if (std::is_floating_point<T>::value) ::morphage::detail::requireFinite(M, path);
  return M;
}

/// Reads a 1-D array, or a 2-D one with a single row or column, as a vector.
template <class T>
Eigen::Matrix<T, Eigen::Dynamic, 1> readNpyVector(const std::string& path) {
  const NpyArray a = readNpy(path);
  const bool ok = a.shape.size() == 1 || (a.shape.size() == 2 && (a.shape[0] == 1 || a.shape[1] == 1));
  if (!ok) throw InvalidArgument(path + ": expected a 1-D array, got shape " + a.shapeString());
  const std::vector<T> v = a.toVector<T>();
  Eigen::Matrix<T, Eigen::Dynamic, 1> out(Eigen::Index(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) out[Eigen::Index(i)] = v[i];
  if (std::is_floating_point<T>::value) ::morphage::detail::requireFinite(out, path);
  return out;
}

/// Serialises elements (in the given order) with a version 1.0 header padded to 64 bytes.
template <class T>
std::string encodeNpy(const T* data, const std::vector<std::size_t>& shape, bool fortranOrder = false) {
  static_assert(sizeof(npy_type_of<T>) > 0, "morphage: writeNpy supports float, double, int32, int64, uint8");
  const char* descr = "";
  switch (npy_type_of<T>::value) {
    case NpyType::Float32: descr = "<f4"; break;
    case NpyType::Float64: descr = "<f8"; break;
    case NpyType::Int32: descr = "<i4"; break;
    case NpyType::Int64: descr = "<i8"; break;
    case NpyType::UInt8: descr = "|u1"; break;
    case NpyType::Bool: descr = "|b1"; break;
  }
  std::string shp = "(";
  std::size_t n = 1;
  for (std::size_t d = 0; d < shape.size(); ++d) {
    shp += (d ? ", " : "") + std::to_string(shape[d]);
    n *= shape[d];
  }
  shp += shape.size() == 1 ? ",)" : ")";
  std::string header = std::string("{'descr': '") + descr + "', 'fortran_order': " +
                       (fortranOrder ? "True" : "False") + ", 'shape': " + shp + ", }";
  std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out = "\x93NUMPY";
  out += char(1);
  out += char(0);
  if (header.size() > 65535) throw InvalidArgument("writeNpy: header too long");
  out += char(header.size() & 0xff);
  out += char(header.size() >> 8);
  out += header;
  // Elements are copied as they are: the header says little-endian, as on every supported host.
  out.append(reinterpret_cast<const char*>(data), n * sizeof(T));
  return out;
}

/// Writes elements with an explicit shape, atomically.
template <class T>
void writeNpy(const std::string& path, const T* data, const std::vector<std::size_t>& shape,
              bool fortranOrder = false) {
  const std::string bytes = encodeNpy(data, shape, fortranOrder);
  writeAtomically(path, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
}

/// Writes an Eigen matrix as a 2-D C-order array (rows x cols), or a compile-time vector as 1-D.
template <class Derived>
void writeNpy(const std::string& path, const Eigen::DenseBase<Derived>& m) {
  using T = typename Derived::Scalar;
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = m;
  if (Derived::ColsAtCompileTime == 1 || Derived::RowsAtCompileTime == 1)
    writeNpy(path, rm.data(), {std::size_t(rm.size())});
  else
    writeNpy(path, rm.data(), {std::size_t(rm.rows()), std::size_t(rm.cols())});
}

}  // namespace io
}  // namespace morphage
