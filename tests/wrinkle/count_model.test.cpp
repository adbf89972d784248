// WrinkleCountModel (thesis 5.9-5.10): the fitted mean and variance polynomials of synthetic
// counts, draws with the model's mean, rejection of unusable input.
#include <morphage/core/random.hpp>
#include <morphage/wrinkle/count_model.hpp>

#include <cmath>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("WrinkleCountModel recovers the polynomials of eq. 5.9-5.10", "[wrinkle][count]") {
  Random rng(1);
  std::vector<double> ages, counts;
  for (int i = 0; i < 20000; ++i) {
    const double a = rng.uniform(20, 85);
    const double m = 0.004 * a * a + 0.1 * a, v = 0.002 * a * a + 0.05 * a;
    ages.push_back(a);
    counts.push_back(rng.normal(m, std::sqrt(v)));
  }
  const auto cm = WrinkleCountModel::fit(ages, counts);
  REQUIRE(cm.meanCoefficients().size() == 3);
  REQUIRE(cm.meanCoefficients()[0] == 0.0);
  REQUIRE(cm.meanCoefficients()[2] == Approx(0.004).epsilon(0.03));
  REQUIRE(cm.meanCoefficients()[1] == Approx(0.1).epsilon(0.1));
  REQUIRE(cm.mean(60) == Approx(0.004 * 3600 + 6).epsilon(0.01));
  REQUIRE(cm.variance(60) == Approx(0.002 * 3600 + 3).epsilon(0.1));
  // draws have the model's mean
  Random r2(5);
  double s = 0;
  for (int i = 0; i < 20000; ++i) s += cm.draw(60, r2);
  REQUIRE(s / 20000 == Approx(cm.mean(60)).epsilon(0.01));
  REQUIRE_THROWS_AS(WrinkleCountModel::fit({1, 1, 1}, {1, 2, 3}), InvalidArgument);
}
