/// \file off.hpp
/// Geomview OFF with the `ST`, `C` and `N` prefixes (`OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`,
/// ...): vertex lines `x y z [nx ny nz] [r g b [a]] [s t]`, polygon lines `n i1 .. in [color]`
/// (fan-triangulated), `#` comments anywhere. Colors may be floats in [0, 1] or integers in
/// [0, 255] (a file with any color component above 1 is read as 0-255). Writer included.
///
/// Counts are checked against the size of the file before allocating; errors are
/// `morphage::ParseError` with the 1-based line.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/core/atomic_file.hpp"
#include "morphage/io/detail/text_scan.hpp"

namespace morphage {

namespace detail {

/// Line-by-line cursor that strips `#` comments and skips blank lines.
struct Lines {
  const char* p;
  const char* end;
  std::int64_t line = 0;
  const char* b = nullptr;  // current line, comment stripped
  const char* e = nullptr;
  bool next() {
    while (p < end) {
      ++line;
      const void* nl = std::memchr(p, '\n', std::size_t(end - p));
      const char* le = nl ? static_cast<const char*>(nl) : end;
      b = p;
      e = le;
      p = le < end ? le + 1 : end;
      const void* hash = std::memchr(b, '#', std::size_t(e - b));
      if (hash) e = static_cast<const char*>(hash);
      while (b < e && detail::isSpace(*b)) ++b;
      while (e > b && detail::isSpace(e[-1])) --e;
      if (b < e) return true;
    }
    return false;
  }
};

}  // namespace detail

/// Parses OFF text held in memory. `name` is used in error messages.
template <class Scalar = double>
TriangleMesh<Scalar> parseOFF(std::string_view text, const std::string& name = "<off>") {
  detail::Lines L{text.data(), text.data() + text.size()};
  auto fail = [&](const std::string& what) { return ParseError::atLine(name, L.line, what); };
  if (!L.next()) throw ParseError::atLine(name, 1, "empty file, expected an OFF header");
  // Header keyword: [ST][C][N]OFF, possibly followed by the counts on the same line.
  const char* q = L.b;
  bool st = false, c = false, n = false;
  if (L.e - q >= 2 && q[0] == 'S' && q[1] == 'T') { st = true; q += 2; }
  if (q < L.e && *q == 'C') { c = true; ++q; }
  if (q < L.e && *q == 'N') { n = true; ++q; }
  if (q < L.e && (*q == '4' || *q == 'n')) throw fail("4D / nD OFF files are not supported");
  if (L.e - q < 3 || std::memcmp(q, "OFF", 3) != 0 || (L.e - q > 3 && !detail::isSpace(q[3])))
    throw fail("not an OFF file (header '" + detail::excerpt(L.b, L.e) + "', expected [ST][C][N]OFF)");
  q += 3;
  while (q < L.e && detail::isSpace(*q)) ++q;
  if (q >= L.e) {
    if (!L.next()) throw fail("file ends before the vertex and face counts");
    q = L.b;
  }
  std::int64_t counts[3] = {0, 0, 0};
  int nc = 0;
  while (q < L.e && nc < 3) {
    const char* s = q;
    if (!detail::parseInt(q, L.e, counts[nc]) || (q < L.e && !detail::isSpace(*q)))
      throw fail("bad count '" + detail::excerpt(s, L.e) + "'");
    ++nc;
    while (q < L.e && detail::isSpace(*q)) ++q;
  }
  if (nc < 2) throw fail("expected vertex, face (and edge) counts");
  if (q < L.e) throw fail("extra values after the counts");
  const std::int64_t nv = counts[0], nf = counts[1];
  if (nv < 0 || nf < 0 || counts[2] < 0) throw fail("negative count");
  // Each vertex line needs at least 6 bytes ("0 0 0\n"), each face line 8 ("3 0 0 0\n").
  const std::uint64_t left = std::uint64_t(L.end - L.p);
  if (std::uint64_t(nv) > left / 6 + 1 || std::uint64_t(nf) > left / 8 + 1 ||
      std::uint64_t(nv) * 6 + std::uint64_t(nf) * 8 > left + 16)
    throw fail("counts " + std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces cannot fit in the " +
               std::to_string(left) + " bytes that follow");

  TriangleMesh<Scalar> m;
  m.vertices.resize(Eigen::Index(nv), 3);
  if (n) m.normals.resize(Eigen::Index(nv), 3);
  if (c) m.colors.resize(Eigen::Index(nv), 3);
  if (st) m.uvs.resize(Eigen::Index(nv), 2);
  double maxColor = 0;
  double vals[16];
  auto numbers = [&](const char* what) {
    int k = 0;
    const char* r = L.b;
    while (r < L.e) {
      if (k == 16) throw fail(std::string("too many values on a ") + what + " line");
      const char* s = r;
      if (!detail::parseDouble(r, L.e, vals[k]) || (r < L.e && !detail::isSpace(*r)))
        throw fail("bad number '" + detail::excerpt(s, L.e) + "'");
      if (!std::isfinite(vals[k])) throw fail(std::string("non-finite value on a ") + what + " line");
      if (std::abs(vals[k]) > double(std::numeric_limits<Scalar>::max()))
        throw fail(std::string("value on a ") + what + " line out of range for the mesh's scalar type");
      ++k;
      while (r < L.e && detail::isSpace(*r)) ++r;
    }
    return k;
  };
  const int base = 3 + (n ? 3 : 0);
  for (std::int64_t i = 0; i < nv; ++i) {
    if (!L.next()) throw fail("file ends after " + std::to_string(i) + " of " + std::to_string(nv) + " vertices");
    const int k = numbers("vertex");
    const int expectMin = base + (c ? 3 : 0) + (st ? 2 : 0);
    const int expectMax = base + (c ? 4 : 0) + (st ? 2 : 0);
    if (k < expectMin || k > expectMax)
      throw fail("vertex line has " + std::to_string(k) + " values, expected " + std::to_string(expectMin) +
                 (expectMax != expectMin ? " or " + std::to_string(expectMax) : std::string()));
    const Eigen::Index r = Eigen::Index(i);
    for (int j = 0; j < 3; ++j) m.vertices(r, j) = Scalar(vals[j]);
    if (n)
      for (int j = 0; j < 3; ++j) m.normals(r, j) = Scalar(vals[3 + j]);
    if (c) {
      for (int j = 0; j < 3; ++j) {
        if (vals[base + j] < 0) throw fail("negative color component");
        maxColor = std::max(maxColor, vals[base + j]);
        m.colors(r, j) = Scalar(vals[base + j]);
      }
    }
    if (st) {
      const int o = k - 2;
      m.uvs(r, 0) = Scalar(vals[o]);
      m.uvs(r, 1) = Scalar(vals[o + 1]);
    }
  }
  if (c && maxColor > 1.0) {
    if (maxColor > 255.0) throw ParseError::atLine(name, L.line, "color component above 255");
    m.colors /= Scalar(255);
  }
  std::vector<std::int32_t> tris;
  tris.reserve(std::size_t(nf) * 3);
  for (std::int64_t f = 0; f < nf; ++f) {
    if (!L.next()) throw fail("file ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
    const char* r = L.b;
    std::int64_t cnt = 0;
    if (!detail::parseInt(r, L.e, cnt) || (r < L.e && !detail::isSpace(*r)))
      throw fail("bad face vertex count '" + detail::excerpt(L.b, L.e) + "'");
    if (cnt < 3) throw fail("face with " + std::to_string(cnt) + " vertices, expected at least 3");
    if (cnt > (L.e - r) / 2 + 1) throw fail("face claims " + std::to_string(cnt) + " vertices, the line is too short");
    const std::size_t first = tris.size();
    std::int32_t i0 = 0, prev = 0;
    for (std::int64_t k = 0; k < cnt; ++k) {
      while (r < L.e && detail::isSpace(*r)) ++r;
      std::int64_t idx = 0;
      const char* s = r;
      if (!detail::parseInt(r, L.e, idx) || (r < L.e && !detail::isSpace(*r)))
        throw fail(r >= L.e && s >= L.e ? "face line has fewer indices than its count"
                                        : "bad vertex index '" + detail::excerpt(s, L.e) + "'");
      if (idx < 0 || idx >= nv)
        throw fail("face references vertex " + std::to_string(idx) + " of " + std::to_string(nv));
      const std::int32_t v = std::int32_t(idx);
      if (k == 0) i0 = v;
      else if (k >= 2) {
        tris.push_back(i0);
        tris.push_back(prev);
        tris.push_back(v);
      }
      prev = v;
    }
    (void)first;
    if (tris.size() / 3 > std::size_t(std::numeric_limits<std::int32_t>::max())) throw fail("more than 2^31 triangles");
    // anything after the indices is a face color: ignored
  }
  m.faces = Eigen::Map<const Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>>(
      tris.data(), Eigen::Index(tris.size() / 3), 3);
  return m;
}

/// Reads an OFF file. Throws IOError or ParseError.
template <class Scalar = double>
TriangleMesh<Scalar> readOFF(const std::string& path) {
  return parseOFF<Scalar>(readFileBytes(path), path);
}

/// OFF text for a mesh: the header prefix follows what the mesh holds (`ST` per-vertex UVs,
/// `C` colors as floats in [0, 1] with alpha 1, `N` normals). Per-corner UVs cannot be stored.
template <class Scalar>
std::string encodeOFF(const TriangleMesh<Scalar>& m) {
  m.validate("writeOFF");
  const bool st = m.hasPerVertexUVs(), c = m.hasColors(), n = m.hasNormals();
  std::string s;
  s.reserve(std::size_t(m.vertices.rows()) * 40 + std::size_t(m.faces.rows()) * 24);
  if (st) s += "ST";
  if (c) s += "C";
  if (n) s += "N";
  s += "OFF\n# written by morphage\n";
  appendInteger(s, m.vertices.rows());
  s += ' ';
  appendInteger(s, m.faces.rows());
  s += " 0\n";
  for (Eigen::Index i = 0; i < m.vertices.rows(); ++i) {
    for (int k = 0; k < 3; ++k) { if (k) s += ' '; appendShortest(s, m.vertices(i, k)); }
    if (n) for (int k = 0; k < 3; ++k) { s += ' '; appendShortest(s, m.normals(i, k)); }
    if (c) {
      for (int k = 0; k < 3; ++k) { s += ' '; appendShortest(s, std::min(Scalar(1), std::max(Scalar(0), m.colors(i, k)))); }
      s += " 1";
    }
    if (st) for (int k = 0; k < 2; ++k) { s += ' '; appendShortest(s, m.uvs(i, k)); }
    s += '\n';
  }
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    s += '3';
    for (int k = 0; k < 3; ++k) { s += ' '; appendInteger(s, m.faces(f, k)); }
    s += '\n';
  }
  return s;
}

/// Writes a mesh as OFF, atomically.
template <class Scalar>
void writeOFF(const std::string& path, const TriangleMesh<Scalar>& m) {
  const std::string text = encodeOFF(m);
  writeAtomically(path, [&](std::ostream& o) { o.write(text.data(), std::streamsize(text.size())); });
}

}  // namespace morphage
