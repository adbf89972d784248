/// \file ridge_map.hpp
/// RidgeMap: the regularised linear map between the coefficient spaces of two models (thesis
/// section 4.2.2, eq. 4.23-4.26; Appendix B.2), e.g. face -> skull coefficients, with the
/// regularisation weight chosen by closed-form leave-one-out cross-validation.
#pragma once

#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/model/pca_model.hpp"

namespace morphage {

/// Options of RidgeMap::fitAuto (lambda by leave-one-out cross-validation).
struct RidgeAutoOptions {
  /// Search range relative to the largest squared singular value s_max^2 of A.
  double minRelative = 1e-10;
  double maxRelative = 1e4;
  /// Grid points per decade before the golden-section refinement.
  int pointsPerDecade = 8;
};

/// M = B (A^T A + lambda I)^-1 A^T (eq. 4.25), so beta = M alpha.
///
/// Thesis notation, one sample per COLUMN: A is mf x p (p paired samples of mf source
/// coefficients), B is ms x p; M is ms x mf. Equivalently M minimises
/// ||M A - B||_F^2 + lambda ||M||_F^2 (eq. 4.26 writes the weight as lambda^2; here lambda is the
/// weight that appears in eq. 4.25). To map the other way, fit with A and B exchanged.
/// Files and numpy arrays usually hold one sample per ROW: pass their transposes.
template <class Scalar_>
class RidgeMap {
public:
  using Scalar = Scalar_;
  using Index = Eigen::Index;
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  RidgeMap() = default;
  /// From a known map M (ms x mf).
  explicit RidgeMap(Matrix M, double lambda = 0.0) : M_(std::move(M)), lambda_(lambda) {
    morphage::requireFinite(M_, "RidgeMap matrix");
  }

  /// Fits M for a fixed lambda >= 0, using the p x p system when p <= mf and the mf x mf system
  /// M = B A^T (A A^T + lambda I)^-1 otherwise (the same matrix by the push-through identity).
  /// lambda = 0 gives the minimum-norm least-squares map B A^+.
  template <class DA, class DB>
  static RidgeMap fit(const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B, double lambda) {
    check(A, B, "RidgeMap::fit");
    if (!(lambda >= 0) || !std::isfinite(lambda))
      throw InvalidArgument("RidgeMap::fit: lambda must be finite and >= 0, got " + std::to_string(lambda));
    const Eigen::MatrixXd a = A.template cast<double>(), b = B.template cast<double>();
    Eigen::MatrixXd M;
    if (lambda == 0.0) {
      const Svd s(a);
      M = s.map(b, 0.0);
    } else if (a.cols() <= a.rows()) {
      Eigen::MatrixXd K = a.transpose() * a;
      K.diagonal().array() += lambda;
      M = K.ldlt().solve(b.transpose()).transpose() * a.transpose();  // B K^-1 A^T (K symmetric)
    } else {
      Eigen::MatrixXd K = a * a.transpose();
      K.diagonal().array() += lambda;
      M = K.ldlt().solve(a * b.transpose()).transpose();  // B A^T K^-1
    }
    return RidgeMap(M.template cast<Scalar>(), lambda);
  }

  /// Fits M with lambda minimising the closed-form leave-one-out error (looError), searched on a
  /// log grid and refined by golden section in log lambda.
  template <class DA, class DB>
  static RidgeMap fitAuto(const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B,
                          const RidgeAutoOptions& opt = {}) {
    check(A, B, "RidgeMap::fitAuto");
    if (A.cols() < 2) throw InvalidArgument("RidgeMap::fitAuto: leave-one-out needs at least 2 samples");
    const Eigen::MatrixXd a = A.template cast<double>(), b = B.template cast<double>();
    const Svd s(a);
    const double smax2 = s.s.size() ? s.s(0) * s.s(0) : 1.0;
    const double lo = std::log10(std::max(opt.minRelative * smax2, std::numeric_limits<double>::min()));
    const double hi = std::log10(std::max(opt.maxRelative * smax2, std::numeric_limits<double>::min()));
    const int steps = std::max(2, int(std::ceil((hi - lo) * std::max(1, opt.pointsPerDecade))));
    auto f = [&](double lg) { return s.looError(b, std::pow(10.0, lg)); };
    int best = 0;
    double bestErr = std::numeric_limits<double>::infinity();
    std::vector<double> errs(std::size_t(steps) + 1);
    for (int i = 0; i <= steps; ++i) {
      errs[std::size_t(i)] = f(lo + (hi - lo) * i / steps);
      if (errs[std::size_t(i)] < bestErr) {
        bestErr = errs[std::size_t(i)];
        best = i;
      }
    }
    double x0 = lo + (hi - lo) * std::max(0, best - 1) / steps, x1 = lo + (hi - lo) * std::min(steps, best + 1) / steps;
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double c = x1 - g * (x1 - x0), d = x0 + g * (x1 - x0), fc = f(c), fd = f(d);
    for (int it = 0; it < 60 && x1 - x0 > 1e-9; ++it) {
      if (fc < fd) {
        x1 = d; d = c; fd = fc; c = x1 - g * (x1 - x0); fc = f(c);
      } else {
        x0 = c; c = d; fc = fd; d = x0 + g * (x1 - x0); fd = f(d);
      }
    }
    double bestLg = lo + (hi - lo) * best / steps;
    const double mid = 0.5 * (x0 + x1);
    if (f(mid) < bestErr) bestLg = mid;
    return fit(A, B, std::pow(10.0, bestLg));
  }

  /// Closed-form leave-one-out error for lambda: (1/p) sum_i ||beta_i - M_{-i} alpha_i||^2, where
  /// M_{-i} is fitted without pair i. With the hat matrix H = A^T (A A^T + lambda I)^-1 A the
  /// held-out residual of pair i is (beta_i - (B H)_i) / (1 - H_ii).
  template <class DA, class DB>
  static double looError(const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B, double lambda) {
    check(A, B, "RidgeMap::looError");
    const Svd s(A.template cast<double>());
    return s.looError(B.template cast<double>(), lambda);
  }

  /// Leave-one-out predictions (ms x p): column i is M_{-i} alpha_i (closed form).
  template <class DA, class DB>
  static Matrix looPredictions(const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B, double lambda) {
    check(A, B, "RidgeMap::looPredictions");
    const Svd s(A.template cast<double>());
    return s.looPredictions(B.template cast<double>(), lambda).template cast<Scalar>();
  }

  /// Mean leave-one-out reconstruction error per vertex (#V = target.dimension() / dim): for each
  /// pair i the target instance of the held-out prediction is compared with the instance of
  /// beta_i, and the Euclidean distances per vertex are averaged over the p pairs (the thesis
  /// reports 1.24 mm mean absolute error for skulls). B holds coefficients of `target`.
  template <class DA, class DB>
  static Vector looPerVertexError(const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B, double lambda,
                                  const PCAModel<Scalar>& target, int dim = 3) {
    if (B.rows() != target.numComponents())
      throw InvalidArgument("RidgeMap::looPerVertexError: B has " + std::to_string(B.rows()) +
                            " rows, the target model has " + std::to_string(target.numComponents()) + " components");
    if (dim <= 0 || target.dimension() % dim != 0)
      throw InvalidArgument("RidgeMap::looPerVertexError: model dimension is not a multiple of dim");
    const Matrix P = looPredictions(A, B, lambda);
    const Index nv = target.dimension() / dim;
    Vector err = Vector::Zero(nv);
    for (Index i = 0; i < P.cols(); ++i) {
      // The means cancel: compare U diag(sigma) (beta_hat - beta).
      const Vector d = target.basis() * target.stddev().cwiseProduct(P.col(i) - B.col(i).template cast<Scalar>());
      for (Index v = 0; v < nv; ++v) err(v) += d.segment(v * dim, dim).norm();
    }
    return err / Scalar(P.cols());
  }

  /// ms x mf map.
  const Matrix& matrix() const noexcept { return M_; }
  double lambda() const noexcept { return lambda_; }
  Index sourceDimension() const noexcept { return M_.cols(); }
  Index targetDimension() const noexcept { return M_.rows(); }

  /// beta = M alpha (eq. 4.24/4.25).
  template <class D>
  Vector predict(const Eigen::MatrixBase<D>& alpha) const {
    if (alpha.size() != M_.cols())
      throw InvalidArgument("RidgeMap::predict: " + std::to_string(alpha.size()) + " coefficients, expected " +
                            std::to_string(M_.cols()));
    return M_ * alpha.template cast<Scalar>();
  }

  /// ||beta - M alpha||^2 (eq. 4.27).
  template <class D1, class D2>
  Scalar error(const Eigen::MatrixBase<D1>& alpha, const Eigen::MatrixBase<D2>& beta) const {
    return (beta.template cast<Scalar>() - predict(alpha)).squaredNorm();
  }

  /// Gradient of ||beta - M alpha||^2 with respect to alpha: 2 (M^T M alpha - M^T beta). (eq. B.7
  /// prints the negative of this, the descent direction.)
  template <class D1, class D2>
  Vector gradient(const Eigen::MatrixBase<D1>& alpha, const Eigen::MatrixBase<D2>& beta) const {
    if (beta.size() != M_.rows())
      throw InvalidArgument("RidgeMap::gradient: beta has " + std::to_string(beta.size()) + " entries, expected " +
                            std::to_string(M_.rows()));
    return Scalar(-2) * (M_.transpose() * (beta.template cast<Scalar>() - predict(alpha)));
  }

private:
  template <class DA, class DB>
  static void check(const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B, const char* what) {
    if (A.cols() != B.cols())
      throw InvalidArgument(std::string(what) + ": A has " + std::to_string(A.cols()) + " samples (columns), B has " +
                            std::to_string(B.cols()));
    if (A.cols() < 1 || A.rows() < 1 || B.rows() < 1) throw InvalidArgument(std::string(what) + ": empty input");
    morphage::requireFinite(A, std::string(what) + " A");
    morphage::requireFinite(B, std::string(what) + " B");
  }

  /// Thin SVD A = P diag(s) Q^T, reused for every lambda.
  struct Svd {
    Eigen::MatrixXd P, Q;
    Eigen::VectorXd s;
    explicit Svd(const Eigen::MatrixXd& A) {
      Eigen::BDCSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
      const double tol = double(std::max(A.rows(), A.cols())) * std::numeric_limits<double>::epsilon() *
                         (svd.singularValues().size() ? svd.singularValues()(0) : 0.0);
      Index r = 0;
      while (r < svd.singularValues().size() && svd.singularValues()(r) > tol) ++r;
      P = svd.matrixU().leftCols(r);
      Q = svd.matrixV().leftCols(r);
      s = svd.singularValues().head(r);
    }
    /// M = B Q diag(s / (s^2 + lambda)) P^T.
    Eigen::MatrixXd map(const Eigen::MatrixXd& B, double lambda) const {
      const Eigen::VectorXd f = s.array() / (s.array().square() + lambda);
      return (B * Q) * f.asDiagonal() * P.transpose();
    }
    Eigen::MatrixXd looPredictions(const Eigen::MatrixXd& B, double lambda) const {
      const Eigen::VectorXd g = s.array().square() / (s.array().square() + lambda);
      const Eigen::MatrixXd fitted = (B * Q) * g.asDiagonal() * Q.transpose();  // B H
      const Index p = B.cols();
      Eigen::MatrixXd out(B.rows(), p);
      for (Index i = 0; i < p; ++i) {
        const double h = (Q.row(i).array().square() * g.transpose().array()).sum();
        const double denom = 1.0 - h;
        if (!(std::abs(denom) > 1e-14))
          throw NumericalError("RidgeMap: leave-one-out undefined, pair " + std::to_string(i) +
                               " has leverage 1 (use lambda > 0)");
        out.col(i) = B.col(i) - (B.col(i) - fitted.col(i)) / denom;
      }
      return out;
    }
    double looError(const Eigen::MatrixXd& B, double lambda) const {
      const Eigen::VectorXd g = s.array().square() / (s.array().square() + lambda);
      const Eigen::MatrixXd fitted = (B * Q) * g.asDiagonal() * Q.transpose();
      const Index p = B.cols();
      double e = 0;
      for (Index i = 0; i < p; ++i) {
        const double h = (Q.row(i).array().square() * g.transpose().array()).sum();
        const double denom = 1.0 - h;
        if (!(std::abs(denom) > 1e-14)) return std::numeric_limits<double>::infinity();
        e += (B.col(i) - fitted.col(i)).squaredNorm() / (denom * denom);
      }
      return e / double(p);
    }
  };

  Matrix M_;
  double lambda_ = 0.0;
};

}  // namespace morphage
