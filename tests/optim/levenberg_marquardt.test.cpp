// Levenberg-Marquardt against exact answers: an exponential model from noiseless samples and a
// geometric sphere fit to points of a known sphere.
#include <morphage/core/random.hpp>
#include <morphage/optim/levenberg_marquardt.hpp>

#include <Eigen/Core>

#include <cmath>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("Levenberg-Marquardt fits an exponential model and a sphere", "[optim][lm]") {
  // y = p0 exp(p1 t) + p2 from noiseless samples: the exact parameters.
  const Eigen::Vector3d truth(2.5, -1.3, 0.7);
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(40, 0, 3);
  auto f = [&](const Eigen::VectorXd& p, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    r.resize(t.size());
    J.resize(t.size(), 3);
    for (Eigen::Index i = 0; i < t.size(); ++i) {
      const double e = std::exp(p[1] * t[i]);
      r[i] = p[0] * e + p[2] - (truth[0] * std::exp(truth[1] * t[i]) + truth[2]);
      J(i, 0) = e;
      J(i, 1) = p[0] * t[i] * e;
      J(i, 2) = 1;
    }
  };
  Eigen::VectorXd p = Eigen::Vector3d(1, 0, 0);
  const auto rep = minimizeLevenbergMarquardt<double>(f, p);
  CAPTURE(rep.iterations, rep.stopReason);
  REQUIRE(rep.converged);
  REQUIRE((p - truth).norm() < 1e-8);
  // Geometric sphere fit: r_i = |x_i - c| - R on points of a known sphere.
  Random rng(5);
  const Eigen::Vector3d c0(0.3, -1.0, 2.0);
  const double R0 = 1.7;
  Eigen::MatrixXd P(3, 50);
  for (int i = 0; i < 50; ++i) {
    Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
    P.col(i) = c0 + R0 * v.normalized();
  }
  auto sphere = [&](const Eigen::VectorXd& q, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    r.resize(50);
    J.resize(50, 4);
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d d = P.col(i) - q.head<3>();
      const double n = d.norm();
      r[i] = n - q[3];
      J.row(i) << -d.transpose() / n, -1;
    }
  };
  Eigen::VectorXd q(4);
  q << 0, 0, 0, 1;
  const auto srep = minimizeLevenbergMarquardt<double>(sphere, q);
  REQUIRE(srep.converged);
  REQUIRE((q.head<3>() - c0).norm() < 1e-8);
  REQUIRE(q[3] == Approx(R0).epsilon(1e-10));
}
