/// \file preconditioned_cg.hpp
/// Preconditioned conjugate gradients for a symmetric positive definite A with several
/// right-hand sides at once (each column its own CG recursion, shared products). With a
/// low-precision factor of A as the preconditioner this is mixed-precision refinement: a float
/// Cholesky factor brings a double solve to double accuracy in a few steps, where plain
/// iterative refinement stalls on stiff systems (NonRigidICP's levels are the first user).
#pragma once

#include <Eigen/Core>

#include <algorithm>

#include "morphage/core/error.hpp"

namespace morphage {

/// Outcome of preconditionedConjugateGradient().
struct PCGReport {
  int iterations = 0;               ///< CG steps taken (0: the initial guess was good enough)
  double relativeResidual = 0;      ///< max over columns of |b - A x| / |b| at the end
  bool converged = false;           ///< relativeResidual <= tolerance
};

/// Solves A X = B (n x k) by preconditioned conjugate gradients, column by column in lock step.
/// `multiply(P)` returns A P and `precondition(R)` returns M^-1 R (both n x k, Eigen::MatrixXd);
/// `X` holds the initial guess on entry (often precondition(B)) and the solution on exit. Stops
/// when every column's relative residual is <= tolerance or after maxIterations steps; a column
/// whose search direction loses positive curvature (p^T A p <= 0: A not SPD to working precision)
/// stops moving. Never throws for slow convergence: read the report.
template <class Multiply, class Precondition>
PCGReport preconditionedConjugateGradient(const Multiply& multiply, const Precondition& precondition,
                                          const Eigen::MatrixXd& B, Eigen::MatrixXd& X, int maxIterations,
                                          double tolerance) {
  require(X.rows() == B.rows() && X.cols() == B.cols(), "preconditionedConjugateGradient: X and B differ in size");
  require(maxIterations >= 0 && tolerance >= 0, "preconditionedConjugateGradient: need maxIterations >= 0, tolerance >= 0");
  const Eigen::Index k = B.cols();
  const Eigen::VectorXd bnorm = B.colwise().norm().transpose().cwiseMax(1e-300);
  auto relative = [&](const Eigen::MatrixXd& R) {
    return k == 0 ? 0.0 : (R.colwise().norm().transpose().array() / bnorm.array()).maxCoeff();
  };
  Eigen::MatrixXd R = B - multiply(X);
  PCGReport rep;
  rep.relativeResidual = relative(R);
  if (rep.relativeResidual <= tolerance || maxIterations == 0) {
    rep.converged = rep.relativeResidual <= tolerance;
    return rep;
  }
  Eigen::MatrixXd Z = precondition(R);
  Eigen::MatrixXd P = Z;
  Eigen::VectorXd rz = (R.array() * Z.array()).colwise().sum().transpose();
  while (rep.iterations < maxIterations && rep.relativeResidual > tolerance) {
    const Eigen::MatrixXd AP = multiply(P);
    for (Eigen::Index c = 0; c < k; ++c) {
      const double pAp = P.col(c).dot(AP.col(c));
      if (!(pAp > 0)) continue;
      const double a = rz(c) / pAp;
      X.col(c) += a * P.col(c);
      R.col(c) -= a * AP.col(c);
    }
    Z = precondition(R);
    for (Eigen::Index c = 0; c < k; ++c) {
      const double rzNew = R.col(c).dot(Z.col(c));
      const double beta = rz(c) > 0 ? rzNew / rz(c) : 0.0;
      P.col(c) = Z.col(c) + beta * P.col(c);
      rz(c) = rzNew;
    }
    ++rep.iterations;
    rep.relativeResidual = relative(R);
  }
  rep.converged = rep.relativeResidual <= tolerance;
  return rep;
}

}  // namespace morphage
