// LinearRegression: an exact linear attribute is recovered; ridge regularisation shrinks.
#include <morphage/learn/linear_regression.hpp>

#include "learn/learn_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using learntest::makeData;
using learntest::RowMatrix;

TEST_CASE("linear regression recovers an exact linear attribute", "[learn][linear]") {
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(80, 6, 41, X, y);
  Eigen::VectorXd w(6);
  w << 1, -2, 0.5, 3, 0, 4;
  const Eigen::VectorXd a = (X * w).array() + 7.0;
  const auto lr = LinearRegression<double>::fit(X, a);
  REQUIRE((lr.weights - w).norm() < 1e-10 * w.norm());  // rounding scales with the weights
  REQUIRE(lr.bias == Approx(7.0).epsilon(1e-12));
  // Ridge shrinks the weights.
  const auto rr = LinearRegression<double>::fit(X, a, 100.0);
  REQUIRE(rr.weights.norm() < w.norm());
}
