// L-BFGS against analytic minima: the Rosenbrock function (2 and 10 dimensions, double and
// float) and a positive definite quadratic.
#include <morphage/core/random.hpp>
#include <morphage/optim/lbfgs.hpp>

#include <Eigen/Dense>

#include "support/test_support.hpp"

using namespace morphage;

namespace {

double rosenbrock(const Eigen::VectorXd& x, Eigen::VectorXd& g) {
  double f = 0;
  g.setZero(x.size());
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i) {
    const double a = x[i + 1] - x[i] * x[i], b = 1 - x[i];
    f += 100 * a * a + b * b;
    g[i] += -400 * a * x[i] - 2 * b;
    g[i + 1] += 200 * a;
  }
  return f;
}

}  // namespace

TEST_CASE("L-BFGS finds the Rosenbrock minimum and a quadratic's solution", "[optim][lbfgs]") {
  for (int n : {2, 10}) {
    Eigen::VectorXd x = Eigen::VectorXd::Constant(n, -1.2);
    x[n - 1] = 1.0;
    const auto rep = minimizeLBFGS<double>(rosenbrock, x);
    CAPTURE(n, rep.iterations, rep.stopReason, rep.energy);
    REQUIRE(rep.converged);
    REQUIRE((x.array() - 1).abs().maxCoeff() < 1e-6);
    REQUIRE(rep.energy < 1e-12);
  }
  // f = 1/2 x^T A x - b^T x: solution A^-1 b.
  Random r(3);
  Eigen::MatrixXd Q(30, 30);
  for (Eigen::Index i = 0; i < Q.size(); ++i) Q.data()[i] = r.normal();
  const Eigen::MatrixXd A = Q * Q.transpose() + Eigen::MatrixXd::Identity(30, 30);
  Eigen::VectorXd b(30);
  for (int i = 0; i < 30; ++i) b[i] = r.normal();
  auto quad = [&](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    g = A * x - b;
    return 0.5 * x.dot(A * x) - b.dot(x);
  };
  Eigen::VectorXd x = Eigen::VectorXd::Zero(30);
  const auto rep = minimizeLBFGS<double>(quad, x);
  REQUIRE(rep.converged);
  REQUIRE((x - A.ldlt().solve(b)).norm() < 1e-7 * b.norm());
  // Float works too.
  Eigen::VectorXf xf = Eigen::VectorXf::Constant(2, -1.2f);
  auto rosf = [](const Eigen::VectorXf& v, Eigen::VectorXf& g) {
    Eigen::VectorXd vd = v.cast<double>(), gd;
    const double f = rosenbrock(vd, gd);
    g = gd.cast<float>();
    return float(f);
  };
  LBFGSOptions o;
  o.gradientTolerance = 1e-5;
  minimizeLBFGS<float>(rosf, xf, o);
  REQUIRE((xf.array() - 1).abs().maxCoeff() < 1e-2);
}
