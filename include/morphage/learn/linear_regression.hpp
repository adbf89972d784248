/// \file linear_regression.hpp
/// Linear (ridge) regression of an attribute on model coefficients, a(c) = w^T c + b: the
/// linear baseline the thesis compares nu-SVR with (Figure 6.1; the attribute vectors of 4.1).
/// Minimises sum_i (w^T c_i + b - a_i)^2 + lambda ||w||^2 (the offset b is not penalised).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <string>

#include "morphage/core/error.hpp"

namespace morphage {

/// A fitted linear attribute function; its gradient is the constant vector w.
template <class Scalar = double>
class LinearRegression {
public:
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  Vector weights;        ///< w (d)
  Scalar bias = Scalar(0);  ///< b

  /// Fits on samples X (rows, n x d) and targets y (n) with ridge weight lambda >= 0.
  template <class DX, class DY>
  static LinearRegression fit(const Eigen::MatrixBase<DX>& X, const Eigen::MatrixBase<DY>& y, Scalar lambda = Scalar(0)) {
    morphage::require(X.rows() == y.size(), "LinearRegression::fit: X has " + std::to_string(X.rows()) +
                                              " rows but y has " + std::to_string(y.size()) + " values");
    morphage::require(X.rows() >= 2, "LinearRegression::fit: need at least 2 samples");
    morphage::require(lambda >= Scalar(0), "LinearRegression::fit: lambda must be >= 0");
    using M = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
    const M Xs = X.template cast<Scalar>();
    const Vector ys = y.template cast<Scalar>();
    morphage::requireFinite(Xs, "LinearRegression::fit: X");
    morphage::requireFinite(ys, "LinearRegression::fit: y");
    // Centring removes the offset from the normal equations.
    const Eigen::Matrix<Scalar, 1, Eigen::Dynamic> mx = Xs.colwise().mean();
    const Scalar my = ys.mean();
    const M Xc = Xs.rowwise() - mx;
    M A = Xc.transpose() * Xc;
    A.diagonal().array() += lambda;
    const Vector rhs = Xc.transpose() * (ys.array() - my).matrix();
    Eigen::LDLT<M> ldlt(A);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive())
      throw NumericalError("LinearRegression::fit: normal equations are singular; use lambda > 0");
    LinearRegression r;
    r.weights = ldlt.solve(rhs);
    morphage::require(r.weights.allFinite(), "LinearRegression::fit: singular normal equations; use lambda > 0");
    r.bias = my - mx.dot(r.weights);
    return r;
  }

  /// a(c).
  template <class Derived>
  Scalar predict(const Eigen::MatrixBase<Derived>& c) const {
    morphage::require(c.size() == weights.size(), "LinearRegression::predict: input has " + std::to_string(c.size()) +
                                                    " entries, expected " + std::to_string(weights.size()));
    return weights.dot(c.template cast<Scalar>()) + bias;
  }
};

}  // namespace morphage
