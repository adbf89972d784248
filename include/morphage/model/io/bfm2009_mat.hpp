/// \file bfm2009_mat.hpp
/// Basel Face Model 2009 (`01_MorphableModel.mat`) reading through matio: shapeMU (3V x 1),
/// shapePC (3V x k, orthonormal columns), shapeEV (k, STANDARD DEVIATIONS, not variances),
/// texMU/texPC/texEV likewise (colors in 0..255), tl (F x 3, 1-based triangle list). Needs
/// matio: link the morphage::matio target (defines MORPHAGE_HAVE_MATIO=1).
#pragma once

#if !MORPHAGE_HAVE_MATIO
#error "morphage/model/io/bfm2009_mat.hpp needs matio: link the morphage::matio target (defines MORPHAGE_HAVE_MATIO=1)"
#else

#include <matio.h>

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/model/morphable_model.hpp"

namespace morphage {

/// Options of readBfm2009.
struct Bfm2009Options {
  /// Divide texMU/texPC/texEV by 255 so colors are in [0, 1] as TriangleMesh expects.
  bool normalizeColor = true;
  /// The BFM 2009 triangles are clockwise seen from the front; swap two corners so they are
  /// counter-clockwise (outward normals) as in TriangleMesh.
  bool flipWinding = true;
  /// Read the texture model (texMU, texPC, texEV) when present.
  bool readColor = true;
};

namespace detail {

struct MatFile {
  mat_t* f = nullptr;
  explicit MatFile(const std::string& path) : f(Mat_Open(path.c_str(), MAT_ACC_RDONLY)) {}
  ~MatFile() {
    if (f) Mat_Close(f);
  }
  MatFile(const MatFile&) = delete;
  MatFile& operator=(const MatFile&) = delete;
};
struct MatVar {
  matvar_t* v = nullptr;
  MatVar(mat_t* f, const char* name) : v(Mat_VarRead(f, name)) {}
  ~MatVar() {
    if (v) Mat_VarFree(v);
  }
  MatVar(const MatVar&) = delete;
  MatVar& operator=(const MatVar&) = delete;
};

/// A real 2-D numeric variable as a column-major rows x cols matrix of doubles.
inline Eigen::MatrixXd readMatrix(mat_t* f, const char* name, const std::string& path, bool required = true) {
  MatVar var(f, name);
  if (!var.v) {
    if (!required) return Eigen::MatrixXd();
    throw ParseError(path, -1, -1, std::string("variable '") + name + "' not found");
  }
  const matvar_t* v = var.v;
  if (v->rank != 2 || v->isComplex || v->data == nullptr)
    throw ParseError(path, -1, -1, std::string("variable '") + name + "' is not a real 2-D array");
  const std::size_t r = v->dims[0], c = v->dims[1];
  if (c != 0 && r > (std::size_t(1) << 40) / c) throw ParseError(path, -1, -1, std::string("'") + name + "' is too large");
  const std::size_t n = r * c;
  Eigen::MatrixXd M(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
  double* out = M.data();
  auto copy = [&](auto tag) {
    using T = decltype(tag);
    if (v->nbytes < n * sizeof(T)) throw ParseError(path, -1, -1, std::string("'") + name + "' holds too few bytes");
    const T* p = static_cast<const T*>(v->data);
    for (std::size_t i = 0; i < n; ++i) out[i] = double(p[i]);
  };
  switch (v->data_type) {
    case MAT_T_DOUBLE: copy(double()); break;
    case MAT_T_SINGLE: copy(float()); break;
    case MAT_T_INT32: copy(std::int32_t()); break;
    case MAT_T_UINT32: copy(std::uint32_t()); break;
    case MAT_T_INT16: copy(std::int16_t()); break;
    case MAT_T_UINT16: copy(std::uint16_t()); break;
    case MAT_T_INT8: copy(std::int8_t()); break;
    case MAT_T_UINT8: copy(std::uint8_t()); break;
    case MAT_T_INT64: copy(std::int64_t()); break;
    case MAT_T_UINT64: copy(std::uint64_t()); break;
    default: throw ParseError(path, -1, -1, std::string("'") + name + "' has an unsupported element type");
  }
  morphage::requireFinite(M, path + " " + name);
  return M;
}

template <class Scalar>
PCAModel<Scalar> readPca(mat_t* f, const std::string& path, const char* mu, const char* pc, const char* ev, double scale) {
  const Eigen::MatrixXd MU = readMatrix(f, mu, path), PC = readMatrix(f, pc, path), EV = readMatrix(f, ev, path);
  if (MU.cols() != 1 && MU.rows() != 1) throw ParseError(path, -1, -1, std::string(mu) + " must be a vector");
  const Eigen::Index n = MU.size();
  if (PC.rows() != n)
    throw ParseError(path, -1, -1, std::string(pc) + " has " + std::to_string(PC.rows()) + " rows, " + mu + " has " +
                                       std::to_string(n) + " entries");
  if (EV.size() != PC.cols())
    throw ParseError(path, -1, -1, std::string(ev) + " has " + std::to_string(EV.size()) + " entries, " + pc + " has " +
                                       std::to_string(PC.cols()) + " columns");
  Eigen::VectorXd mean = Eigen::Map<const Eigen::VectorXd>(MU.data(), n) * scale;
  Eigen::VectorXd sd = Eigen::Map<const Eigen::VectorXd>(EV.data(), EV.size()) * scale;
  return PCAModel<double>(mean, PC, sd).template cast<Scalar>();
}

}  // namespace detail

/// Reads a BFM 2009 .mat file (MATLAB v5, v7 or, when matio has HDF5, v7.3) into a
/// MorphableModel. Units as stored (the BFM 2009 shape is in micrometres).
template <class Scalar = double>
MorphableModel<Scalar> readBfm2009(const std::string& path, const Bfm2009Options& opt = {}) {
  detail::MatFile file(path);
  if (!file.f) throw IOError(path, "cannot open as a MATLAB .mat file");
  PCAModel<Scalar> shape = detail::readPca<Scalar>(file.f, path, "shapeMU", "shapePC", "shapeEV", 1.0);
  PCAModel<Scalar> color;
  if (opt.readColor) {
    const Eigen::MatrixXd probe = detail::readMatrix(file.f, "texMU", path, false);
    if (probe.size() > 0)
      color = detail::readPca<Scalar>(file.f, path, "texMU", "texPC", "texEV", opt.normalizeColor ? 1.0 / 255.0 : 1.0);
  }
  const Eigen::MatrixXd tl = detail::readMatrix(file.f, "tl", path);
  if (tl.cols() != 3) throw ParseError(path, -1, -1, "tl must be #F x 3, got " + std::to_string(tl.rows()) + " x " +
                                                         std::to_string(tl.cols()));
  const Eigen::Index nv = shape.dimension() / 3;
  typename MorphableModel<Scalar>::Triangles T(tl.rows(), 3);
  for (Eigen::Index i = 0; i < tl.rows(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double v = tl(i, k);
      if (v < 1 || v > double(nv) || v != double(std::int64_t(v)))
        throw ParseError(path, -1, -1, "tl(" + std::to_string(i + 1) + ", " + std::to_string(k + 1) + ") = " +
                                           std::to_string(v) + " is not a vertex index in 1.." + std::to_string(nv));
      T(i, k) = std::int32_t(v) - 1;
    }
  if (opt.flipWinding) T.col(1).swap(T.col(2));
  return MorphableModel<Scalar>(std::move(shape), std::move(color), std::move(T));
}

}  // namespace morphage

#endif  // MORPHAGE_HAVE_MATIO
