/// \file attribute_vector.hpp
/// AttributeVector: a physical attribute (age, weight, height, ...) as a direction w~ in model
/// coefficient space, learned by linear regression on the coefficients (thesis section 4.1,
/// eq. 4.5-4.18), and attribute changes along it, alone or jointly with others held fixed.
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>

#include <cmath>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"

namespace morphage {

/// Phi_M(alpha) = <alpha, w~> + c: the linear attribute regressor in coefficient space
/// (eq. 4.14-4.15, with the intercept c of eq. 4.6 so raw attribute values can be used).
template <class Scalar_>
class AttributeVector {
public:
  using Scalar = Scalar_;
  using Index = Eigen::Index;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;

  AttributeVector() = default;
  /// From a known direction and intercept.
  AttributeVector(Vector direction, Scalar intercept) : w_(std::move(direction)), c_(intercept) {
    morphage::requireFinite(w_, "AttributeVector direction");
    if (w_.size() == 0 || w_.squaredNorm() == Scalar(0))
      throw InvalidArgument("AttributeVector: the direction must be non-zero");
  }

  /// Least-squares fit (eq. 4.5) of attributes a (p) on coefficients, one sample per ROW
  /// (alphas: p x m). Both are centred (eq. 4.8), so w~ solves min sum (<alpha_i - mean,
  /// w~> - (a_i - mean a))^2; when p <= m the system is underdetermined and the minimum-norm w~
  /// is returned. `ridge` > 0 adds ridge * ||w~||^2 (more robust for few samples).
  template <class DA, class DV>
  static AttributeVector fit(const Eigen::MatrixBase<DA>& alphas, const Eigen::MatrixBase<DV>& attributes,
                             double ridge = 0.0) {
    const Index p = alphas.rows(), m = alphas.cols();
    if (attributes.size() != p)
      throw InvalidArgument("AttributeVector::fit: " + std::to_string(attributes.size()) + " attribute values for " +
                            std::to_string(p) + " coefficient rows");
    if (p < 2 || m < 1) throw InvalidArgument("AttributeVector::fit: need at least 2 samples and 1 coefficient");
    if (!(ridge >= 0) || !std::isfinite(ridge)) throw InvalidArgument("AttributeVector::fit: ridge must be >= 0");
    morphage::requireFinite(alphas, "AttributeVector::fit coefficients");
    morphage::requireFinite(attributes, "AttributeVector::fit attributes");
    Eigen::MatrixXd X = alphas.template cast<double>();
    Eigen::VectorXd b = attributes.template cast<double>();
    const Eigen::RowVectorXd xm = X.colwise().mean();
    const double bm = b.mean();
    X.rowwise() -= xm;
    b.array() -= bm;
    Eigen::VectorXd w;
    if (ridge > 0) {
      // Cheaper side of the normal equations (p x p or m x m).
      if (p <= m) {
        Eigen::MatrixXd K = X * X.transpose();
        K.diagonal().array() += ridge;
        w = X.transpose() * K.ldlt().solve(b);
      } else {
        Eigen::MatrixXd K = X.transpose() * X;
        K.diagonal().array() += ridge;
        w = K.ldlt().solve(X.transpose() * b);
      }
    } else {
      w = X.completeOrthogonalDecomposition().solve(b);
    }
    if (w.squaredNorm() == 0) throw InvalidArgument("AttributeVector::fit: the attribute does not vary with the coefficients");
    const double c = bm - xm.dot(w);
    return AttributeVector(w.cast<Scalar>(), Scalar(c));
  }

  /// w~ (m).
  const Vector& direction() const noexcept { return w_; }
  Scalar intercept() const noexcept { return c_; }
  Index dimension() const noexcept { return w_.size(); }

  /// Attribute value Phi_M(alpha) = <alpha, w~> + c.
  template <class D>
  Scalar value(const Eigen::MatrixBase<D>& alpha) const {
    checkSize(alpha.size(), "value");
    return alpha.template cast<Scalar>().dot(w_) + c_;
  }

  /// alpha + lambda w~ / ||w~||^2: the attribute grows by exactly lambda (eq. 4.16-4.18) with
  /// the smallest coefficient change.
  template <class D>
  Vector change(const Eigen::MatrixBase<D>& alpha, Scalar lambda) const {
    checkSize(alpha.size(), "change");
    return alpha.template cast<Scalar>() + (lambda / w_.squaredNorm()) * w_;
  }

  /// Least-norm change of alpha so that attribute j changes by deltas[j] for every j (use 0 to
  /// hold an attribute fixed): alpha + W^T (W W^T)^+ delta, with W the q x m matrix of
  /// directions. Throws when a requested change is inconsistent (dependent directions asked to
  /// move differently); tolerance relative 1e-8.
  template <class D>
  static Vector jointChange(const std::vector<AttributeVector>& attrs, const Eigen::MatrixBase<D>& alpha,
                            const std::vector<Scalar>& deltas) {
    if (attrs.empty()) throw InvalidArgument("AttributeVector::jointChange: no attributes");
    if (attrs.size() != deltas.size())
      throw InvalidArgument("AttributeVector::jointChange: " + std::to_string(deltas.size()) + " changes for " +
                            std::to_string(attrs.size()) + " attributes");
    const Index m = attrs[0].dimension();
    Eigen::MatrixXd W(Index(attrs.size()), m);
    Eigen::VectorXd d(Index(attrs.size()));
    for (std::size_t j = 0; j < attrs.size(); ++j) {
      if (attrs[j].dimension() != m)
        throw InvalidArgument("AttributeVector::jointChange: attribute " + std::to_string(j) + " has dimension " +
                              std::to_string(attrs[j].dimension()) + ", expected " + std::to_string(m));
      W.row(Index(j)) = attrs[j].direction().template cast<double>().transpose();
      d(Index(j)) = double(deltas[j]);
    }
    attrs[0].checkSize(alpha.size(), "jointChange");
    morphage::requireFinite(d, "AttributeVector::jointChange deltas");
    // Minimum-norm solution of W x = d.
    const Eigen::VectorXd x = W.completeOrthogonalDecomposition().solve(d);
    const double res = (W * x - d).norm(), scale = std::max(1.0, d.norm());
    if (res > 1e-8 * scale)
      throw InvalidArgument("AttributeVector::jointChange: the requested changes contradict each other (dependent "
                            "attribute directions); residual " + std::to_string(res));
    return alpha.template cast<Scalar>() + x.cast<Scalar>();
  }

private:
  void checkSize(Index n, const char* what) const {
    if (n != w_.size())
      throw InvalidArgument(std::string("AttributeVector::") + what + ": " + std::to_string(n) +
                            " coefficients, expected " + std::to_string(w_.size()));
  }

  Vector w_;
  Scalar c_ = Scalar(0);
};

}  // namespace morphage
