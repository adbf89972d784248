// AttributeVector (thesis 4.5-4.18) against explicit least squares: regression direction and
// intercept, change by a given amount, minimum-norm joint changes, underdetermined fits.
#include <morphage/core/error.hpp>
#include <morphage/model/attribute_vector.hpp>

#include <Eigen/Dense>

#include <cmath>

#include "model/model_support.hpp"
#include "support/test_support.hpp"

using modeltest::gaussian;
using modeltest::Random;

TEST_CASE("AttributeVector: regression direction, change by lambda, joint changes", "[model][attribute]") {
  Random rng(21);
  const Eigen::Index p = 200, m = 12;
  const Eigen::MatrixXd alphas = gaussian(p, m, rng);
  const Eigen::VectorXd wTrue = gaussian(m, 1, rng), w2True = gaussian(m, 1, rng);
  const Eigen::VectorXd age = (alphas * wTrue).array() + 40.0 + 0.01 * gaussian(p, 1, rng).array();
  const Eigen::VectorXd weight = (alphas * w2True).array() + 70.0;
  const auto a = morphage::AttributeVector<double>::fit(alphas, age);
  // Independent least squares with an explicit intercept column.
  Eigen::MatrixXd D(p, m + 1);
  D << alphas, Eigen::VectorXd::Ones(p);
  const Eigen::VectorXd sol = D.colPivHouseholderQr().solve(age);
  CHECK(a.direction().isApprox(sol.head(m), 1e-10));
  CHECK(a.intercept() == Approx(sol(m)).epsilon(1e-10));
  const Eigen::VectorXd x = gaussian(m, 1, rng);
  const Eigen::VectorXd y = a.change(x, 5.0);
  CHECK(a.value(y) - a.value(x) == Approx(5.0).epsilon(1e-12));            // 4.16
  CHECK((y - x).norm() == Approx(5.0 / a.direction().norm()).epsilon(1e-12));  // least-norm
  // Joint: age +10 with weight held fixed; the change is the minimum-norm one.
  const auto b = morphage::AttributeVector<double>::fit(alphas, weight);
  const Eigen::VectorXd z = morphage::AttributeVector<double>::jointChange({a, b}, x, {10.0, 0.0});
  CHECK(a.value(z) - a.value(x) == Approx(10.0).epsilon(1e-10));
  // A difference of two values of size |b.value(x)|: zero up to rounding relative to that size.
  CHECK(b.value(z) - b.value(x) == Approx(0.0).margin(1e-10 * std::abs(b.value(x))));
  Eigen::MatrixXd W(2, m);
  W << a.direction().transpose(), b.direction().transpose();
  const Eigen::VectorXd dz = z - x;
  // Minimum norm <=> dz lies in the row space of W.
  const Eigen::VectorXd inRow = W.transpose() * (W * W.transpose()).ldlt().solve(W * dz);
  CHECK((dz - inRow).norm() < 1e-10 * dz.norm());
  // Underdetermined fit (p < m) returns the minimum-norm solution that interpolates.
  const Eigen::MatrixXd few = alphas.topRows(6);
  const auto u = morphage::AttributeVector<double>::fit(few, age.head(6));
  for (Eigen::Index i = 0; i < 6; ++i) CHECK(u.value(few.row(i).transpose()) == Approx(age(i)).epsilon(1e-10));
  CHECK_THROWS_AS(morphage::AttributeVector<double>::jointChange({a, a}, x, {1.0, 2.0}), morphage::InvalidArgument);
}
