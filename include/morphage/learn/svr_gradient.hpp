/// \file svr_gradient.hpp
/// Value and gradient of an RBF SVR function (thesis eq. 4.21, B.3, B.4):
///
///   Phi(c)       = sum_j coef_j exp(-gamma ||c_j - c||^2) - rho
///   grad Phi(c)  = 2 gamma sum_j coef_j exp(-gamma ||c_j - c||^2) (c_j - c)
///
/// with LIBSVM's coef_j = alpha*_j - alpha_j and rho = -b. (The thesis prints B.4 with a
/// leading -2 gamma; differentiating B.3 gives +2 gamma with (c_j - c), as here and as the
/// finite-difference tests confirm.) Vectorised: squared distances come from precomputed
/// support-vector norms and one matrix-vector (or, for batches, matrix-matrix) product, and the
/// gradient is 2 gamma (SV^T w - (sum w) c) with w_j = coef_j K_j.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <string>

#include "morphage/core/error.hpp"
#include "morphage/learn/svr_model.hpp"

namespace morphage {

/// Evaluates an SVR function and its gradient with respect to the input c (length d).
template <class Scalar = double>
class SVRGradient {
public:
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  SVRGradient() = default;

  /// From a model; `dimension` (when > the model's) pads support vectors with zeros so inputs of
  /// that length are accepted (LIBSVM's sparse features beyond the largest stored index are 0).
  template <class S>
  explicit SVRGradient(const SVRModel<S>& model, Eigen::Index dimension = 0) {
    model.validate("SVRGradient");
    const Eigen::Index d = std::max<Eigen::Index>(dimension, model.dimension());
    sv_.setZero(model.sv.rows(), d);
    sv_.leftCols(model.dimension()) = model.sv.template cast<Scalar>();
    coef_ = model.coef.template cast<Scalar>();
    gamma_ = Scalar(model.gamma);
    rho_ = Scalar(model.rho);
    svSq_ = sv_.rowwise().squaredNorm();
  }

  Eigen::Index dimension() const { return sv_.cols(); }
  Eigen::Index numSupportVectors() const { return sv_.rows(); }
  Scalar gamma() const { return gamma_; }
  Scalar rho() const { return rho_; }
  const Matrix& supportVectors() const { return sv_; }
  const Vector& coefficients() const { return coef_; }
  const Vector& supportVectorSquaredNorms() const { return svSq_; }

  /// Phi(c).
  template <class Derived>
  Scalar value(const Eigen::MatrixBase<Derived>& c) const {
    check(c.size(), "value");
    const Vector cv = c.template cast<Scalar>();
    return weights(cv).sum() - rho_;
  }

  /// Phi(c); writes grad Phi(c) (length d) into `grad`.
  template <class Derived>
  Scalar valueAndGradient(const Eigen::MatrixBase<Derived>& c, Vector& grad) const {
    check(c.size(), "valueAndGradient");
    const Vector cv = c.template cast<Scalar>();
    const Vector w = weights(cv);
    const Scalar sw = w.sum();
    grad.noalias() = sv_.transpose() * w;
    grad -= sw * cv;
    grad *= Scalar(2) * gamma_;
    return sw - rho_;
  }

  /// grad Phi(c).
  template <class Derived>
  Vector gradient(const Eigen::MatrixBase<Derived>& c) const {
    Vector g;
    valueAndGradient(c, g);
    return g;
  }

  /// Phi for every row of Cs (n x d); returns n values.
  template <class Derived>
  Vector values(const Eigen::MatrixBase<Derived>& Cs) const {
    Matrix W = batchWeights(Cs);
    return W.rowwise().sum().array() - rho_;
  }

  /// Phi and gradients for every row of Cs (n x d): returns values (n), writes grads (n x d).
  template <class Derived>
  Vector valuesAndGradients(const Eigen::MatrixBase<Derived>& Cs, Matrix& grads) const {
    const Matrix C = Cs.template cast<Scalar>();
    const Matrix W = batchWeights(C);
    const Vector sw = W.rowwise().sum();
    grads.noalias() = W * sv_;
    grads -= sw.asDiagonal() * C;
    grads *= Scalar(2) * gamma_;
    return sw.array() - rho_;
  }

private:
  void check(Eigen::Index n, const char* what) const {
    if (!(gamma_ > Scalar(0)))
      throw InvalidArgument(std::string("SVRGradient::") + what + ": no model loaded");
    if (n != sv_.cols())
      throw InvalidArgument(std::string("SVRGradient::") + what + ": input has " + std::to_string(n) +
                            " entries, expected " + std::to_string(sv_.cols()));
  }
  /// w_j = coef_j exp(-gamma ||sv_j - c||^2).
  Vector weights(const Vector& c) const {
    Vector d2 = svSq_;
    d2.noalias() -= Scalar(2) * (sv_ * c);
    d2.array() += c.squaredNorm();
    return (coef_.array() * (-gamma_ * d2.array().max(Scalar(0))).exp()).matrix();
  }
  template <class Derived>
  Matrix batchWeights(const Eigen::MatrixBase<Derived>& Cs) const {
    check(Cs.cols(), "values");
    const Matrix C = Cs.template cast<Scalar>();
    Matrix D = -Scalar(2) * (C * sv_.transpose());  // n x nsv
    D.colwise() += C.rowwise().squaredNorm();
    D.rowwise() += svSq_.transpose();
    return ((-gamma_ * D.array().max(Scalar(0))).exp().rowwise() * coef_.transpose().array()).matrix();
  }

  Matrix sv_;
  Vector coef_, svSq_;
  Scalar gamma_ = Scalar(0), rho_ = Scalar(0);
};

}  // namespace morphage
