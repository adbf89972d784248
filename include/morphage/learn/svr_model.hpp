/// \file svr_model.hpp
/// A trained RBF support vector regression function (thesis eq. 4.21, B.3) as LIBSVM stores it:
///   Phi(x) = sum_j coef_j exp(-gamma ||sv_j - x||^2) - rho.
/// LIBSVM's coef_j is the thesis's (-alpha_j + alpha*_j) and its rho is the thesis's -b.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <string>

#include "morphage/core/error.hpp"

namespace morphage {

/// An RBF SVR model (nu-SVR or epsilon-SVR: both share the decision function).
/// Support vectors are rows of `sv` (nsv x d); `coef` (nsv) are LIBSVM's `sv_coef`.
template <class Scalar = double>
class SVRModel {
public:
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  std::string svmType = "nu_svr";  ///< "nu_svr" or "epsilon_svr" (LIBSVM's `svm_type`)
  Scalar gamma = Scalar(0);        ///< RBF width: K(a, b) = exp(-gamma ||a - b||^2)
  Scalar rho = Scalar(0);          ///< offset: Phi = sum coef K - rho (thesis b = -rho)
  Matrix sv;                       ///< support vectors, one per row (nsv x d)
  Vector coef;                     ///< LIBSVM sv_coef = alpha*_j - alpha_j (nsv)

  Eigen::Index numSupportVectors() const { return sv.rows(); }
  /// Feature count the support vectors span. Inputs may be longer (extra features meet zeros in
  /// every support vector, as in LIBSVM's sparse format), never shorter.
  Eigen::Index dimension() const { return sv.cols(); }

  /// The thesis's offset b of eq. 4.21 (= -rho).
  Scalar bias() const { return -rho; }

  /// Checks internal consistency; throws InvalidArgument naming the problem.
  void validate(const std::string& where = "SVRModel") const {
    morphage::require(coef.size() == sv.rows(), where + ": " + std::to_string(coef.size()) +
                                                  " coefficients for " + std::to_string(sv.rows()) +
                                                  " support vectors");
    morphage::require(gamma > Scalar(0), where + ": gamma must be positive, got " + std::to_string(double(gamma)));
    morphage::requireFinite(sv, where + ": support vectors");
    morphage::requireFinite(coef, where + ": coefficients");
    morphage::require(std::isfinite(double(rho)), where + ": rho is not finite");
  }

  /// Decision value for one sample x (length >= dimension()).
  template <class Derived>
  Scalar predict(const Eigen::MatrixBase<Derived>& x) const {
    const Eigen::Index d = sv.cols();
    if (x.size() < d)
      throw InvalidArgument("SVRModel::predict: sample has " + std::to_string(x.size()) +
                            " features, the model needs at least " + std::to_string(d));
    const Vector xv = x.template cast<Scalar>();
    const Scalar extra = xv.tail(xv.size() - d).squaredNorm();
    Scalar s = Scalar(0);
    for (Eigen::Index j = 0; j < sv.rows(); ++j) {
      const Scalar d2 = (sv.row(j).transpose() - xv.head(d)).squaredNorm() + extra;
      s += coef[j] * std::exp(-gamma * d2);
    }
    return s - rho;
  }
};

}  // namespace morphage
