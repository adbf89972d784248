/// \file levenberg_marquardt.hpp
/// Levenberg-Marquardt for nonlinear least squares min_x 1/2 ||r(x)||^2 (thesis 4.2: "a standard
/// optimization algorithm such as the Levenberg Marquardt"; 2.3 uses it for the sphere fit).
/// Generic: the caller supplies residuals and their Jacobian through one callback
/// `void f(const Vector& x, Vector& r, Matrix& J)` (r: m, J: m x n). Steps solve
/// (J^T J + mu D) dx = -J^T r with D = diag(J^T J) (Marquardt's scaling, floored) and Nielsen's
/// update of the damping mu.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "morphage/core/error.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/optim/nielsen_damping.hpp"

namespace morphage {


/// Stopping rules of Levenberg-Marquardt.
struct LevenbergMarquardtOptions {
  int maxIterations = 200;
  double gradientTolerance = 1e-12;  ///< stop when ||J^T r||_inf <= this * max(1, ||J0^T r0||_inf)
  double stepTolerance = 1e-14;      ///< stop when ||dx|| <= this * (||x|| + this)
  double functionTolerance = 1e-16;  ///< stop when the cost decreases by less than this (relative)
  double initialDamping = 1e-3;      ///< mu0 = this * max(diag(J^T J))
};

/// What the solver did; `cost` is 1/2 ||r||^2.
struct LevenbergMarquardtReport {
  int iterations = 0;
  int evaluations = 0;
  double initialCost = 0.0;
  double cost = 0.0;
  double gradientNorm = 0.0;  ///< ||J^T r||_inf at the end
  bool converged = false;
  std::string stopReason;     ///< "gradient", "step", "function", "iterations"
};

/// Minimises 1/2 ||r(x)||^2 from x (updated in place).
template <class Scalar, class F>
LevenbergMarquardtReport minimizeLevenbergMarquardt(F&& f, Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& x,
                                                    const LevenbergMarquardtOptions& opt = {},
                                                    const ProgressCallback& progress = {}) {
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  morphage::requireFinite(x, "minimizeLevenbergMarquardt: start point");
  LevenbergMarquardtReport rep;
  const Eigen::Index n = x.size();
  Vector r, rNew;
  Matrix J, JNew;
  f(x, r, J);
  rep.evaluations = 1;
  morphage::require(J.rows() == r.size() && J.cols() == n,
                  "minimizeLevenbergMarquardt: Jacobian is " + std::to_string(J.rows()) + " x " +
                      std::to_string(J.cols()) + ", expected " + std::to_string(r.size()) + " x " + std::to_string(n));
  if (!r.allFinite() || !J.allFinite()) throw NumericalError("minimizeLevenbergMarquardt: residuals not finite at the start");
  double cost = 0.5 * double(r.squaredNorm());
  rep.initialCost = cost;
  Matrix A = J.transpose() * J;
  Vector g = J.transpose() * r;
  const double gScale = std::max(1.0, double(g.cwiseAbs().maxCoeff()));
  NielsenDamping damping{opt.initialDamping * std::max(1e-300, double(A.diagonal().maxCoeff()))};
  double& mu = damping.mu;
  auto finish = [&](const char* why, bool ok) {
    rep.cost = cost;
    rep.gradientNorm = n ? double(g.cwiseAbs().maxCoeff()) : 0.0;
    rep.converged = ok;
    rep.stopReason = why;
    return rep;
  };
  if (n == 0 || g.cwiseAbs().maxCoeff() <= opt.gradientTolerance * gScale) return finish("gradient", true);
  for (rep.iterations = 0; rep.iterations < opt.maxIterations; ++rep.iterations) {
    reportProgress(progress, "Levenberg-Marquardt", std::size_t(rep.iterations), std::size_t(opt.maxIterations));
    Matrix H = A;
    const Scalar dmax = std::max(A.diagonal().maxCoeff(), Scalar(1e-30));
    for (Eigen::Index i = 0; i < n; ++i) H(i, i) += Scalar(mu) * std::max(A(i, i), Scalar(1e-10) * dmax);
    Eigen::LLT<Matrix> llt(H);
    if (llt.info() != Eigen::Success) {
      damping.rejected();
      continue;
    }
    const Vector dx = -llt.solve(g);
    if (double(dx.norm()) <= opt.stepTolerance * (double(x.norm()) + opt.stepTolerance)) return finish("step", true);
    const Vector xNew = x + dx;
    f(xNew, rNew, JNew);
    ++rep.evaluations;
    const double costNew = rNew.allFinite() ? 0.5 * double(rNew.squaredNorm()) : std::numeric_limits<double>::infinity();
    // Gain ratio: actual over predicted decrease of the linear model.
    const double predicted = -double(dx.dot(g)) - 0.5 * double(dx.dot(A * dx));
    const double rho = predicted > 0 ? (cost - costNew) / predicted : -1.0;
    if (rho > 0 && std::isfinite(costNew)) {
      const double decrease = cost - costNew;
      x = xNew;
      r.swap(rNew);
      J.swap(JNew);
      cost = costNew;
      A.noalias() = J.transpose() * J;
      g.noalias() = J.transpose() * r;
      damping.accepted(rho);
      if (g.cwiseAbs().maxCoeff() <= opt.gradientTolerance * gScale) {
        ++rep.iterations;
        return finish("gradient", true);
      }
      if (decrease <= opt.functionTolerance * std::max(1.0, cost)) {
        ++rep.iterations;
        return finish("function", true);
      }
    } else {
      damping.rejected();
      if (!std::isfinite(mu) || mu > 1e300) return finish("step", double(g.cwiseAbs().maxCoeff()) <= 1e3 * opt.gradientTolerance * gScale);
    }
  }
  return finish("iterations", false);
}

}  // namespace morphage
