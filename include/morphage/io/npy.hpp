/// \file npy.hpp
/// NumPy .npy files (format versions 1.0, 2.0 and 3.0): read float32/float64/int32/int64/uint8
/// (little or big endian, C or Fortran order) and write them, atomically. Matrices convert to
/// and from Eigen with numpy's row-per-sample convention.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <utility>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/core/large_buffer.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/atomic_file.hpp"

namespace morphage {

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

namespace detail {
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
}  // namespace detail

/// What a .npy header says: element type, shape, storage order, and where the data starts.
struct NpyHeader {
  NpyType type = NpyType::Float64;
  std::vector<std::size_t> shape;
  bool fortranOrder = false;
  bool bigEndian = false;
  std::size_t dataOffset = 0;   ///< byte offset of the first element
  std::size_t numElements = 1;  ///< product of the shape
};

/// Parses the header at the start of `data` (`size` bytes available, the whole header at least)
/// of a file of `fileSize` bytes, and checks that the file holds exactly the data the shape needs.
/// `name` is used in error messages. Throws ParseError with a byte offset.
inline NpyHeader parseNpyHeader(const char* data, std::size_t size, std::size_t fileSize, const std::string& name) {
  auto fail = [&](std::int64_t off, const std::string& what) { return ParseError::atByte(name, off, what); };
  if (size < 10 || std::memcmp(data, "\x93NUMPY", 6) != 0) throw fail(0, "not a .npy file (magic \\x93NUMPY missing)");
  const unsigned major = (unsigned char)data[6];
  std::size_t headerLen = 0, headerStart = 0;
  if (major == 1) {
    headerLen = (unsigned char)data[8] | (std::size_t((unsigned char)data[9]) << 8);
    headerStart = 10;
  } else if (major == 2 || major == 3) {
    if (size < 12) throw fail(8, "truncated header length");
    for (int b = 0; b < 4; ++b) headerLen |= std::size_t((unsigned char)data[8 + b]) << (8 * b);
    headerStart = 12;
  } else {
    throw fail(6, "unsupported .npy format version " + std::to_string(major));
  }
  if (headerLen > fileSize - headerStart)
    throw fail(std::int64_t(headerStart), "header length " + std::to_string(headerLen) + " exceeds file size " +
                                              std::to_string(fileSize));
  if (headerLen > size - headerStart) throw fail(std::int64_t(headerStart), "truncated header");
  const std::string h(data + headerStart, headerLen);
  const std::int64_t hoff = std::int64_t(headerStart);

  NpyHeader a;
  // descr
  std::size_t p = detail::findValue(h, "descr");
  if (p == std::string::npos || p >= h.size() || (h[p] != '\'' && h[p] != '"'))
    throw fail(hoff, "header has no 'descr' string");
  const std::size_t e = h.find(h[p], p + 1);
  if (e == std::string::npos) throw fail(hoff + std::int64_t(p), "unterminated 'descr'");
  const std::string descr = h.substr(p + 1, e - p - 1);
  if (descr.size() < 2) throw fail(hoff + std::int64_t(p), "bad dtype '" + descr + "'");
  const char endian = descr[0];
  const std::string code = descr.substr(1);
  if (endian == '>') a.bigEndian = true;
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
  if (npyTypeSize(a.type) == 1) a.bigEndian = false;
  // fortran_order
  p = detail::findValue(h, "fortran_order");
  if (p == std::string::npos) throw fail(hoff, "header has no 'fortran_order'");
  if (h.compare(p, 4, "True") == 0) a.fortranOrder = true;
  else if (h.compare(p, 5, "False") == 0) a.fortranOrder = false;
  else throw fail(hoff + std::int64_t(p), "'fortran_order' is neither True nor False");
  // shape
  p = detail::findValue(h, "shape");
  if (p == std::string::npos || p >= h.size() || h[p] != '(') throw fail(hoff, "header has no 'shape' tuple");
  const std::size_t close = h.find(')', p);
  if (close == std::string::npos) throw fail(hoff + std::int64_t(p), "unterminated 'shape' tuple");
  std::size_t q = p + 1;
  std::size_t total = 1;
  while (true) {
    q = detail::skipSpace(h, q);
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
    q = detail::skipSpace(h, q);
    if (q < close && h[q] == ',') ++q;
    else if (q < close) throw fail(hoff + std::int64_t(q), "expected ',' in 'shape'");
  }
  const std::size_t isz = npyTypeSize(a.type);
  a.dataOffset = headerStart + headerLen;
  a.numElements = total;
  const std::size_t avail = fileSize - a.dataOffset;
  if (total > avail / isz || total * isz != avail) {
    NpyArray shapeOnly;
    shapeOnly.shape = a.shape;
    const std::string need = total > std::numeric_limits<std::size_t>::max() / isz
                                 ? std::string("more than 2^64")
                                 : std::to_string(total * isz);
    throw fail(std::int64_t(a.dataOffset), "shape " + shapeOnly.shapeString() + " of " + npyTypeName(a.type) + " (" +
                                               std::to_string(total) + " elements of " + std::to_string(isz) +
                                               " bytes) needs " + need + " bytes of data, the file holds " +
                                               std::to_string(avail) + " bytes (" + std::to_string(avail / isz) +
                                               " elements)");
  }
  return a;
}

namespace detail {
inline void swapBytes(unsigned char* p, std::size_t count, std::size_t isz) {
  for (std::size_t i = 0; i < count; ++i)
    for (std::size_t b = 0; b < isz / 2; ++b) std::swap(p[i * isz + b], p[i * isz + isz - 1 - b]);
}
}  // namespace detail

/// Parses .npy bytes; `name` is used in error messages. Throws ParseError with a byte offset.
inline NpyArray parseNpy(const std::string& data, const std::string& name = "<npy>") {
  const NpyHeader h = parseNpyHeader(data.data(), data.size(), data.size(), name);
  NpyArray a;
  a.type = h.type;
  a.shape = h.shape;
  a.fortranOrder = h.fortranOrder;
  a.bytes.assign(data.begin() + std::ptrdiff_t(h.dataOffset), data.end());
  if (h.bigEndian) detail::swapBytes(a.bytes.data(), h.numElements, npyTypeSize(h.type));
  return a;
}

/// Reads a .npy file. Throws IOError or ParseError.
inline NpyArray readNpy(const std::string& path) { return parseNpy(readFileBytes(path), path); }

namespace detail {
template <class T, class = void>
struct HasNpyType : std::false_type {};
template <class T>
struct HasNpyType<T, std::void_t<decltype(npy_type_of<T>::value)>> : std::true_type {};

/// An open .npy file positioned at its data, with its parsed header.
struct NpyFile {
  std::ifstream in;
  NpyHeader header;
};

inline NpyFile openNpy(const std::string& path) {
  NpyFile f;
  requireRegularFile(path);
  f.in.open(path, std::ios::binary);
  if (!f.in) throw IOError(path, "cannot open for reading");
  f.in.seekg(0, std::ios::end);
  const std::streamoff size = f.in.tellg();
  if (size < 0) throw IOError(path, "cannot determine file size");
  f.in.seekg(0, std::ios::beg);
  // Versions 1.0-3.0 keep the header within 12 + 2^32 bytes; read what the length field says.
  std::string head(std::size_t(std::min<std::streamoff>(size, 12)), '\0');
  if (!head.empty() && !f.in.read(&head[0], std::streamsize(head.size()))) throw IOError(path, "read failed");
  std::size_t want = head.size();
  if (head.size() >= 10 && std::memcmp(head.data(), "\x93NUMPY", 6) == 0) {
    const unsigned major = (unsigned char)head[6];
    std::size_t len = 0, start = 10;
    if (major == 1) {
      len = (unsigned char)head[8] | (std::size_t((unsigned char)head[9]) << 8);
    } else if (head.size() >= 12) {
      start = 12;
      for (int b = 0; b < 4; ++b) len |= std::size_t((unsigned char)head[8 + b]) << (8 * b);
    }
    want = std::min<std::size_t>(std::size_t(size), start + len);
  }
  if (want > head.size()) {
    const std::size_t had = head.size();
    head.resize(want);
    if (!f.in.read(&head[had], std::streamsize(want - had))) throw IOError(path, "read failed");
  }
  f.header = parseNpyHeader(head.data(), head.size(), std::size_t(size), path);
  f.in.seekg(std::streamoff(f.header.dataOffset), std::ios::beg);
  return f;
}

/// Reads `count` elements straight into `dest` (fresh memory: advised as huge pages and faulted
/// on all cores first, since first-touch faults can cost as much as the read).
template <class T>
void readElements(NpyFile& f, T* dest, std::size_t count, const std::string& path) {
  if (count == 0) return;
  const std::size_t bytes = count * sizeof(T);
  ::morphage::adviseHugePages(dest, bytes);
  if (bytes >= (std::size_t(8) << 20)) ::morphage::prefaultPages(dest, bytes);
  if (!f.in.read(reinterpret_cast<char*>(dest), std::streamsize(bytes))) throw IOError(path, "read failed");
}

/// True when the file's elements are T's bytes as they are (same type, native byte order).
template <class T>
bool storesExactly(const NpyHeader& h) {
  if constexpr (HasNpyType<T>::value) return h.type == npy_type_of<T>::value && !h.bigEndian;
  return false;
}

inline std::pair<std::size_t, std::size_t> matrixShape(const NpyHeader& h, const std::string& path) {
  if (h.shape.empty() || h.shape.size() > 2) {
    NpyArray shapeOnly;
    shapeOnly.shape = h.shape;
    throw InvalidArgument(path + ": expected a 1-D or 2-D array, got shape " + shapeOnly.shapeString());
  }
  return {h.shape[0], h.shape.size() == 2 ? h.shape[1] : 1};
}
}  // namespace detail

/// Reads a 1-D (n) or 2-D (r x c) array as a row-major matrix of T (1-D gives n x 1), converting
/// the element type. Non-finite floating values are rejected with their index. Files that hold
/// T in native byte order are read straight into the matrix.
template <class T>
Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> readNpyMatrix(const std::string& path) {
  using RowMatrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  detail::NpyFile f = detail::openNpy(path);
  const auto [rows, cols] = detail::matrixShape(f.header, path);
  RowMatrix M(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  if (detail::storesExactly<T>(f.header)) {
    if (!f.header.fortranOrder || rows <= 1 || cols <= 1) {
      detail::readElements(f, M.data(), f.header.numElements, path);
    } else {
      Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> C(M.rows(), M.cols());
      detail::readElements(f, C.data(), f.header.numElements, path);
      M = C;
    }
  } else {
    f.in.close();
    const std::vector<T> v = readNpy(path).toVector<T>();
    if (!v.empty()) std::memcpy(M.data(), v.data(), v.size() * sizeof(T));
  }
  if (std::is_floating_point<T>::value) morphage::requireFinite(M, path);
  return M;
}

/// Reads a 2-D r x c array (one sample per row, as numpy stores them) as the column-major c x r
/// matrix whose columns are the samples: for a C-order file of T this is the file's own memory
/// layout, read without any copy (the form PCAModel::buildFromColumnsInPlace takes). A 1-D array
/// of n reads as n x 1, as in readNpyMatrix, so it gives 1 x n.
template <class T>
Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> readNpyTransposed(const std::string& path) {
  {
    detail::NpyFile f = detail::openNpy(path);
    const auto [rows, cols] = detail::matrixShape(f.header, path);
    if (detail::storesExactly<T>(f.header) && (!f.header.fortranOrder || rows <= 1 || cols <= 1)) {
      Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> M(static_cast<Eigen::Index>(cols), static_cast<Eigen::Index>(rows));
      detail::readElements(f, M.data(), f.header.numElements, path);
      if (std::is_floating_point<T>::value) morphage::requireFinite(M, path);
      return M;
    }
  }
  auto R = readNpyMatrix<T>(path);
  return R.transpose();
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
  if (std::is_floating_point<T>::value) morphage::requireFinite(out, path);
  return out;
}

/// The version 1.0 header (magic, length, dict padded to 64 bytes) for T elements of `shape`.
template <class T>
std::string npyHeaderBytes(const std::vector<std::size_t>& shape, bool fortranOrder = false) {
  static_assert(detail::HasNpyType<T>::value, "morphage: writeNpy supports float, double, int32, int64, uint8");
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
  for (std::size_t d = 0; d < shape.size(); ++d) shp += (d ? ", " : "") + std::to_string(shape[d]);
  shp += shape.size() == 1 ? ",)" : ")";
  std::string header = std::string("{'descr': '") + descr + "', 'fortran_order': " +
                       (fortranOrder ? "True" : "False") + ", 'shape': " + shp + ", }";
  std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  if (header.size() > 65535) throw InvalidArgument("writeNpy: header too long");
  std::string out = "\x93NUMPY";
  out += char(1);
  out += char(0);
  out += char(header.size() & 0xff);
  out += char(header.size() >> 8);
  return out + header;
}

/// The header of an .npy file (dtype, shape, order), read without the data: check shapes
/// before reading or allocating anything.
inline NpyHeader readNpyHeader(const std::string& path) { return detail::openNpy(path).header; }

/// Reads `path` as elements of T after checking that its shape is `shape`; a mismatch throws
/// ParseError naming the file, both shapes and `source` (where the expected shape comes from,
/// e.g. "meta.json").
template <class T>
std::vector<T> readNpyOfShape(const std::string& path, const std::vector<std::size_t>& shape, const std::string& source) {
  const NpyArray a = readNpy(path);
  if (a.shape != shape) {
    std::string want = "(";
    for (std::size_t d = 0; d < shape.size(); ++d) want += (d ? ", " : "") + std::to_string(shape[d]);
    want += shape.size() == 1 ? ",)" : ")";
    throw ParseError(path, -1, -1, "array of shape " + a.shapeString() + ", expected " + want + " (" + source + ")");
  }
  return a.toVector<T>();
}

/// Serialises elements (in the given order) with a version 1.0 header padded to 64 bytes.
template <class T>
std::string encodeNpy(const T* data, const std::vector<std::size_t>& shape, bool fortranOrder = false) {
  std::string out = npyHeaderBytes<T>(shape, fortranOrder);
  std::size_t n = 1;
  for (auto d : shape) n *= d;
  // Elements are copied as they are: the header says little-endian, as on every supported host.
  out.append(reinterpret_cast<const char*>(data), n * sizeof(T));
  return out;
}

/// Writes elements with an explicit shape (in the given storage order), atomically.
template <class T>
void writeNpy(const std::string& path, const T* data, const std::vector<std::size_t>& shape,
              bool fortranOrder = false) {
  const std::string head = npyHeaderBytes<T>(shape, fortranOrder);
  std::size_t n = 1;
  for (auto d : shape) n *= d;
  writeAtomically(path, [&](std::ostream& o) {
    o.write(head.data(), std::streamsize(head.size()));
    if (n) o.write(reinterpret_cast<const char*>(data), std::streamsize(n * sizeof(T)));
  });
}

/// Writes an Eigen matrix as a 2-D (rows x cols) array, or a compile-time vector as 1-D, in C
/// order; `storageOrder` writes a column-major matrix as a Fortran-order array instead, straight
/// from its memory (numpy loads both as the same matrix). Row-major storage is written as it is;
/// other expressions are streamed through a small buffer, never copied whole.
template <class Derived>
void writeNpy(const std::string& path, const Eigen::DenseBase<Derived>& m, bool storageOrder = false) {
  using T = typename Derived::Scalar;
  const bool vec = Derived::ColsAtCompileTime == 1 || Derived::RowsAtCompileTime == 1;
  const std::size_t rows = std::size_t(m.rows()), cols = std::size_t(m.cols());
  const std::vector<std::size_t> shape = vec ? std::vector<std::size_t>{rows * cols} : std::vector<std::size_t>{rows, cols};
  using Plain = typename Derived::PlainObject;
  constexpr bool direct = std::is_same<Derived, Plain>::value;
  if constexpr (direct) {
    const bool rowMajor = bool(Derived::IsRowMajor);
    if (vec || rowMajor || rows <= 1 || cols <= 1) return writeNpy(path, m.derived().data(), shape);
    if (storageOrder) return writeNpy(path, m.derived().data(), shape, true);
  }
  const std::string head = npyHeaderBytes<T>(shape, false);
  writeAtomically(path, [&](std::ostream& o) {
    o.write(head.data(), std::streamsize(head.size()));
    const std::size_t chunkRows = std::max<std::size_t>(1, (std::size_t(1) << 20) / std::max<std::size_t>(1, cols));
    Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> buf;
    for (std::size_t r0 = 0; r0 < rows; r0 += chunkRows) {
      const std::size_t w = std::min(chunkRows, rows - r0);
      buf = m.derived().middleRows(Eigen::Index(r0), Eigen::Index(w));
      o.write(reinterpret_cast<const char*>(buf.data()), std::streamsize(buf.size() * Eigen::Index(sizeof(T))));
    }
  });
}

}  // namespace morphage
