/// \file libsvm_format.hpp
/// LIBSVM's text formats: model files (`svm_type nu_svr`, `kernel_type rbf`, ..., `SV` lines
/// `coef index:value ...` with 1-based sparse indices) and data files (`y index:value ...`).
/// Models written here load in `svm-predict`; models written by `svm-train` load here. Unlike
/// LIBSVM (which prints support vector values with %.8g) every number is written with %.17g, so
/// a model round-trips exactly (support vector values and coefficients as the shortest decimal
/// that reads back to the same double, via std::to_chars; gamma and rho as %.17g). Zero
/// features are omitted, as LIBSVM's own tools do.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/number_text.hpp"
#include "morphage/core/atomic_file.hpp"
#include "morphage/learn/svr_model.hpp"

namespace morphage {

namespace detail {
inline std::string fmt17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
/// Largest feature index accepted when reading (guards allocations against corrupt files).
constexpr long kMaxFeatureIndex = 10000000;

/// Parses "index:value" pairs from `s` starting at `pos`; appends to idx/val. Returns false and
/// sets `err` on a malformed token.
inline bool parseNodes(const std::string& s, std::size_t pos, std::vector<long>& idx, std::vector<double>& val,
                       std::string& err) {
  const char* p = s.c_str() + pos;
  long last = 0;
  while (true) {
    while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
    if (*p == '\0' || *p == '\n') break;
    char* end = nullptr;
    errno = 0;
    const long i = std::strtol(p, &end, 10);
    if (end == p || *end != ':' || errno) {
      err = "expected index:value, got '" + std::string(p, std::min<std::size_t>(20, std::strlen(p))) + "'";
      return false;
    }
    if (i <= last || i > kMaxFeatureIndex) {
      err = "feature index " + std::to_string(i) + " is not increasing or outside [1, " +
            std::to_string(kMaxFeatureIndex) + "]";
      return false;
    }
    p = end + 1;
    errno = 0;
    const double v = std::strtod(p, &end);
    if (end == p) {
      err = "feature " + std::to_string(i) + ": expected a number after ':', got '" +
            std::string(p, std::min<std::size_t>(20, std::strlen(p))) + "'";
      return false;
    }
    if (!std::isfinite(v) || (errno == ERANGE && std::fabs(v) > 1)) {
      err = "feature " + std::to_string(i) + " is " + std::string(p, std::size_t(end - p)) +
            ", expected a finite number";
      return false;
    }
    idx.push_back(i);
    val.push_back(v);
    last = i;
    p = end;
  }
  return true;
}
}  // namespace detail

/// Serialises a model in LIBSVM's model-file format (full precision).
template <class Scalar>
std::string formatLibsvmModel(const SVRModel<Scalar>& m) {
  m.validate("formatLibsvmModel");
  morphage::require(m.svmType == "nu_svr" || m.svmType == "epsilon_svr",
                  "formatLibsvmModel: svm_type must be nu_svr or epsilon_svr, got " + m.svmType);
  std::string o = "svm_type " + m.svmType + "\nkernel_type rbf\ngamma " + detail::fmt17(double(m.gamma)) +
                  "\nnr_class 2\ntotal_sv " + std::to_string(m.sv.rows()) + "\nrho " + detail::fmt17(double(m.rho)) +
                  "\nSV\n";
  o.reserve(o.size() + std::size_t(m.sv.size()) * 26 + std::size_t(m.sv.rows()) * 26);
  for (Eigen::Index j = 0; j < m.sv.rows(); ++j) {
    appendShortest(o, double(m.coef[j]));
    o += ' ';
    for (Eigen::Index c = 0; c < m.sv.cols(); ++c)
      if (m.sv(j, c) != Scalar(0)) {
        appendInteger(o, long(c + 1));
        o += ':';
        appendShortest(o, double(m.sv(j, c)));
        o += ' ';
      }
    o += '\n';
  }
  return o;
}

/// Writes a model file atomically.
template <class Scalar>
void writeLibsvmModel(const std::string& path, const SVRModel<Scalar>& m) {
  const std::string text = formatLibsvmModel(m);
  writeAtomically(path, [&](std::ostream& o) { o << text; }, false);
}

/// Parses a LIBSVM regression model with an RBF kernel (`nu_svr` or `epsilon_svr`). The model's
/// dimension is the largest feature index of its support vectors. Throws ParseError with the
/// line for anything else (classification models, other kernels, bad counts).
template <class Scalar = double>
SVRModel<Scalar> parseLibsvmModel(const std::string& text, const std::string& name = "<model>") {
  SVRModel<Scalar> m;
  std::istringstream in(text);
  std::string line;
  long lineNo = 0, totalSv = -1, nrClass = -1;
  bool haveGamma = false, haveRho = false, haveType = false, haveKernel = false;
  auto fail = [&](const std::string& what) { return ParseError::atLine(name, lineNo, what); };
  // Header: "keyword value" lines up to "SV".
  while (true) {
    if (!std::getline(in, line)) throw fail("end of file before the 'SV' line");
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "SV") break;
    if (key == "svm_type") {
      ls >> m.svmType;
      if (m.svmType != "nu_svr" && m.svmType != "epsilon_svr")
        throw fail("svm_type '" + m.svmType + "' is not a regression type (expected nu_svr or epsilon_svr)");
      haveType = true;
    } else if (key == "kernel_type") {
      std::string k;
      ls >> k;
      if (k != "rbf") throw fail("kernel_type '" + k + "' is not supported (expected rbf)");
      haveKernel = true;
    } else if (key == "gamma") {
      double g = 0;
      if (!(ls >> g) || !(g > 0) || !std::isfinite(g)) throw fail("gamma must be a positive number");
      m.gamma = Scalar(g);
      haveGamma = true;
    } else if (key == "nr_class") {
      if (!(ls >> nrClass) || nrClass != 2) throw fail("nr_class must be 2 for regression models");
    } else if (key == "total_sv") {
      if (!(ls >> totalSv) || totalSv < 0 || totalSv > 100000000) throw fail("bad total_sv");
    } else if (key == "rho") {
      double r = 0;
      if (!(ls >> r) || !std::isfinite(r)) throw fail("rho must be a finite number");
      std::string more;
      if (ls >> more) throw fail("regression models have exactly one rho value");
      m.rho = Scalar(r);
      haveRho = true;
    } else if (key == "degree" || key == "coef0" || key == "probA" || key == "probB" ||
               key == "prob_density_marks") {
      // Harmless for RBF regression: degree/coef0 do not enter the RBF kernel; probA is the
      // Laplace scale of the probability model, not used for decision values.
    } else {
      throw fail("unknown header keyword '" + key + "'");
    }
  }
  if (!haveType || !haveKernel || !haveGamma || !haveRho || totalSv < 0)
    throw fail("header lacks one of svm_type, kernel_type, gamma, rho, total_sv");
  std::vector<double> coefs;
  std::vector<std::vector<long>> idx;
  std::vector<std::vector<double>> val;
  coefs.reserve(std::size_t(std::min<long>(totalSv, 1000000)));
  long dim = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (long(coefs.size()) >= totalSv) throw fail("more support vectors than total_sv = " + std::to_string(totalSv));
    char* end = nullptr;
    const double c = std::strtod(line.c_str(), &end);
    if (end == line.c_str()) throw fail("support vector line must start with its coefficient");
    if (!std::isfinite(c)) throw fail("support vector coefficient is " + std::string(line.c_str(), std::size_t(end - line.c_str())) + ", expected a finite number");
    idx.emplace_back();
    val.emplace_back();
    std::string err;
    if (!detail::parseNodes(line, std::size_t(end - line.c_str()), idx.back(), val.back(), err)) throw fail(err);
    if (!idx.back().empty()) dim = std::max(dim, idx.back().back());
    coefs.push_back(c);
  }
  if (long(coefs.size()) != totalSv)
    throw fail("total_sv says " + std::to_string(totalSv) + " support vectors, the file has " +
               std::to_string(coefs.size()));
  m.sv.setZero(Eigen::Index(totalSv), Eigen::Index(dim));
  m.coef.resize(Eigen::Index(totalSv));
  for (std::size_t j = 0; j < coefs.size(); ++j) {
    m.coef[Eigen::Index(j)] = Scalar(coefs[j]);
    for (std::size_t t = 0; t < idx[j].size(); ++t) m.sv(Eigen::Index(j), Eigen::Index(idx[j][t] - 1)) = Scalar(val[j][t]);
  }
  return m;
}

/// Reads a LIBSVM regression model file (see parseLibsvmModel).
template <class Scalar = double>
SVRModel<Scalar> readLibsvmModel(const std::string& path) {
  return parseLibsvmModel<Scalar>(readFileBytes(path), path);
}

/// Writes samples (rows of X, n x d) with targets y (n) as a LIBSVM data file, %.17g, zeros
/// omitted: the input format of svm-train and svm-predict.
template <class DX, class DY>
void writeLibsvmData(const std::string& path, const Eigen::MatrixBase<DX>& X, const Eigen::MatrixBase<DY>& y) {
  morphage::require(X.rows() == y.size(), "writeLibsvmData: " + std::to_string(X.rows()) + " samples but " +
                                            std::to_string(y.size()) + " targets");
  writeAtomically(
      path,
      [&](std::ostream& o) {
        std::string s;
        for (Eigen::Index i = 0; i < X.rows(); ++i) {
          s.clear();
          appendShortest(s, double(y[i]));
          for (Eigen::Index c = 0; c < X.cols(); ++c)
            if (X(i, c) != 0) {
              s += ' ';
              appendInteger(s, long(c + 1));
              s += ':';
              appendShortest(s, double(X(i, c)));
            }
          s += '\n';
          o << s;
        }
      },
      false);
}

/// A LIBSVM data file as dense arrays: X (n x d, d = largest index, or `minCols` if larger), y (n).
struct LibsvmData {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X;
  Eigen::VectorXd y;
};

/// Reads a LIBSVM data file into dense arrays.
inline LibsvmData readLibsvmData(const std::string& path, Eigen::Index minCols = 0) {
  std::istringstream in(readFileBytes(path));
  std::string line;
  long lineNo = 0, dim = 0;
  std::vector<double> ys;
  std::vector<std::vector<long>> idx;
  std::vector<std::vector<double>> val;
  while (std::getline(in, line)) {
    ++lineNo;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    char* end = nullptr;
    const double yv = std::strtod(line.c_str(), &end);
    if (end == line.c_str()) throw ParseError::atLine(path, lineNo, "line must start with a target value");
    if (!std::isfinite(yv))
      throw ParseError::atLine(path, lineNo, "target value is " + std::string(line.c_str(), std::size_t(end - line.c_str())) + ", expected a finite number");
    idx.emplace_back();
    val.emplace_back();
    std::string err;
    if (!detail::parseNodes(line, std::size_t(end - line.c_str()), idx.back(), val.back(), err))
      throw ParseError::atLine(path, lineNo, err);
    if (!idx.back().empty()) dim = std::max(dim, idx.back().back());
    ys.push_back(yv);
  }
  LibsvmData d;
  const Eigen::Index cols = std::max<Eigen::Index>(minCols, Eigen::Index(dim));
  d.X.setZero(Eigen::Index(ys.size()), cols);
  d.y = Eigen::Map<const Eigen::VectorXd>(ys.data(), Eigen::Index(ys.size()));
  for (std::size_t i = 0; i < ys.size(); ++i)
    for (std::size_t t = 0; t < idx[i].size(); ++t) d.X(Eigen::Index(i), Eigen::Index(idx[i][t] - 1)) = val[i][t];
  return d;
}

}  // namespace morphage
