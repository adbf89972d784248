/// \file ply.hpp
/// Stanford PLY, ascii, binary_little_endian and binary_big_endian. Read: vertex `x y z`,
/// `nx ny nz`, `red green blue` (uchar, ushort or float), texture coordinates `u v`, `s t`,
/// `texture_u texture_v` or `texture_s texture_t`; face `vertex_indices` / `vertex_index`
/// lists of any integer types (polygons are fan-triangulated) and the per-corner `texcoord`
/// list MeshLab writes. Other elements and properties are skipped. Write: binary little
/// endian (default) or ascii.
///
/// Every count in the header is checked against the bytes the file still holds before
/// anything is allocated. Errors are `morphage::ParseError` with the line (header and ascii
/// body) or the byte offset (binary body).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/core/atomic_file.hpp"
#include "morphage/io/detail/text_scan.hpp"

namespace morphage {

/// PLY body encodings.
enum class PlyFormat { Ascii, BinaryLittleEndian, BinaryBigEndian };

/// Options of the PLY writer.
struct PlyWriteOptions {
  PlyFormat format = PlyFormat::BinaryLittleEndian;
  bool writeUVs = true;      ///< texture_u/texture_v per vertex, or a face texcoord list
  bool writeNormals = true;  ///< nx ny nz
  bool writeColors = true;   ///< red green blue as uchar
};

namespace detail {

enum class Type { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64, Invalid };

inline Type typeFromName(const std::string& s) {
  if (s == "char" || s == "int8") return Type::Int8;
  if (s == "uchar" || s == "uint8") return Type::UInt8;
  if (s == "short" || s == "int16") return Type::Int16;
  if (s == "ushort" || s == "uint16") return Type::UInt16;
  if (s == "int" || s == "int32") return Type::Int32;
  if (s == "uint" || s == "uint32") return Type::UInt32;
  if (s == "float" || s == "float32") return Type::Float32;
  if (s == "double" || s == "float64") return Type::Float64;
  return Type::Invalid;
}
inline std::size_t typeSize(Type t) {
  switch (t) {
    case Type::Int8: case Type::UInt8: return 1;
    case Type::Int16: case Type::UInt16: return 2;
    case Type::Int32: case Type::UInt32: case Type::Float32: return 4;
    case Type::Float64: return 8;
    default: return 0;
  }
}
inline bool isIntegral(Type t) { return t != Type::Float32 && t != Type::Float64; }

/// What a vertex or face property means to the mesh.
enum class Role { None, X, Y, Z, NX, NY, NZ, R, G, B, U, V, FaceIndices, FaceTexcoord };

struct Property {
  std::string name;
  Type type = Type::Invalid;
  bool isList = false;
  Type countType = Type::Invalid;
  Role role = Role::None;
};
struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
  std::int64_t line = 0;  // header line that declared it
};

inline std::vector<std::string> splitWords(const char* b, const char* e) {
  std::vector<std::string> w;
  while (b < e) {
    while (b < e && detail::isSpace(*b)) ++b;
    const char* s = b;
    while (b < e && !detail::isSpace(*b)) ++b;
    if (b > s) w.emplace_back(s, b);
  }
  return w;
}

inline Role vertexRole(const std::string& n) {
  if (n == "x") return Role::X;
  if (n == "y") return Role::Y;
  if (n == "z") return Role::Z;
  if (n == "nx") return Role::NX;
  if (n == "ny") return Role::NY;
  if (n == "nz") return Role::NZ;
  if (n == "red" || n == "diffuse_red" || n == "r") return Role::R;
  if (n == "green" || n == "diffuse_green" || n == "g") return Role::G;
  if (n == "blue" || n == "diffuse_blue" || n == "b") return Role::B;
  if (n == "u" || n == "s" || n == "texture_u" || n == "texture_s") return Role::U;
  if (n == "v" || n == "t" || n == "texture_v" || n == "texture_t") return Role::V;
  return Role::None;
}

/// Reads values from the body, ascii or binary, with bounds checks and positions.
class Reader {
public:
  Reader(std::string_view body, std::size_t bodyOffset, std::int64_t bodyLine, PlyFormat fmt, const std::string& name)
      : p_(body.data()), b_(body.data()), e_(body.data() + body.size()), off_(bodyOffset), line_(bodyLine),
        fmt_(fmt), name_(name) {}

  std::size_t remaining() const { return std::size_t(e_ - p_); }

  ParseError fail(const std::string& what) const {
    if (fmt_ == PlyFormat::Ascii) return ParseError::atLine(name_, line_, what);
    return ParseError::atByte(name_, std::int64_t(off_ + std::size_t(p_ - b_)), what);
  }

  /// Next value as double (floats) or exact integer in a double (integers up to 2^53).
  double value(Type t) {
    if (fmt_ == PlyFormat::Ascii) return asciiValue(t);
    const std::size_t n = typeSize(t);
    if (remaining() < n) throw fail("file ends inside element data (" + std::to_string(n) + "-byte value expected)");
    unsigned char buf[8];
    std::memcpy(buf, p_, n);
    if ((fmt_ == PlyFormat::BinaryBigEndian) != bigEndianHost())
      for (std::size_t i = 0; i < n / 2; ++i) std::swap(buf[i], buf[n - 1 - i]);
    p_ += n;
    switch (t) {
      case Type::Int8: { std::int8_t v; std::memcpy(&v, buf, 1); return double(v); }
      case Type::UInt8: return double(buf[0]);
      case Type::Int16: { std::int16_t v; std::memcpy(&v, buf, 2); return double(v); }
      case Type::UInt16: { std::uint16_t v; std::memcpy(&v, buf, 2); return double(v); }
      case Type::Int32: { std::int32_t v; std::memcpy(&v, buf, 4); return double(v); }
      case Type::UInt32: { std::uint32_t v; std::memcpy(&v, buf, 4); return double(v); }
      case Type::Float32: { float v; std::memcpy(&v, buf, 4); return double(v); }
      case Type::Float64: { double v; std::memcpy(&v, buf, 8); return v; }
      default: break;
    }
    throw fail("invalid property type");
  }
  /// Skips `count` values of type t (binary: without decoding).
  void skip(Type t, std::uint64_t count) {
    if (fmt_ == PlyFormat::Ascii) {
      for (std::uint64_t i = 0; i < count; ++i) asciiValue(t);
      return;
    }
    const std::size_t n = typeSize(t);
    if (count > remaining() / n) throw fail("file ends inside element data (list of " + std::to_string(count) + " values)");
    p_ += count * n;
  }
  /// Ascii bodies: elements are one per line; moves to the start of the next line.
  void endElement() {
    if (fmt_ != PlyFormat::Ascii) return;
    while (p_ < e_ && detail::isSpace(*p_)) ++p_;
    if (p_ < e_ && *p_ != '\n') throw fail("extra values at the end of an element line");
    if (p_ < e_) { ++p_; ++line_; }
  }
  void skipBlankLines() {
    if (fmt_ != PlyFormat::Ascii) return;
    while (p_ < e_) {
      const char* q = p_;
      while (q < e_ && detail::isSpace(*q)) ++q;
      if (q < e_ && *q == '\n') { p_ = q + 1; ++line_; }
      else break;
    }
  }

private:
  static bool bigEndianHost() {
    const std::uint16_t one = 1;
    unsigned char c;
    std::memcpy(&c, &one, 1);
    return c == 0;
  }
  double asciiValue(Type t) {
    while (p_ < e_ && detail::isSpace(*p_)) ++p_;
    if (p_ >= e_ || *p_ == '\n') throw fail("element line ends early (another value expected)");
    const char* s = p_;
    double v = 0;
    if (!detail::parseDouble(p_, e_, v) || (p_ < e_ && !detail::isSpace(*p_) && *p_ != '\n'))
      throw fail("bad number '" + detail::excerpt(s, e_) + "'");
    if (!std::isfinite(v)) throw fail("non-finite value");
    if (isIntegral(t) && v != std::floor(v)) throw fail("integer property holds '" + detail::excerpt(s, e_) + "'");
    return v;
  }
  const char* p_;
  const char* b_;
  const char* e_;
  std::size_t off_;
  std::int64_t line_;
  PlyFormat fmt_;
  const std::string& name_;
};

}  // namespace detail

/// Parses PLY data held in memory. `name` is used in error messages.
template <class Scalar = double>
TriangleMesh<Scalar> parsePLY(std::string_view data, const std::string& name = "<ply>") {
  using namespace detail;
  // ---- header
  std::size_t pos = 0;
  std::int64_t line = 0;
  auto nextLine = [&](std::string_view& out) {
    if (pos >= data.size()) return false;
    const std::size_t nl = data.find('\n', pos);
    const std::size_t end = nl == std::string_view::npos ? data.size() : nl;
    out = data.substr(pos, end - pos);
    if (!out.empty() && out.back() == '\r') out.remove_suffix(1);
    pos = nl == std::string_view::npos ? data.size() : nl + 1;
    ++line;
    return true;
  };
  auto fail = [&](const std::string& what) { return ParseError::atLine(name, line, what); };
  std::string_view l;
  if (!nextLine(l) || l != "ply") {
    line = 1;
    throw fail("not a PLY file (first line is not 'ply')");
  }
  PlyFormat fmt = PlyFormat::Ascii;
  std::string textureFile;
  bool haveFormat = false, haveEnd = false;
  std::vector<Element> elements;
  while (nextLine(l)) {
    const auto w = splitWords(l.data(), l.data() + l.size());
    if (w.empty()) continue;
    if (w[0] == "comment" && w.size() >= 3 && w[1] == "TextureFile") {
      // The texture convention of Meshlab and Blender: "comment TextureFile name" (the rest of the
      // line, spaces included).
      const std::string_view rest = l.substr(l.find("TextureFile") + 11);
      const std::size_t b = rest.find_first_not_of(" \t");
      textureFile = b == std::string_view::npos ? std::string() : std::string(rest.substr(b));
      while (!textureFile.empty() && (textureFile.back() == ' ' || textureFile.back() == '\r')) textureFile.pop_back();
      continue;
    }
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") { haveEnd = true; break; }
    if (w[0] == "format") {
      if (w.size() != 3) throw fail("format line needs 2 words");
      if (w[1] == "ascii") fmt = PlyFormat::Ascii;
      else if (w[1] == "binary_little_endian") fmt = PlyFormat::BinaryLittleEndian;
      else if (w[1] == "binary_big_endian") fmt = PlyFormat::BinaryBigEndian;
      else throw fail("unknown format '" + w[1] + "'");
      if (w[2] != "1.0" && w[2] != "1") throw fail("unsupported PLY version " + w[2]);
      haveFormat = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) throw fail("element line needs a name and a count");
      Element el;
      el.name = w[1];
      el.line = line;
      const char* s = w[2].data();
      std::int64_t c = 0;
      if (!detail::parseInt(s, w[2].data() + w[2].size(), c) || s != w[2].data() + w[2].size() || c < 0)
        throw fail("bad element count '" + w[2] + "'");
      if (c > std::numeric_limits<std::int32_t>::max()) throw fail("element count " + w[2] + " exceeds 2^31-1");
      el.count = std::uint64_t(c);
      elements.push_back(std::move(el));
    } else if (w[0] == "property") {
      if (elements.empty()) throw fail("property before any element");
      Property pr;
      if (w.size() >= 2 && w[1] == "list") {
        if (w.size() != 5) throw fail("list property needs a count type, a value type and a name");
        pr.isList = true;
        pr.countType = typeFromName(w[2]);
        pr.type = typeFromName(w[3]);
        pr.name = w[4];
        if (pr.countType == Type::Invalid || !isIntegral(pr.countType)) throw fail("bad list count type '" + w[2] + "'");
      } else {
        if (w.size() != 3) throw fail("property line needs a type and a name");
        pr.type = typeFromName(w[1]);
        pr.name = w[2];
      }
      if (pr.type == Type::Invalid) throw fail("unknown property type in '" + std::string(l) + "'");
      Element& el = elements.back();
      if (el.name == "vertex" && !pr.isList) pr.role = vertexRole(pr.name);
      if (el.name == "face" && pr.isList && (pr.name == "vertex_indices" || pr.name == "vertex_index")) {
        if (!isIntegral(pr.type)) throw fail("face indices must be integers");
        pr.role = Role::FaceIndices;
      }
      if (el.name == "face" && pr.isList && pr.name == "texcoord") pr.role = Role::FaceTexcoord;
      el.props.push_back(pr);
    } else {
      throw fail("unknown header line '" + detail::excerpt(l.data(), l.data() + l.size(), 32) + "'");
    }
  }
  if (!haveEnd) throw fail("header has no end_header");
  if (!haveFormat) throw fail("header has no format line");

  // ---- counts against the file size, before allocating anything
  const std::size_t bodyBytes = data.size() - pos;
  std::uint64_t minBytes = 0;
  std::uint64_t nv = 0, nfDeclared = 0;
  const Element* vertexEl = nullptr;
  for (const Element& el : elements) {
    std::uint64_t per = 0;
    for (const Property& pr : el.props) {
      // a face list holds at least 3 indices; any other list may be empty
      const bool faceList = el.name == "face" && pr.isList &&
                            (pr.name == "vertex_indices" || pr.name == "vertex_index");
      if (fmt == PlyFormat::Ascii) per += faceList ? 8 : 2;  // a digit and a separator each
      else per += pr.isList ? typeSize(pr.countType) + (faceList ? 3 * typeSize(pr.type) : 0) : typeSize(pr.type);
    }
    if (per > 0 && el.count > (bodyBytes + 2) / per + 1) {
      line = el.line;
      throw fail("element '" + el.name + "' claims " + std::to_string(el.count) + " entries of at least " +
                 std::to_string(per) + " bytes, but the body holds only " + std::to_string(bodyBytes) + " bytes");
    }
    minBytes += per * el.count;
    if (el.name == "vertex") {
      if (vertexEl) { line = el.line; throw fail("second vertex element"); }
      vertexEl = &el;
      nv = el.count;
    }
    if (el.name == "face") nfDeclared += el.count;
  }
  if (minBytes > bodyBytes + 2) {
    throw ParseError::atByte(name, std::int64_t(pos), "the header's elements need at least " + std::to_string(minBytes) +
                                                          " bytes, the body holds " + std::to_string(bodyBytes));
  }
  if (!vertexEl) throw fail("no vertex element");
  bool hasXYZ[3] = {false, false, false}, hasN = false, hasC = false, hasU = false, hasV = false;
  for (const Property& pr : vertexEl->props) {
    if (pr.role == Role::X) hasXYZ[0] = true;
    if (pr.role == Role::Y) hasXYZ[1] = true;
    if (pr.role == Role::Z) hasXYZ[2] = true;
    hasN |= pr.role == Role::NX;
    hasC |= pr.role == Role::R;
    hasU |= pr.role == Role::U;
    hasV |= pr.role == Role::V;
  }
  if (!hasXYZ[0] || !hasXYZ[1] || !hasXYZ[2]) {
    line = vertexEl->line;
    throw fail("vertex element lacks x, y or z");
  }

  TriangleMesh<Scalar> m;
  m.textureFile = textureFile;
  const Eigen::Index V = Eigen::Index(nv);
  m.vertices.setZero(V, 3);
  if (hasN) m.normals.setZero(V, 3);
  if (hasC) m.colors.setZero(V, 3);
  const bool vertexUV = hasU && hasV;
  if (vertexUV) m.uvs.setZero(V, 2);
  std::vector<std::int32_t> tris;
  std::vector<double> cornerUV;  // per-corner texcoords (face texcoord list)
  bool anyCornerUV = false;
  tris.reserve(std::size_t(std::min<std::uint64_t>(nfDeclared * 3, std::uint64_t(1) << 28)));

  Reader rd(data.substr(pos), pos, line + 1, fmt, name);
  std::vector<std::int64_t> poly;
  std::vector<double> polyUV;
  for (const Element& el : elements) {
    const bool isVertex = &el == vertexEl;
    const bool isFace = el.name == "face";
    if (el.props.empty()) continue;  // nothing stored, nothing to read
    for (std::uint64_t i = 0; i < el.count; ++i) {
      rd.skipBlankLines();
      for (const Property& pr : el.props) {
        if (pr.isList) {
          const double cnt = rd.value(pr.countType);
          if (cnt < 0) throw rd.fail("negative list length " + std::to_string(std::int64_t(cnt)));
          const std::uint64_t n = std::uint64_t(cnt);
          if (isFace && pr.role == Role::FaceIndices) {
            if (n < 3) throw rd.fail("face " + std::to_string(i) + " has " + std::to_string(n) + " vertices, expected at least 3");
            if (fmt != PlyFormat::Ascii && n > rd.remaining() / typeSize(pr.type))
              throw rd.fail("file ends inside face " + std::to_string(i));
            poly.clear();
            for (std::uint64_t k = 0; k < n; ++k) {
              const double idx = rd.value(pr.type);
              if (idx < 0 || idx >= double(nv))
                throw rd.fail("face " + std::to_string(i) + " references vertex " + std::to_string(std::int64_t(idx)) +
                              " of " + std::to_string(nv));
              poly.push_back(std::int64_t(idx));
            }
            if (tris.size() / 3 + n - 2 > std::size_t(std::numeric_limits<std::int32_t>::max()))
              throw rd.fail("more than 2^31 triangles");
            for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
              tris.push_back(std::int32_t(poly[0]));
              tris.push_back(std::int32_t(poly[k]));
              tris.push_back(std::int32_t(poly[k + 1]));
            }
          } else if (isFace && pr.role == Role::FaceTexcoord) {
            if (fmt != PlyFormat::Ascii && n > rd.remaining() / typeSize(pr.type))
              throw rd.fail("file ends inside face " + std::to_string(i));
            polyUV.clear();
            for (std::uint64_t k = 0; k < n; ++k) {
              const double t = rd.value(pr.type);
              if (!std::isfinite(t) || std::abs(t) > double(std::numeric_limits<Scalar>::max()))
                throw rd.fail("non-finite texture coordinate");
              polyUV.push_back(t);
            }
            anyCornerUV = anyCornerUV || n > 0;
          } else {
            rd.skip(pr.type, n);
          }
          continue;
        }
        const double x = rd.value(pr.type);
        if (!isVertex || pr.role == Role::None) continue;
        if (!std::isfinite(x)) throw rd.fail("non-finite " + pr.name + " of vertex " + std::to_string(i));
        if (std::abs(x) > double(std::numeric_limits<Scalar>::max()))
          throw rd.fail(pr.name + " of vertex " + std::to_string(i) + " out of range for the mesh's scalar type");
        const Eigen::Index r = Eigen::Index(i);
        double colorScale = 1.0;
        if (pr.type == Type::UInt8) colorScale = 1.0 / 255.0;
        else if (pr.type == Type::UInt16) colorScale = 1.0 / 65535.0;
        switch (pr.role) {
          case Role::X: m.vertices(r, 0) = Scalar(x); break;
          case Role::Y: m.vertices(r, 1) = Scalar(x); break;
          case Role::Z: m.vertices(r, 2) = Scalar(x); break;
          case Role::NX: if (hasN) m.normals(r, 0) = Scalar(x); break;
          case Role::NY: if (hasN) m.normals(r, 1) = Scalar(x); break;
          case Role::NZ: if (hasN) m.normals(r, 2) = Scalar(x); break;
          case Role::R: if (hasC) m.colors(r, 0) = Scalar(x * colorScale); break;
          case Role::G: if (hasC) m.colors(r, 1) = Scalar(x * colorScale); break;
          case Role::B: if (hasC) m.colors(r, 2) = Scalar(x * colorScale); break;
          case Role::U: if (vertexUV) m.uvs(r, 0) = Scalar(x); break;
          case Role::V: if (vertexUV) m.uvs(r, 1) = Scalar(x); break;
          default: break;
        }
      }
      if (isFace && anyCornerUV) {
        // texcoord lists hold 2 values per polygon corner; triangulate them like the corners
        if (polyUV.size() != 2 * poly.size())
          throw rd.fail("face " + std::to_string(i) + " texcoord list has " + std::to_string(polyUV.size()) +
                        " values for " + std::to_string(poly.size()) + " corners");
        if (cornerUV.size() < (tris.size() - 3 * (poly.size() - 2)) * 2)
          throw rd.fail("texcoord lists missing on earlier faces");
        for (std::size_t k = 1; k + 1 < poly.size(); ++k)
          for (std::size_t c : {std::size_t(0), k, k + 1}) {
            cornerUV.push_back(polyUV[2 * c]);
            cornerUV.push_back(polyUV[2 * c + 1]);
          }
        polyUV.clear();
      }
      rd.endElement();
    }
  }
  const Eigen::Index F = Eigen::Index(tris.size() / 3);
  m.faces = Eigen::Map<const Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>>(tris.data(), F, 3);
  if (anyCornerUV && !vertexUV) {
    if (cornerUV.size() != tris.size() * 2) throw rd.fail("texcoord lists missing on some faces");
    m.uvs = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>(cornerUV.data(), F * 3, 2)
                .template cast<Scalar>();
    m.uvFaces.resize(F, 3);
    for (Eigen::Index f = 0; f < F; ++f)
      for (int k = 0; k < 3; ++k) m.uvFaces(f, k) = std::int32_t(3 * f + k);
  }
  return m;
}

/// Reads a PLY file. A relative `comment TextureFile` name is taken relative to the file's folder
/// (as OBJ's map_Kd is). Throws IOError or ParseError.
template <class Scalar = double>
TriangleMesh<Scalar> readPLY(const std::string& path) {
  TriangleMesh<Scalar> m = parsePLY<Scalar>(readFileBytes(path), path);
  if (!m.textureFile.empty() && !detail::isAbsolute(m.textureFile)) m.textureFile = detail::directoryOf(path) + m.textureFile;
  return m;
}

/// PLY bytes for a mesh: float or double positions (as Scalar), optional normals, uchar
/// colors, per-vertex `texture_u texture_v` or a per-face `texcoord` list, uchar/int faces.
template <class Scalar>
std::string encodePLY(const TriangleMesh<Scalar>& m, const PlyWriteOptions& options = {}) {
  m.validate("writePLY");
  const bool ascii = options.format == PlyFormat::Ascii;
  const bool big = options.format == PlyFormat::BinaryBigEndian;
  const bool nrm = options.writeNormals && m.hasNormals();
  const bool col = options.writeColors && m.hasColors();
  const bool vuv = options.writeUVs && m.hasUVs() && m.uvFaces.rows() == 0;
  const bool fuv = options.writeUVs && m.hasUVs() && m.uvFaces.rows() > 0;
  const char* st = std::is_same<Scalar, float>::value ? "float" : "double";
  std::string s = "ply\nformat ";
  s += ascii ? "ascii" : big ? "binary_big_endian" : "binary_little_endian";
  s += " 1.0\ncomment written by morphage\n";
  if (!m.textureFile.empty()) {
    if (m.textureFile.find_first_of("\r\n") != std::string::npos)
      throw InvalidArgument("writePLY: the texture file name contains a line break");
    s += "comment TextureFile " + m.textureFile + "\n";
  }
  s += "element vertex " + std::to_string(m.vertices.rows()) + "\n";
  for (const char* n : {"x", "y", "z"}) s += std::string("property ") + st + " " + n + "\n";
  if (nrm) for (const char* n : {"nx", "ny", "nz"}) s += std::string("property ") + st + " " + n + "\n";
  if (col) for (const char* n : {"red", "green", "blue"}) s += std::string("property uchar ") + n + "\n";
  if (vuv) for (const char* n : {"texture_u", "texture_v"}) s += std::string("property ") + st + " " + n + "\n";
  s += "element face " + std::to_string(m.faces.rows()) + "\nproperty list uchar int vertex_indices\n";
  if (fuv) s += std::string("property list uchar ") + st + " texcoord\n";
  s += "end_header\n";

  const std::uint16_t one = 1;
  unsigned char firstByte;
  std::memcpy(&firstByte, &one, 1);
  const bool hostBig = firstByte == 0;
  const bool doSwap = !ascii && (big != hostBig);
  auto putBin = [&](const void* v, std::size_t n) {
    unsigned char b[8];
    std::memcpy(b, v, n);
    if (doSwap)
      for (std::size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    s.append(reinterpret_cast<const char*>(b), n);
  };
  auto putScalar = [&](Scalar v, bool& first) {
    if (ascii) {
      if (!first) s += ' ';
      appendShortest(s, v);
    } else {
      putBin(&v, sizeof(Scalar));
    }
    first = false;
  };
  auto putUChar = [&](unsigned v, bool& first) {
    if (ascii) {
      if (!first) s += ' ';
      appendInteger(s, v);
    } else {
      const unsigned char c = (unsigned char)v;
      s.push_back(char(c));
    }
    first = false;
  };
  auto putInt = [&](std::int32_t v, bool& first) {
    if (ascii) {
      if (!first) s += ' ';
      appendInteger(s, v);
    } else {
      putBin(&v, 4);
    }
    first = false;
  };
  for (Eigen::Index i = 0; i < m.vertices.rows(); ++i) {
    bool first = true;
    for (int k = 0; k < 3; ++k) putScalar(m.vertices(i, k), first);
    if (nrm) for (int k = 0; k < 3; ++k) putScalar(m.normals(i, k), first);
    if (col)
      for (int k = 0; k < 3; ++k) {
        const double c = std::min(1.0, std::max(0.0, double(m.colors(i, k))));
        putUChar(unsigned(std::lround(c * 255.0)), first);
      }
    if (vuv) for (int k = 0; k < 2; ++k) putScalar(m.uvs(i, k), first);
    if (ascii) s += '\n';
  }
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    bool first = true;
    putUChar(3, first);
    for (int k = 0; k < 3; ++k) putInt(m.faces(f, k), first);
    if (fuv) {
      putUChar(6, first);
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 2; ++c) putScalar(m.uvs(m.uvFaces(f, k), c), first);
    }
    if (ascii) s += '\n';
  }
  return s;
}

/// Writes a mesh as PLY (binary little endian unless options say otherwise), atomically.
template <class Scalar>
void writePLY(const std::string& path, const TriangleMesh<Scalar>& m, const PlyWriteOptions& options = {}) {
  // The texture as seen from the PLY's folder: relative to it when inside it, else absolute.
  TriangleMesh<Scalar> named = m;
  const std::string dir = detail::directoryOf(path);
  std::string& tex = named.textureFile;
  if (!tex.empty() && !dir.empty() && tex.compare(0, dir.size(), dir) == 0) tex = tex.substr(dir.size());
  else if (!tex.empty() && !dir.empty() && !detail::isAbsolute(tex)) {
    std::error_code ec;
    const auto absolute = std::filesystem::absolute(tex, ec);
    if (!ec) tex = absolute.string();
  }
  const std::string bytes = encodePLY(named, options);
  writeAtomically(path, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
}

}  // namespace morphage
