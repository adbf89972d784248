/// \file obj.hpp
/// Wavefront OBJ: read `v` (optionally with `r g b` colors), `vt`, `vn` and polygon `f` records
/// with `v`, `v/vt`, `v//vn` and `v/vt/vn` corners and negative (relative) indices; polygons are
/// fan-triangulated. `mtllib` + `usemtl` + `map_Kd` name the texture. Write with `vt` and `vn`.
///
/// The reader parses a memory buffer in one pass (no streams), so it is fast (see
/// benchmarks/io.cpp) and fuzzable. Every index is checked as it is read; errors are
/// `morphage::ParseError` with the 1-based line.
///
/// Mapping to TriangleMesh: texture coordinates are stored per vertex when every vertex is
/// used with one `vt` only, otherwise per corner (`uvs` = all `vt`, `uvFaces`); corners
/// without a `vt` in a file that has some get an extra (0, 0) coordinate. Normals are per
/// vertex: the normalised mean of the `vn` its corners use (exactly the file's normal when it
/// is consistent); vertices no corner gives a normal to get (0, 0, 0). Colors are kept when
/// every vertex has `v x y z r g b`.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <system_error>
#include <string_view>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/core/atomic_file.hpp"
#include "morphage/io/detail/text_scan.hpp"

namespace morphage {

/// Options of the OBJ reader.
struct ObjReadOptions {
  /// Folder `mtllib` names are resolved against (readOBJ sets the OBJ's folder). Empty with
  /// parseOBJ: the material library is not opened and `textureFile` stays empty.
  std::string baseDir;
  /// Read the material library named by `mtllib` to find the texture (`map_Kd`); a missing or
  /// unreadable library is not an error (the texture stays empty).
  bool readMaterials = true;
};

/// Options of the OBJ writer.
struct ObjWriteOptions {
  bool writeUVs = true;      ///< `vt` records when the mesh has UVs
  bool writeNormals = true;  ///< `vn` records when the mesh has normals
  bool writeColors = true;   ///< `v x y z r g b` when the mesh has colors
};

namespace detail {

using detail::isSpace;

inline const char* skipSpaces(const char* p, const char* e) {
  while (p < e && isSpace(*p)) ++p;
  return p;
}
inline const char* lineEnd(const char* p, const char* e) {
  const void* nl = std::memchr(p, '\n', std::size_t(e - p));
  return nl ? static_cast<const char*>(nl) : e;
}
inline bool keyword(const char* q, const char* le, const char* kw) {
  const std::size_t n = std::strlen(kw);
  return std::size_t(le - q) >= n && std::memcmp(q, kw, n) == 0 && (std::size_t(le - q) == n || isSpace(q[n]));
}
inline std::string restOfLine(const char* q, const char* le) {
  q = skipSpaces(q, le);
  const char* t = le;
  while (t > q && (isSpace(t[-1]))) --t;
  return std::string(q, t);
}

/// Upper-bound record counts from a cheap first pass (keyword at the start of each line).
struct ObjCounts {
  std::size_t v = 0, vt = 0, vn = 0, tri = 0;
  void count(const char* p, const char* end) {
    while (p < end) {
      const char* le = lineEnd(p, end);
      const char* q = skipSpaces(p, le);
      if (le - q >= 2) {
        if (q[0] == 'v') {
          if (isSpace(q[1])) ++v;
          else if (le - q >= 3 && isSpace(q[2])) {
            if (q[1] == 't') ++vt;
            else if (q[1] == 'n') ++vn;
          }
        } else if (q[0] == 'f' && isSpace(q[1])) {
          std::size_t corners = 0;
          bool inTok = false;
          for (const char* r = q + 1; r < le && *r != '#'; ++r) {
            const bool sp = isSpace(*r);
            if (!sp && !inTok) ++corners;
            inTok = !sp;
          }
          if (corners >= 3) tri += corners - 2;
        }
      }
      p = le < end ? le + 1 : end;
    }
  }
};

/// Grows a row-major n x C matrix to hold at least `rows` rows (doubling), keeping contents.
template <class M>
inline void ensureRows(M& m, Eigen::Index rows) {
  if (rows <= m.rows()) return;
  m.conservativeResize(std::max<Eigen::Index>(rows, std::max<Eigen::Index>(16, 2 * m.rows())), Eigen::NoChange);
}

/// One pass over the records, writing straight into Eigen storage sized by ObjCounts.
template <class Scalar>
struct ObjParser {
  using Points = typename TriangleMesh<Scalar>::Points;
  using Tris = typename TriangleMesh<Scalar>::Triangles;
  using UVs = typename TriangleMesh<Scalar>::UVs;
  std::string name;
  std::int64_t line = 0;
  Points V, VN, C;  ///< positions, normals, per-vertex colors (C allocated at the first color)
  UVs VT;
  Tris F, FT, FN;   ///< FT/FN allocated at the first corner with a vt/vn; -1 where absent
  Eigen::Index nv = 0, nt = 0, nn = 0, nf = 0;
  std::size_t coloredVertices = 0;
  bool anyT = false, anyN = false;
  std::vector<std::string> mtllibs;
  std::string firstMaterial;
  std::vector<std::int32_t> pv, pt, pn;  // corners of the current polygon
  std::string joined;                    // a record spread over continuation lines

  void reserve(const ObjCounts& c) {
    V.resize(Eigen::Index(c.v), 3);
    VT.resize(Eigen::Index(c.vt), 2);
    VN.resize(Eigen::Index(c.vn), 3);
    F.resize(Eigen::Index(c.tri), 3);
  }

  ParseError fail(const std::string& what) const { return ParseError::atLine(name, line, what); }

  /// Reads up to maxCount numbers to the end of the record.
  int numbers(const char* q, const char* le, double* out, int minCount, int maxCount, const char* what) {
    int n = 0;
    while (true) {
      q = skipSpaces(q, le);
      if (q >= le || *q == '#') break;
      if (n == maxCount) throw fail(std::string("too many values in '") + what + "' record (at most " + std::to_string(maxCount) + ")");
      const char* s = q;
      if (!detail::parseDouble(q, le, out[n]) || (q < le && !isSpace(*q) && *q != '#'))
        throw fail(std::string("bad number '") + detail::excerpt(s, le) + "' in '" + what + "' record");
      if (!std::isfinite(out[n])) throw fail(std::string("non-finite value in '") + what + "' record");
      if (std::abs(out[n]) > double(std::numeric_limits<Scalar>::max()))
        throw fail(std::string("value in '") + what + "' record out of range for the mesh's scalar type");
      ++n;
    }
    if (n < minCount)
      throw fail(std::string("'") + what + "' record has " + std::to_string(n) + " values, expected " +
                 std::to_string(minCount));
    return n;
  }

  std::int32_t resolve(std::int64_t idx, Eigen::Index count, const char* what) const {
    std::int64_t r;
    if (idx > 0) r = idx - 1;
    else if (idx < 0) r = std::int64_t(count) + idx;
    else throw fail(std::string(what) + " index 0 is invalid (OBJ indices start at 1)");
    if (r < 0 || r >= std::int64_t(count))
      throw fail(std::string(what) + " index " + std::to_string(idx) + " out of range (" + std::to_string(count) +
                 " defined so far)");
    return std::int32_t(r);
  }

  void face(const char* q, const char* le) {
    pv.clear();
    pt.clear();
    pn.clear();
    bool t_any = false, n_any = false;
    while (true) {
      q = skipSpaces(q, le);
      if (q >= le || *q == '#') break;
      std::int64_t iv = 0, it = 0, in = 0;
      const char* s = q;
      if (!detail::parseInt(q, le, iv)) throw fail("bad face corner '" + detail::excerpt(s, le) + "'");
      pv.push_back(resolve(iv, nv, "vertex"));
      std::int32_t t = -1, n = -1;
      if (q < le && *q == '/') {
        ++q;
        if (q < le && *q != '/' && !isSpace(*q)) {
          if (!detail::parseInt(q, le, it)) throw fail("bad texture index in face corner '" + detail::excerpt(s, le) + "'");
          t = resolve(it, nt, "texture coordinate");
        }
        if (q < le && *q == '/') {
          ++q;
          if (!detail::parseInt(q, le, in)) throw fail("bad normal index in face corner '" + detail::excerpt(s, le) + "'");
          n = resolve(in, nn, "normal");
        }
      }
      if (q < le && !isSpace(*q) && *q != '#') throw fail("bad face corner '" + detail::excerpt(s, le) + "'");
      pt.push_back(t);
      pn.push_back(n);
      t_any |= t >= 0;
      n_any |= n >= 0;
    }
    if (pv.size() < 3) throw fail("face with " + std::to_string(pv.size()) + " corners, expected at least 3");
    const Eigen::Index add = Eigen::Index(pv.size() - 2);
    if (nf + add > Eigen::Index(std::numeric_limits<std::int32_t>::max())) throw fail("more than 2^31 triangles");
    ensureRows(F, nf + add);
    if (t_any && !anyT) {  // first textured corner: earlier corners had none
      FT.setConstant(F.rows(), 3, -1);
      anyT = true;
    }
    if (n_any && !anyN) {
      FN.setConstant(F.rows(), 3, -1);
      anyN = true;
    }
    if (anyT && FT.rows() < F.rows()) {
      const Eigen::Index old = FT.rows();
      FT.conservativeResize(F.rows(), Eigen::NoChange);
      FT.bottomRows(F.rows() - old).setConstant(-1);
    }
    if (anyN && FN.rows() < F.rows()) {
      const Eigen::Index old = FN.rows();
      FN.conservativeResize(F.rows(), Eigen::NoChange);
      FN.bottomRows(F.rows() - old).setConstant(-1);
    }
    for (std::size_t k = 1; k + 1 < pv.size(); ++k, ++nf) {
      const std::size_t c[3] = {0, k, k + 1};
      for (int j = 0; j < 3; ++j) {
        F(nf, j) = pv[c[j]];
        if (anyT) FT(nf, j) = pt[c[j]];
        if (anyN) FN(nf, j) = pn[c[j]];
      }
    }
  }

  /// Handles one record (one line, or lines joined by trailing backslashes).
  void record(const char* q, const char* le) {
    q = skipSpaces(q, le);
    if (q >= le || *q == '#') return;
    if (*q == 'v') {
      const char c1 = q + 1 < le ? q[1] : ' ';
      if (isSpace(c1)) {
        double x[7];
        const int n = numbers(q + 1, le, x, 3, 7, "v");
        if (n == 5) throw fail("'v' record has 5 values, expected 3, 4 (x y z w) or 6 (x y z r g b)");
        if (nv >= Eigen::Index(std::numeric_limits<std::int32_t>::max())) throw fail("more than 2^31 vertices");
        ensureRows(V, nv + 1);
        V(nv, 0) = Scalar(x[0]);
        V(nv, 1) = Scalar(x[1]);
        V(nv, 2) = Scalar(x[2]);
        if (n == 6 || n == 7) {  // x y z r g b [a]; 4 values are x y z w (w ignored)
          if (C.rows() == 0) C.setZero(V.rows(), 3);  // earlier uncolored vertices keep 0
          else if (C.rows() < V.rows()) {
            const Eigen::Index old = C.rows();
            C.conservativeResize(V.rows(), Eigen::NoChange);
            C.bottomRows(V.rows() - old).setZero();
          }
          C(nv, 0) = Scalar(x[3]);
          C(nv, 1) = Scalar(x[4]);
          C(nv, 2) = Scalar(x[5]);
          ++coloredVertices;
        }
        ++nv;
        return;
      }
      if (c1 == 't' && (q + 2 >= le || isSpace(q[2]))) {
        double x[3] = {0, 0, 0};
        numbers(q + 2, le, x, 1, 3, "vt");  // 'vt u' alone is legal: v = 0
        ensureRows(VT, nt + 1);
        VT(nt, 0) = Scalar(x[0]);
        VT(nt, 1) = Scalar(x[1]);
        ++nt;
        return;
      }
      if (c1 == 'n' && (q + 2 >= le || isSpace(q[2]))) {
        double x[3];
        numbers(q + 2, le, x, 3, 3, "vn");
        ensureRows(VN, nn + 1);
        for (int k = 0; k < 3; ++k) VN(nn, k) = Scalar(x[k]);
        ++nn;
        return;
      }
      if (c1 == 'p' && (q + 2 >= le || isSpace(q[2]))) return;  // free-form parameter vertex
      throw fail("unknown record '" + detail::excerpt(q, le, 12) + "'");
    }
    if (*q == 'f' && (q + 1 >= le || isSpace(q[1]))) {
      face(q + 1, le);
      return;
    }
    if (keyword(q, le, "mtllib")) {
      const std::string s = restOfLine(q + 6, le);
      if (!s.empty()) mtllibs.push_back(s);
      return;
    }
    if (keyword(q, le, "usemtl")) {
      if (firstMaterial.empty()) firstMaterial = restOfLine(q + 6, le);
      return;
    }
    // Groups, objects, smoothing groups, lines, points, free-form geometry and display
    // attributes do not change a triangle mesh.
    static const char* const ignored[] = {"o", "g", "s", "l", "p", "mg", "cstype", "deg", "bmat", "step", "curv",
                                          "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con",
                                          "lod", "shadow_obj", "trace_obj", "ctech", "stech", "bevel", "c_interp",
                                          "d_interp", "usemap", "maplib", "vp"};
    for (const char* kw : ignored)
      if (keyword(q, le, kw)) return;
    throw fail("unknown record '" + detail::excerpt(q, le, 12) + "'");
  }

  /// Parses complete lines in [p, end): the caller never splits a line (or a continued record).
  void feed(const char* p, const char* const end) {
    while (p < end) {
      ++line;
      const char* le = lineEnd(p, end);
      const char* next = le < end ? le + 1 : end;
      const char* t = le;
      while (t > p && isSpace(t[-1])) --t;
      if (t > p && t[-1] == '\\') {  // continuation lines: join, then handle as one record
        const std::int64_t first = line;
        joined.assign(p, t - 1);
        while (next < end) {
          ++line;
          const char* l2 = lineEnd(next, end);
          const char* t2 = l2;
          while (t2 > next && isSpace(t2[-1])) --t2;
          const bool more = t2 > next && t2[-1] == '\\';
          joined.push_back(' ');
          joined.append(next, more ? t2 - 1 : t2);
          next = l2 < end ? l2 + 1 : end;
          if (!more) break;
        }
        const std::int64_t last = line;
        line = first;
        record(joined.data(), joined.data() + joined.size());
        line = last;
      } else {
        record(p, le);
      }
      p = next;
    }
  }

  /// The mesh: shrinks storage to the counts read and picks the UV and normal layouts.
  TriangleMesh<Scalar> finish() {
    TriangleMesh<Scalar> m;
    if (V.rows() != nv) V.conservativeResize(nv, Eigen::NoChange);
    if (F.rows() != nf) F.conservativeResize(nf, Eigen::NoChange);
    if (VT.rows() != nt) VT.conservativeResize(nt, Eigen::NoChange);
    if (VN.rows() != nn) VN.conservativeResize(nn, Eigen::NoChange);
    if (anyT && FT.rows() != nf) FT.conservativeResize(nf, Eigen::NoChange);
    if (anyN && FN.rows() != nf) FN.conservativeResize(nf, Eigen::NoChange);
    if (coloredVertices > 0 && coloredVertices == std::size_t(nv)) {
      C.conservativeResize(nv, Eigen::NoChange);
      m.colors = std::move(C);
    }
    // Files that index vt/vn with the vertex index (as writeOBJ and many exporters do) map
    // the tables directly, so vertices no face uses keep their coordinates and normals.
    const std::int32_t* fv = F.data();
    auto identity = [&](const Tris& FX, Eigen::Index count) {
      if (count != nv) return false;
      const std::int32_t* fx = FX.data();
      for (Eigen::Index c = 0; c < 3 * nf; ++c)
        if (fx[c] != fv[c]) return false;
      return true;
    };
    if (anyT && identity(FT, nt)) {
      m.uvs = std::move(VT);
    } else if (anyT) {
      // Per vertex when each vertex is used with a single texture coordinate (value).
      std::vector<std::int32_t> tOf(std::size_t(nv), -1);
      bool perVertex = true;
      const std::int32_t* ft = FT.data();
      for (Eigen::Index c = 0; c < 3 * nf && perVertex; ++c) {
        const std::int32_t t = ft[c];
        std::int32_t& slot = tOf[std::size_t(fv[c])];
        if (t < 0) perVertex = false;
        else if (slot < 0) slot = t;
        else if (slot != t && (VT(slot, 0) != VT(t, 0) || VT(slot, 1) != VT(t, 1))) perVertex = false;
      }
      if (perVertex) {
        m.uvs.setZero(nv, 2);
        for (Eigen::Index i = 0; i < nv; ++i)
          if (tOf[std::size_t(i)] >= 0) m.uvs.row(i) = VT.row(tOf[std::size_t(i)]);
      } else {
        bool missing = false;
        for (Eigen::Index c = 0; c < 3 * nf; ++c) missing |= ft[c] < 0;
        if (missing) {  // corners without vt share one extra (0, 0) coordinate
          VT.conservativeResize(nt + 1, Eigen::NoChange);
          VT.row(nt).setZero();
          for (Eigen::Index c = 0; c < 3 * nf; ++c)
            if (FT.data()[c] < 0) FT.data()[c] = std::int32_t(nt);
        }
        m.uvs = std::move(VT);
        m.uvFaces = std::move(FT);
      }
    }
    if (anyN && identity(FN, nn)) {
      m.normals = std::move(VN);
    } else if (anyN) {
      Points acc = Points::Zero(nv, 3);
      std::vector<std::int32_t> nOf(std::size_t(nv), -1);
      bool consistent = true;
      const std::int32_t* fn = FN.data();
      for (Eigen::Index c = 0; c < 3 * nf; ++c) {
        const std::int32_t n = fn[c];
        if (n < 0) continue;
        std::int32_t& slot = nOf[std::size_t(fv[c])];
        if (slot < 0) slot = n;
        else if (slot != n) consistent = false;
      }
      if (consistent) {
        for (Eigen::Index i = 0; i < nv; ++i)
          if (nOf[std::size_t(i)] >= 0) acc.row(i) = VN.row(nOf[std::size_t(i)]);
      } else {  // normalised mean of the unit normals the corners use
        for (Eigen::Index c = 0; c < 3 * nf; ++c) {
          const std::int32_t n = fn[c];
          if (n < 0) continue;
          const Scalar len = VN.row(n).norm();
          if (len > 0) acc.row(fv[c]) += VN.row(n) / len;
        }
        for (Eigen::Index i = 0; i < nv; ++i) {
          const Scalar len = acc.row(i).norm();
          if (len > 0) acc.row(i) /= len;
        }
      }
      m.normals = std::move(acc);
    }
    m.vertices = std::move(V);
    m.faces = std::move(F);
    return m;
  }
};

/// Calls `fn(begin, end)` on consecutive pieces of a file that each end at a line boundary
/// (never inside a record continued by a backslash), reusing one buffer: the file is never
/// held in memory as a whole. Throws IOError.
template <class Fn>
inline void forEachChunk(const std::string& path, Fn&& fn, std::size_t chunk = std::size_t(1) << 22) {
  requireRegularFile(path);
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw IOError(path, "cannot open for reading");
  struct Closer {
    std::FILE* f;
    ~Closer() { std::fclose(f); }
  } closer{f};
  std::vector<char> buf(chunk);
  std::size_t have = 0;
  bool eof = false;
  while (!eof || have > 0) {
    if (!eof) {
      if (have == buf.size()) {  // a line longer than the buffer
        if (buf.size() >= (std::size_t(1) << 30)) throw ParseError(path, -1, -1, "a line longer than 1 GiB");
        buf.resize(buf.size() * 2);
      }
      const std::size_t got = std::fread(buf.data() + have, 1, buf.size() - have, f);
      if (got < buf.size() - have) {
        if (std::ferror(f)) throw IOError(path, "read failed");
        eof = true;
      }
      have += got;
    }
    std::size_t cut = have;
    if (!eof) {
      // last newline whose line does not end in a continuation backslash
      cut = 0;
      for (std::size_t k = have; k-- > 0;) {
        if (buf[k] != '\n') continue;
        std::size_t t = k;
        while (t > 0 && isSpace(buf[t - 1])) --t;
        if (t > 0 && buf[t - 1] == '\\') continue;
        cut = k + 1;
        break;
      }
      if (cut == 0) continue;  // no complete record yet: read more
    }
    fn(static_cast<const char*>(buf.data()), static_cast<const char*>(buf.data()) + cut);
    std::memmove(buf.data(), buf.data() + cut, have - cut);
    have -= cut;
    if (eof) break;
  }
}

/// Parses a .mtl library: the `map_Kd` of `material` (or of the first material with one).
inline std::string textureFromMtl(std::string_view text, const std::string& material) {
  const char* p = text.data();
  const char* const end = p + text.size();
  std::string current, firstMap, wanted;
  while (p < end) {
    const char* le = lineEnd(p, end);
    const char* q = skipSpaces(p, le);
    if (keyword(q, le, "newmtl")) current = restOfLine(q + 6, le);
    else if (keyword(q, le, "map_Kd")) {
      // options such as "-s 1 1 1" may precede the file name, which is the last token
      std::string s = restOfLine(q + 6, le);
      const std::size_t sp = s.find_last_of(" \t");
      if (s.size() && s[0] == '-' && sp != std::string::npos) s = s.substr(sp + 1);
      if (firstMap.empty()) firstMap = s;
      if (!material.empty() && current == material && wanted.empty()) wanted = s;
    }
    p = le < end ? le + 1 : end;
  }
  return wanted.empty() ? firstMap : wanted;
}

/// The texture named by the first material library that has one, as a path usable from the
/// current directory; "" when none can be read.
inline std::string findTexture(const std::vector<std::string>& mtllibs, const std::string& material,
                               const std::string& baseDir) {
  for (const std::string& lib : mtllibs) {
    const std::string path = detail::isAbsolute(lib) ? lib : baseDir + lib;
    std::string mtl;
    try {
      mtl = readFileBytes(path);
    } catch (const IOError&) {
      continue;  // a missing material library only loses the texture name
    }
    const std::string tex = textureFromMtl(mtl, material);
    if (!tex.empty()) return detail::isAbsolute(tex) ? tex : detail::directoryOf(path) + tex;
  }
  return std::string();
}

}  // namespace detail

/// Parses OBJ text held in memory. `name` is used in error messages. Throws ParseError
/// (with the line) on malformed records, out-of-range indices or non-finite numbers.
template <class Scalar = double>
TriangleMesh<Scalar> parseOBJ(std::string_view text, const std::string& name = "<obj>", const ObjReadOptions& options = {}) {
  detail::ObjCounts counts;
  counts.count(text.data(), text.data() + text.size());
  detail::ObjParser<Scalar> P;
  P.name = name;
  P.reserve(counts);
  P.feed(text.data(), text.data() + text.size());
  TriangleMesh<Scalar> m = P.finish();
  if (options.readMaterials && !options.baseDir.empty())
    m.textureFile = detail::findTexture(P.mtllibs, P.firstMaterial, options.baseDir);
  return m;
}

/// Reads an OBJ file (and its material library, for the texture file name, which is returned
/// as a path usable from the current directory). The file is streamed in pieces, twice (one
/// pass counts records so storage is allocated once). Throws IOError or ParseError.
template <class Scalar = double>
TriangleMesh<Scalar> readOBJ(const std::string& path, ObjReadOptions options = {}) {
  if (options.baseDir.empty()) options.baseDir = detail::directoryOf(path);
  if (options.baseDir.empty()) options.baseDir = "./";
  detail::ObjCounts counts;
  detail::forEachChunk(path, [&](const char* b, const char* e) { counts.count(b, e); });
  detail::ObjParser<Scalar> P;
  P.name = path;
  P.reserve(counts);
  detail::forEachChunk(path, [&](const char* b, const char* e) { P.feed(b, e); });
  TriangleMesh<Scalar> m = P.finish();
  if (options.readMaterials) m.textureFile = detail::findTexture(P.mtllibs, P.firstMaterial, options.baseDir);
  return m;
}

/// OBJ text for a mesh: `v` (with colors), `vt`, `vn`, `f` with 1-based indices. `mtllib`
/// names a material library when `mtlName` is not empty.
template <class Scalar>
std::string encodeOBJ(const TriangleMesh<Scalar>& m, const ObjWriteOptions& options = {}, const std::string& mtlName = "") {
  m.validate("writeOBJ");
  const bool uv = options.writeUVs && m.hasUVs();
  const bool perCornerUV = uv && m.uvFaces.rows() > 0;
  const bool nrm = options.writeNormals && m.hasNormals();
  const bool col = options.writeColors && m.hasColors();
  std::string s;
  s.reserve(std::size_t(m.vertices.rows()) * (col ? 80 : 40) + std::size_t(m.faces.rows()) * 30);
  s += "# written by morphage\n";
  if (!mtlName.empty()) s += "mtllib " + mtlName + "\nusemtl material0\n";
  for (Eigen::Index i = 0; i < m.vertices.rows(); ++i) {
    s += "v";
    for (int k = 0; k < 3; ++k) { s += ' '; appendShortest(s, m.vertices(i, k)); }
    if (col)
      for (int k = 0; k < 3; ++k) { s += ' '; appendShortest(s, m.colors(i, k)); }
    s += '\n';
  }
  if (uv)
    for (Eigen::Index i = 0; i < m.uvs.rows(); ++i) {
      s += "vt ";
      appendShortest(s, m.uvs(i, 0));
      s += ' ';
      appendShortest(s, m.uvs(i, 1));
      s += '\n';
    }
  if (nrm)
    for (Eigen::Index i = 0; i < m.normals.rows(); ++i) {
      s += "vn";
      for (int k = 0; k < 3; ++k) { s += ' '; appendShortest(s, m.normals(i, k)); }
      s += '\n';
    }
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    s += 'f';
    for (int k = 0; k < 3; ++k) {
      const std::int64_t vi = std::int64_t(m.faces(f, k)) + 1;
      s += ' ';
      appendInteger(s, vi);
      if (uv || nrm) {
        s += '/';
        if (uv) appendInteger(s, perCornerUV ? std::int64_t(m.uvFaces(f, k)) + 1 : vi);
        if (nrm) { s += '/'; appendInteger(s, vi); }
      }
    }
    s += '\n';
  }
  return s;
}

/// Writes a mesh as OBJ, atomically. When the mesh names a texture, a material library
/// `<name>.mtl` with `map_Kd` is written next to it. Throws InvalidArgument or IOError.
template <class Scalar>
void writeOBJ(const std::string& path, const TriangleMesh<Scalar>& m, const ObjWriteOptions& options = {}) {
  std::string mtlName;
  if (!m.textureFile.empty()) {
    const std::string dir = detail::directoryOf(path);
    std::string base = path.substr(dir.size());
    const std::size_t dot = base.find_last_of('.');
    mtlName = (dot == std::string::npos ? base : base.substr(0, dot)) + ".mtl";
    // The texture path as seen from the OBJ's folder: relative to it when inside it.
    std::string tex = m.textureFile;
    if (!dir.empty() && tex.compare(0, dir.size(), dir) == 0) tex = tex.substr(dir.size());
    else if (!dir.empty() && !detail::isAbsolute(tex)) {
      // relative to the current directory, but the OBJ lives elsewhere: make it absolute
      std::error_code ec;
      const auto absolute = std::filesystem::absolute(tex, ec);
      if (!ec) tex = absolute.string();
    }
    const std::string mtl = "# written by morphage\nnewmtl material0\nKd 1 1 1\nmap_Kd " + tex + "\n";
    writeAtomically(dir + mtlName, [&](std::ostream& o) { o.write(mtl.data(), std::streamsize(mtl.size())); });
  }
  const std::string text = encodeOBJ(m, options, mtlName);
  writeAtomically(path, [&](std::ostream& o) { o.write(text.data(), std::streamsize(text.size())); });
}

}  // namespace morphage
