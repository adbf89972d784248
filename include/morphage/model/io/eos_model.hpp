/// \file eos_model.hpp
/// eos model files (Patrik Huber's 3DMM fitting library; e.g. share/sfm_shape_3448.bin): a cereal
/// binary archive of eos::morphablemodel::MorphableModel. parseEosModel/readEosModel read and
/// validate one into PCAModel<double>s; encodeEosModel writes the same layout.
///
/// Sources followed (github.com/patrikhuber/eos and USCiLab/cereal, read 2024-2025 copies):
///  - eos include/eos/morphablemodel/MorphableModel.hpp: CEREAL_CLASS_VERSION 4; serialize(ar, version)
///    lists the members per version (below), refuses versions < 1 and > 4. The earlier revision with
///    CEREAL_CLASS_VERSION 1 (2017) serialises shape_model, color_model, texture_coordinates.
///  - eos PcaModel.hpp: no class version. Current: mean, orthonormal_pca_basis, eigenvalues,
///    triangle_list. 2017 Eigen revisions: mean, rescaled (named "normalised") basis, orthonormal
///    (named "unnormalised") basis, eigenvalues, triangle_list. Eigenvalues are variances.
///  - eos Blendshape.hpp (name, deformation), ExpressionModel.hpp (variant<PcaModel, Blendshapes>).
///  - eos io/eigen_cerealisation.hpp: int32 rows, int32 cols, then Matrix::data() raw (column-major).
///  - eos cpp17/optional_serialization.hpp, variant_serialization.hpp: cereal's types/optional.hpp and
///    types/variant.hpp (eos's akrzemi1/mpark fallbacks write the same bytes).
///  - cereal archives/binary.hpp (raw host-order bytes, no header), cereal.hpp loadClassVersion (a
///    uint32 before the first object of a class whose serialize takes a version), macros.hpp
///    (CEREAL_SIZE_TYPE uint64_t), types/vector.hpp, array.hpp, string.hpp,
///    concepts/pair_associative_container.hpp, details/helpers.hpp (MapItem: key, then value).
///
/// Layout ("u64" = cereal size_type; all little-endian):
///   u32 version                                   1..4
///   PcaModel shape_model
///   PcaModel color_model                          all-empty = no colour model
///   [v >= 2] optional<variant<PcaModel, Blendshapes>> expression_model
///   [v >= 3] optional<unordered_map<string, i32>> landmark_definitions
///   vector<array<double, 2>> texture_coordinates  u64 count, count * 2 f64
///   [v >= 4] vector<array<int, 3>> texture_triangle_indices   u64 count, count * 3 i32
/// PcaModel:   Mat mean (n x 1), Mat basis (n x k), Mat eigenvalues (k x 1), u64 T, T * 3 i32 triangles
///             (an empty one: 0 x 1, 0 x 0, 0 x 1, T = 0)
/// Mat:        i32 rows, i32 cols, rows * cols f32 column-major
/// optional:   u8 "nullopt" (1: empty; 0: the value follows)
/// variant:    i32 index (0: PcaModel, 1: Blendshapes), then that alternative
/// Blendshapes: u64 count, per blendshape: string name, Mat deformation (n x 1)
/// string:     u64 length, bytes;  unordered_map: u64 count, per entry: string key, i32 value
///
/// Inferred, not stated by eos:
///  - Little endian: cereal writes host byte order; the eos model files are made on x86.
///  - Version 1 files exist in both PcaModel layouts (the layout changed without a version bump).
///    For version 1 only, a third matrix header equal to the basis's (n x k) marks the older layout;
///    its first (rescaled) basis is read, checked and dropped. Versions 2-4: current layout, as in eos.
///  - Version 0 (the cv::Mat format before eos v0.12) is refused, as eos refuses it.
///  - Landmark values are 0-based vertex indices. The colour and expression models' triangle lists
///    repeat the shape's: they are range-checked and dropped, and written as the shape's.
/// Stricter than eos: trailing bytes, bool bytes other than 0/1, duplicate landmark names, zero
/// eigenvalues (PCAModel needs sigma > 0), and (eos asserts this) texture coordinates that are
/// neither one per vertex nor indexed by texture_triangle_indices are ParseErrors. Landmarks that
/// are absent and an empty landmark map both read as an empty map; empty maps are written as absent.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "morphage/core/atomic_file.hpp"
#include "morphage/core/error.hpp"
#include "morphage/model/pca_model.hpp"

namespace morphage {

/// An eos expression model made of blendshapes.
struct EosBlendshapes {
  std::vector<std::string> names;
  Eigen::MatrixXd deformations;  ///< n x b: column j holds blendshape j's offsets (x y z per vertex)
};

/// The contents of an eos model file.
struct EosModel {
  using Triangles = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;
  using TextureCoordinates = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

  PCAModel<double> shape;                     ///< n = 3 * #vertices, stddev = sqrt(eigenvalues)
  std::optional<PCAModel<double>> color;      ///< absent when the file's colour model is empty
  std::optional<PCAModel<double>> expression; ///< expression PcaModel (version >= 2)
  std::optional<EosBlendshapes> blendshapes;  ///< or blendshapes (version >= 2); never both
  Triangles triangles;                        ///< the shape model's triangle_list, 0-based
  TextureCoordinates textureCoordinates;      ///< uv per vertex, or per texture-triangle corner index
  Triangles textureTriangles;                 ///< texture_triangle_indices (version 4), into textureCoordinates
  std::map<std::string, int> landmarks;       ///< landmark_definitions (version >= 3): name -> vertex
  int version = 0;                            ///< MorphableModel class version of the file (1..4)
};

namespace detail {

/// Bounds-checked little-endian reading; every failure is a ParseError at a byte offset.
class EosReader {
public:
  EosReader(const std::string& bytes, const std::string& name) : b_(bytes), name_(name) {}

  std::size_t pos() const noexcept { return pos_; }
  std::size_t remaining() const noexcept { return b_.size() - pos_; }

  [[noreturn]] void fail(std::size_t at, const std::string& what) const {
    throw ParseError::atByte(name_, static_cast<std::int64_t>(at), what);
  }

  void need(std::size_t n, const std::string& what) const {
    if (remaining() < n)
      fail(pos_, what + ": expected " + std::to_string(n) + " more bytes, found " + std::to_string(remaining()) +
                     " (file truncated)");
  }

  std::uint64_t uintLE(std::size_t n, const std::string& what) {
    need(n, what);
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i)
      v |= std::uint64_t(static_cast<unsigned char>(b_[pos_ + i])) << (8 * i);
    pos_ += n;
    return v;
  }
  std::uint32_t u32(const std::string& what) { return static_cast<std::uint32_t>(uintLE(4, what)); }
  std::uint64_t u64(const std::string& what) { return uintLE(8, what); }
  std::int32_t i32(const std::string& what) { return asI32(u32(what)); }
  float f32(const std::string& what) {
    const std::uint32_t u = u32(what);
    float f;
    std::memcpy(&f, &u, sizeof f);
    return f;
  }
  double f64(const std::string& what) {
    const std::uint64_t u = u64(what);
    double d;
    std::memcpy(&d, &u, sizeof d);
    return d;
  }
  /// A cereal bool (one byte, 0 or 1).
  bool boolean(const std::string& what) {
    const std::size_t at = pos_;
    const auto v = static_cast<unsigned>(uintLE(1, what));
    if (v > 1) fail(at, what + ": expected a bool byte 0 or 1, found " + std::to_string(v));
    return v == 1;
  }
  /// The int32 at `at` (which must be in the file), without moving.
  std::int32_t peekI32(std::size_t at) const {
    std::uint32_t u = 0;
    for (std::size_t i = 0; i < 4; ++i) u |= std::uint32_t(static_cast<unsigned char>(b_[at + i])) << (8 * i);
    return asI32(u);
  }
  /// A u64 element count, checked against the bytes left: every element takes >= minElementBytes.
  std::uint64_t count(const std::string& what, std::uint64_t minElementBytes) {
    const std::size_t at = pos_;
    const std::uint64_t n = u64(what + " count");
    if (n > remaining() / minElementBytes)
      fail(at, what + ": count " + std::to_string(n) + " of elements of at least " + std::to_string(minElementBytes) +
                   " bytes exceeds the " + std::to_string(remaining()) + " bytes left");
    return n;
  }
  std::string str(const std::string& what) {
    const std::uint64_t n = count(what + " (string length)", 1);
    std::string s = b_.substr(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return s;
  }

private:
  static std::int32_t asI32(std::uint32_t u) {
    std::int32_t v;
    std::memcpy(&v, &u, sizeof v);
    return v;
  }
  const std::string& b_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

inline std::string eosShape(long long rows, long long cols) { return std::to_string(rows) + " x " + std::to_string(cols); }

struct EosMat {
  Eigen::MatrixXd m;
  std::size_t at = 0;  ///< offset of the rows field
};

/// An eos-cerealised Eigen float matrix; sizes checked before allocating, values must be finite.
inline EosMat readEosMat(EosReader& r, const std::string& what) {
  EosMat out;
  out.at = r.pos();
  const std::int32_t rows = r.i32(what + " rows"), cols = r.i32(what + " cols");
  if (rows < 0 || cols < 0) r.fail(out.at, what + ": expected non-negative rows and cols, found " + eosShape(rows, cols));
  const std::uint64_t n = std::uint64_t(rows) * std::uint64_t(cols);
  if (n > r.remaining() / 4)
    r.fail(out.at, what + ": " + eosShape(rows, cols) + " floats need " + std::to_string(n * 4) + " bytes, found " +
                       std::to_string(r.remaining()) + " left");
  out.m.resize(rows, cols);
  for (Eigen::Index c = 0; c < cols; ++c)
    for (Eigen::Index i = 0; i < rows; ++i) {
      const std::size_t p = r.pos();
      const float v = r.f32(what);
      if (!std::isfinite(v))
        r.fail(p, what + "(" + std::to_string(i) + ", " + std::to_string(c) + "): expected a finite value, found " +
                      std::to_string(v));
      out.m(i, c) = double(v);
    }
  return out;
}

inline void requireEosColumn(const EosReader& r, const EosMat& m, const std::string& what) {
  if (m.m.cols() != 1) r.fail(m.at, what + ": expected an n x 1 vector, found " + eosShape(m.m.rows(), m.m.cols()));
}

struct EosTriangles {
  EosModel::Triangles t;
  std::size_t at = 0;  ///< offset of the first index
};

inline EosTriangles readEosTriangles(EosReader& r, const std::string& what) {
  EosTriangles out;
  const std::uint64_t n = r.count(what, 12);
  out.at = r.pos();
  out.t.resize(static_cast<Eigen::Index>(n), 3);
  for (Eigen::Index i = 0; i < out.t.rows(); ++i)
    for (int k = 0; k < 3; ++k) out.t(i, k) = r.i32(what);
  return out;
}

inline void checkEosIndices(const EosReader& r, const EosTriangles& t, Eigen::Index count, const std::string& what,
                            const char* countName) {
  for (Eigen::Index i = 0; i < t.t.rows(); ++i)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t v = t.t(i, k);
      if (v < 0 || v >= count)
        r.fail(t.at + std::size_t(i) * 12 + std::size_t(k) * 4,
               what + " " + std::to_string(i) + " corner " + std::to_string(k) + ": expected an index below " +
                   std::to_string(count) + " (" + countName + "), found " + std::to_string(v));
    }
}

struct EosPca {
  EosMat mean, basis, eigenvalues;
  EosTriangles triangles;
};

/// One PcaModel. `detectLegacy`: accept the older (mean, rescaled, orthonormal, ...) layout.
inline EosPca readEosPca(EosReader& r, const std::string& what, bool detectLegacy) {
  EosPca p;
  p.mean = readEosMat(r, what + " mean");
  requireEosColumn(r, p.mean, what + " mean");
  p.basis = readEosMat(r, what + " basis");
  if (detectLegacy && r.remaining() >= 8) {
    const std::int32_t rows = r.peekI32(r.pos()), cols = r.peekI32(r.pos() + 4);
    const bool asBasis = rows == p.basis.m.rows() && cols == p.basis.m.cols();
    const bool asEigenvalues = rows == p.basis.m.cols() && cols == 1;
    if (asBasis && !asEigenvalues) p.basis = readEosMat(r, what + " orthonormal basis");  // drop the rescaled one
  }
  p.eigenvalues = readEosMat(r, what + " eigenvalues");
  requireEosColumn(r, p.eigenvalues, what + " eigenvalues");
  p.triangles = readEosTriangles(r, what + " triangle_list");
  return p;
}

/// Checks a PcaModel and makes it a PCAModel; nullopt for an all-empty one when `allowEmpty`.
/// `dimension` < 0: any dimension divisible by 3; else exactly that.
inline std::optional<PCAModel<double>> eosToPca(const EosReader& r, const EosPca& p, const std::string& what,
                                                Eigen::Index dimension, bool allowEmpty) {
  const Eigen::Index n = p.mean.m.rows(), k = p.basis.m.cols();
  if (n == 0 && allowEmpty) {
    if (p.basis.m.size() != 0 || k != 0)
      r.fail(p.basis.at, what + " basis: expected 0 x 0 for an empty model, found " + eosShape(p.basis.m.rows(), k));
    if (p.eigenvalues.m.rows() != 0)
      r.fail(p.eigenvalues.at, what + " eigenvalues: expected none for an empty model, found " +
                                   std::to_string(p.eigenvalues.m.rows()));
    if (p.triangles.t.rows() != 0)
      r.fail(p.triangles.at, what + " triangle_list: expected none for an empty model, found " +
                                 std::to_string(p.triangles.t.rows()));
    return std::nullopt;
  }
  if (n == 0) r.fail(p.mean.at, what + " mean: expected a non-empty model, found dimension 0");
  if (n % 3 != 0)
    r.fail(p.mean.at, what + " mean: expected a dimension divisible by 3 (x, y, z per vertex), found " + std::to_string(n));
  if (dimension >= 0 && n != dimension)
    r.fail(p.mean.at, what + " mean: expected dimension " + std::to_string(dimension) +
                          " (the shape model's)" + (allowEmpty ? " or 0 (none)" : "") + ", found " + std::to_string(n));
  if (p.basis.m.rows() != n)
    r.fail(p.basis.at, what + " basis: expected " + std::to_string(n) + " rows (the mean's), found " +
                           std::to_string(p.basis.m.rows()));
  if (p.eigenvalues.m.rows() != k)
    r.fail(p.eigenvalues.at, what + " eigenvalues: expected " + std::to_string(k) + " (one per basis column), found " +
                                 std::to_string(p.eigenvalues.m.rows()));
  for (Eigen::Index i = 0; i < k; ++i) {
    const double ev = p.eigenvalues.m(i, 0);
    if (!(ev > 0))
      r.fail(p.eigenvalues.at + 8 + std::size_t(i) * 4,
             what + " eigenvalue " + std::to_string(i) + ": expected a positive variance, found " + std::to_string(ev) +
                 (ev == 0 ? " (PCAModel needs a positive standard deviation)" : ""));
  }
  checkEosIndices(r, p.triangles, n / 3, what + " triangle", "vertices");
  Eigen::VectorXd sd = p.eigenvalues.m.col(0).array().sqrt().matrix();
  return PCAModel<double>(p.mean.m.col(0), p.basis.m, std::move(sd));
}

}  // namespace detail

/// Parses the bytes of an eos model file; `name` labels errors. Throws ParseError (file, byte
/// offset, expected vs found) for anything that does not follow the layout above.
inline EosModel parseEosModel(const std::string& bytes, const std::string& name) {
  using detail::EosReader;
  EosReader r(bytes, name);
  EosModel out;

  const std::uint32_t version = r.u32("MorphableModel class version");
  if (version == 0)
    r.fail(0, "MorphableModel class version 0 (the cv::Mat format of eos before v0.12) is not supported, as in eos");
  if (version > 4) r.fail(0, "MorphableModel class version: expected 1..4, found " + std::to_string(version));
  out.version = int(version);

  const detail::EosPca shape = detail::readEosPca(r, "shape_model", version == 1);
  out.shape = std::move(*detail::eosToPca(r, shape, "shape_model", -1, false));
  out.triangles = shape.triangles.t;
  const Eigen::Index n = out.shape.dimension(), nv = n / 3;

  out.color = detail::eosToPca(r, detail::readEosPca(r, "color_model", version == 1), "color_model", n, true);

  if (version >= 2 && !r.boolean("expression_model (optional: nullopt flag)")) {
    const std::size_t at = r.pos();
    const std::int32_t index = r.i32("expression_model variant index");
    if (index == 0) {
      out.expression = detail::eosToPca(r, detail::readEosPca(r, "expression_model", false), "expression_model", n, false);
    } else if (index == 1) {
      // Each blendshape takes a name length, a matrix header and n floats.
      const std::uint64_t count = r.count("expression_model blendshapes", 16 + 4 * std::uint64_t(n));
      EosBlendshapes bs;
      bs.deformations.resize(n, static_cast<Eigen::Index>(count));
      for (Eigen::Index j = 0; j < bs.deformations.cols(); ++j) {
        const std::string w = "expression_model blendshape " + std::to_string(j);
        bs.names.push_back(r.str(w + " name"));
        const detail::EosMat d = detail::readEosMat(r, w + " deformation");
        if (d.m.rows() != n || d.m.cols() != 1)
          r.fail(d.at, w + " deformation: expected " + detail::eosShape(n, 1) + " (the shape model's dimension), found " +
                           detail::eosShape(d.m.rows(), d.m.cols()));
        bs.deformations.col(j) = d.m.col(0);
      }
      out.blendshapes = std::move(bs);
    } else {
      r.fail(at, "expression_model variant index: expected 0 (PcaModel) or 1 (Blendshapes), found " +
                     std::to_string(index));
    }
  }

  if (version >= 3 && !r.boolean("landmark_definitions (optional: nullopt flag)")) {
    const std::uint64_t count = r.count("landmark_definitions", 12);
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::size_t at = r.pos();
      std::string key = r.str("landmark_definitions key");
      const std::size_t valueAt = r.pos();
      const std::int32_t v = r.i32("landmark_definitions value");
      if (v < 0 || v >= nv)
        r.fail(valueAt, "landmark '" + key + "': expected a vertex index below " + std::to_string(nv) + ", found " +
                            std::to_string(v));
      if (!out.landmarks.emplace(key, v).second) r.fail(at, "landmark_definitions: duplicate name '" + key + "'");
    }
  }

  const std::size_t uvAt = r.pos();
  const std::uint64_t uvCount = r.count("texture_coordinates", 16);
  out.textureCoordinates.resize(static_cast<Eigen::Index>(uvCount), 2);
  for (Eigen::Index i = 0; i < out.textureCoordinates.rows(); ++i)
    for (int k = 0; k < 2; ++k) {
      const std::size_t p = r.pos();
      const double v = r.f64("texture_coordinates");
      if (!std::isfinite(v))
        r.fail(p, "texture coordinate " + std::to_string(i) + "[" + std::to_string(k) + "]: expected a finite value, found " +
                      std::to_string(v));
      out.textureCoordinates(i, k) = v;
    }

  if (version >= 4) {
    const detail::EosTriangles tt = detail::readEosTriangles(r, "texture_triangle_indices");
    detail::checkEosIndices(r, tt, out.textureCoordinates.rows(), "texture triangle", "texture coordinates");
    out.textureTriangles = tt.t;
  }
  const Eigen::Index uv = out.textureCoordinates.rows();
  if (out.textureTriangles.rows() == 0 && uv != 0 && uv != nv)
    r.fail(uvAt, "texture_coordinates: expected 0 or " + std::to_string(nv) +
                     " (one per vertex, as there are no texture_triangle_indices), found " + std::to_string(uv));

  if (r.remaining() != 0)
    r.fail(r.pos(), "expected the end of the file after the MorphableModel, found " + std::to_string(r.remaining()) +
                        " more bytes");
  return out;
}

/// Reads an eos model file (IOError when it cannot be read, ParseError when malformed).
inline EosModel readEosModel(const std::string& path) { return parseEosModel(readFileBytes(path), path); }

namespace detail {

struct EosWriter {
  std::string out;
  void uintLE(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
  }
  void u8(unsigned v) { uintLE(v, 1); }
  void u32(std::uint32_t v) { uintLE(v, 4); }
  void u64(std::uint64_t v) { uintLE(v, 8); }
  void i32(std::int32_t v) {
    std::uint32_t u;
    std::memcpy(&u, &v, sizeof u);
    u32(u);
  }
  void f32(float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    u32(u);
  }
  void f64(double d) {
    std::uint64_t u;
    std::memcpy(&u, &d, sizeof u);
    u64(u);
  }
  void str(const std::string& s) {
    u64(s.size());
    out += s;
  }
};

inline void writeEosMat(EosWriter& w, const Eigen::MatrixXd& m, const std::string& what) {
  constexpr Eigen::Index maxInt = std::numeric_limits<std::int32_t>::max();
  require(m.rows() <= maxInt && m.cols() <= maxInt, "encodeEosModel: " + what + " is too large for eos");
  w.i32(std::int32_t(m.rows()));
  w.i32(std::int32_t(m.cols()));
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      const float f = static_cast<float>(m(i, c));
      require(std::isfinite(f), "encodeEosModel: " + what + " holds a value that is not a finite float");
      w.f32(f);
    }
}

inline void writeEosTriangles(EosWriter& w, const EosModel::Triangles& t) {
  w.u64(std::uint64_t(t.rows()));
  for (Eigen::Index i = 0; i < t.rows(); ++i)
    for (int k = 0; k < 3; ++k) w.i32(t(i, k));
}

inline void writeEosPca(EosWriter& w, const PCAModel<double>& m, const EosModel::Triangles& t, const std::string& what) {
  require(m.isOrthonormal(), "encodeEosModel: " + what + " has no orthonormal basis, which eos stores");
  writeEosMat(w, m.mean(), what + " mean");
  writeEosMat(w, m.basis(), what + " basis");
  writeEosMat(w, m.variance(), what + " eigenvalues");
  writeEosTriangles(w, t);
}

inline void writeEmptyEosPca(EosWriter& w) {
  writeEosMat(w, Eigen::MatrixXd(0, 1), "");
  writeEosMat(w, Eigen::MatrixXd(0, 0), "");
  writeEosMat(w, Eigen::MatrixXd(0, 1), "");
  w.u64(0);
}

}  // namespace detail

/// Writes `m` as an eos model file of MorphableModel class `version` (1..4), in the current
/// PcaModel layout, values as float. Throws InvalidArgument when `m` holds what that version cannot
/// store (expression model before 2, landmarks before 3, texture triangles before 4), both an
/// expression model and blendshapes, or parts whose dimensions disagree. PCAModel noise variances
/// are not stored (eos has none).
inline std::string encodeEosModel(const EosModel& m, int version) {
  const std::string w = "encodeEosModel: ";
  require(version >= 1 && version <= 4, w + "version must be 1..4, got " + std::to_string(version));
  const Eigen::Index n = m.shape.dimension();
  require(n > 0 && n % 3 == 0, w + "the shape model's dimension must be a positive multiple of 3");
  require(!(m.expression && m.blendshapes), w + "an eos model holds an expression model or blendshapes, not both");
  require(version >= 2 || (!m.expression && !m.blendshapes), w + "version 1 has no expression model");
  require(version >= 3 || m.landmarks.empty(), w + "versions below 3 have no landmark definitions");
  require(version >= 4 || m.textureTriangles.rows() == 0, w + "versions below 4 have no texture triangle indices");
  require(!m.color || m.color->dimension() == n, w + "the colour model's dimension differs from the shape model's");
  require(!m.expression || m.expression->dimension() == n, w + "the expression model's dimension differs from the shape's");
  if (m.blendshapes)
    require(m.blendshapes->deformations.rows() == n &&
                m.blendshapes->names.size() == std::size_t(m.blendshapes->deformations.cols()),
            w + "blendshapes need one name per column and the shape model's dimension");

  detail::EosWriter out;
  out.u32(std::uint32_t(version));
  detail::writeEosPca(out, m.shape, m.triangles, "shape model");
  if (m.color)
    detail::writeEosPca(out, *m.color, m.triangles, "colour model");
  else
    detail::writeEmptyEosPca(out);
  if (version >= 2) {
    out.u8(m.expression || m.blendshapes ? 0 : 1);
    if (m.expression) {
      out.i32(0);
      detail::writeEosPca(out, *m.expression, m.triangles, "expression model");
    } else if (m.blendshapes) {
      out.i32(1);
      out.u64(m.blendshapes->names.size());
      for (std::size_t j = 0; j < m.blendshapes->names.size(); ++j) {
        out.str(m.blendshapes->names[j]);
        detail::writeEosMat(out, m.blendshapes->deformations.col(Eigen::Index(j)), "blendshape " + std::to_string(j));
      }
    }
  }
  if (version >= 3) {
    out.u8(m.landmarks.empty() ? 1 : 0);
    if (!m.landmarks.empty()) {
      out.u64(m.landmarks.size());
      for (const auto& [key, vertex] : m.landmarks) {
        out.str(key);
        out.i32(vertex);
      }
    }
  }
  out.u64(std::uint64_t(m.textureCoordinates.rows()));
  for (Eigen::Index i = 0; i < m.textureCoordinates.rows(); ++i) {
    out.f64(m.textureCoordinates(i, 0));
    out.f64(m.textureCoordinates(i, 1));
  }
  if (version >= 4) detail::writeEosTriangles(out, m.textureTriangles);
  return std::move(out.out);
}

}  // namespace morphage
