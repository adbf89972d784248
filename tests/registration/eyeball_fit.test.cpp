// Eyeball (sphere) fit, thesis 2.9-2.10: a noisy partial cap recovers the sphere within the noise
// level, the result is a stationary point of the objective, the radius prior, the projection.
#include <morphage/core/constants.hpp>
#include <morphage/core/random.hpp>
#include <morphage/registration/eyeball_fit.hpp>

#include <Eigen/Core>

#include <cmath>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("Sphere fit recovers a known sphere from noisy partial points within the noise level", "[registration][sphere]") {
  Random rng(21);
  const Eigen::Vector3d c(3.0, -2.0, 10.0);
  const double R = 12.0, sigma = 0.1;  // mm: an eyeball, 0.1 mm scanner noise
  PointMatrix<double> P(600, 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    // a cap of half-angle 60 degrees around +z (the visible part of an eye)
    Eigen::Vector3d d;
    do d = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    while (d.z() < std::cos(kPi / 3));
    P.row(i) = (c + R * d + Eigen::Vector3d(rng.normal(0, sigma), rng.normal(0, sigma), rng.normal(0, sigma))).transpose();
  }
  const SphereFit f = fitSphere(P);
  INFO("centre error " << (f.center - c).norm() << " radius error " << std::abs(f.radius - R));
  CHECK(f.converged);
  CHECK((f.center - c).norm() < sigma);
  CHECK(std::abs(f.radius - R) < sigma);
  CHECK(f.rmsDistance < 1.5 * sigma);
  // LM reached the minimum of (2.9): the gradient vanishes (finite differences of the objective)
  auto obj = [&](const Eigen::Vector3d& cc, double r) {
    double s = 0;
    for (Eigen::Index i = 0; i < P.rows(); ++i) s += std::pow((P.row(i).transpose() - cc).squaredNorm() - r * r, 2);
    return s / double(P.rows());
  };
  CHECK(f.residual == Approx(obj(f.center, f.radius)).epsilon(1e-9));
  const double h = 1e-5;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e(k) = h;
    CHECK(std::abs(obj(f.center + e, f.radius) - obj(f.center - e, f.radius)) / (2 * h) < 1e-4 * (1 + f.residual));
  }
  // the radius prior pulls a tiny cap's radius to the prior
  SphereFitOptions o;
  o.targetRadius = 16.0;
  o.weight = 1e6;
  CHECK(std::abs(fitSphere(P, o).radius - 16.0) < 0.05);
  // projection (2.10) puts points on the sphere, along their rays from the centre
  const PointMatrix<double> Q = projectOntoSphere(P, f);
  for (Eigen::Index i = 0; i < Q.rows(); ++i) {
    CHECK((Q.row(i).transpose() - f.center).norm() == Approx(f.radius));
    CHECK((Q.row(i).transpose() - f.center).normalized().dot((P.row(i).transpose() - f.center).normalized()) == Approx(1.0));
  }
  CHECK_THROWS_AS(fitSphere(PointMatrix<double>(P.topRows(3))), InvalidArgument);
}
