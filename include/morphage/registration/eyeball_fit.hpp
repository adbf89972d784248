/// \file eyeball_fit.hpp
/// Eyeball fitting (thesis 2.3): the regularised algebraic sphere fit of eq. 2.9,
///
///   argmin_{c, r} 1/n sum_i (|x_i - c|^2 - r^2)^2 + lambda_d (r - r_d)^2,
///
/// minimised by Levenberg-Marquardt (fitting/levenberg_marquardt.hpp) with the analytic
/// Jacobian, started from the linear algebraic fit; and the projection of the eye vertices onto
/// the sphere (eq. 2.10, written there without the "+ c", which we add: x~ = c + r (x - c)/|x - c|).
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <cmath>
#include <string>

#include "morphage/core/error.hpp"
#include "morphage/optim/levenberg_marquardt.hpp"
#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {

/// Options of fitSphere: the radius prior (r_d, lambda_d) of eq. 2.9; weight 0 = unregularised.
struct SphereFitOptions {
  double targetRadius = 0;  ///< r_d, in the points' units (used when weight > 0)
  double weight = 0;        ///< lambda_d >= 0
  LevenbergMarquardtOptions solver{};
};

/// The fitted sphere and how the fit went.
struct SphereFit {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0;
  int iterations = 0;     ///< Levenberg-Marquardt iterations
  double residual = 0;    ///< value of the objective (2.9) at the solution
  double rmsDistance = 0; ///< RMS geometric distance | |x_i - c| - r | (for judging the fit)
  bool converged = false;
};

/// Fits a sphere to the rows of `points` (#N by 3; N >= 4 points not all on one plane when
/// unregularised). Throws InvalidArgument for too few points, non-finite input or bad options.
template <class S>
SphereFit fitSphere(const PointMatrix<S>& points, const SphereFitOptions& options = {}) {
  const Eigen::Index n = points.rows();
  if (n < (options.weight > 0 ? 3 : 4))
    throw InvalidArgument("fitSphere: needs at least " + std::string(options.weight > 0 ? "3" : "4") + " points, got " + std::to_string(n));
  morphage::requireFinite(points, "fitSphere points");
  if (!(options.weight >= 0) || !std::isfinite(options.weight)) throw InvalidArgument("fitSphere: weight must be finite and >= 0");
  if (options.weight > 0 && !(options.targetRadius > 0)) throw InvalidArgument("fitSphere: a positive targetRadius is needed with weight > 0");
  // Work relative to the centroid (conditioning).
  const Eigen::Vector3d mean = points.template cast<double>().colwise().mean().transpose();
  Eigen::MatrixXd X = points.template cast<double>().rowwise() - mean.transpose();
  // Linear algebraic start: |x|^2 = 2 c.x + d, r^2 = d + |c|^2.
  Eigen::MatrixXd A(n, 4);
  A.leftCols(3) = 2.0 * X;
  A.col(3).setOnes();
  const Eigen::VectorXd b = X.rowwise().squaredNorm();
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  Eigen::VectorXd p(4);
  const double rms = std::sqrt(b.mean());
  if (qr.rank() == 4) {
    const Eigen::VectorXd s = qr.solve(b);
    p.head<3>() = s.head<3>();
    p(3) = std::sqrt(std::max(s(3) + s.head<3>().squaredNorm(), 1e-300));
  } else {  // coplanar: start behind the plane at the prior radius
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(X, Eigen::ComputeThinV);
    const Eigen::Vector3d normal = svd.matrixV().col(2);
    const double r0 = options.weight > 0 ? options.targetRadius : rms;
    p.head<3>() = -std::sqrt(std::max(r0 * r0 - rms * rms, 0.0)) * normal;
    p(3) = r0;
  }
  const double invSqrtN = 1.0 / std::sqrt(double(n));
  const double sl = std::sqrt(options.weight);
  const bool reg = options.weight > 0;
  auto f = [&](const Eigen::VectorXd& q, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    const Eigen::Vector3d c = q.head<3>();
    const double rad = q(3);
    r.resize(n + (reg ? 1 : 0));
    J.setZero(r.size(), 4);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d d = X.row(i).transpose() - c;
      r(i) = (d.squaredNorm() - rad * rad) * invSqrtN;
      J.row(i).head<3>() = -2.0 * invSqrtN * d.transpose();
      J(i, 3) = -2.0 * rad * invSqrtN;
    }
    if (reg) {
      r(n) = sl * (rad - options.targetRadius);
      J(n, 3) = sl;
    }
  };
  const auto rep = minimizeLevenbergMarquardt<double>(f, p, options.solver);
  SphereFit out;
  out.center = p.head<3>() + mean;
  out.radius = std::abs(p(3));
  out.iterations = rep.iterations;
  out.residual = 2.0 * rep.cost;  // 1/2 |r|^2 = objective / 2
  out.converged = rep.converged;
  double s2 = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double e = (X.row(i).transpose() - p.head<3>()).norm() - out.radius;
    s2 += e * e;
  }
  out.rmsDistance = std::sqrt(s2 / double(n));
  return out;
}

/// Eq. 2.10: every row moved radially onto the sphere, x~ = c + r (x - c) / |x - c|. A point at
/// the centre (no direction) throws InvalidArgument.
template <class S>
PointMatrix<S> projectOntoSphere(const PointMatrix<S>& points, const SphereFit& sphere) {
  morphage::requireFinite(points, "projectOntoSphere points");
  PointMatrix<S> out(points.rows(), 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d d = points.row(i).transpose().template cast<double>() - sphere.center;
    const double len = d.norm();
    if (!(len > 0)) throw InvalidArgument("projectOntoSphere: point " + std::to_string(i) + " is at the sphere's centre");
    out.row(i) = (sphere.center + sphere.radius * d / len).transpose().template cast<S>();
  }
  return out;
}

}  // namespace morphage
