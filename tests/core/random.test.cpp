// Random: the mt19937_64 stream, moments of uniform and normal draws, unbiased integers, seeds.
#include <morphage/core/error.hpp>
#include <morphage/core/random.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("Random: mt19937_64 stream matches the standard's 10000th value", "[core][random]") {
  // The C++ standard fixes mt19937_64's 10000th output for the default seed: 9981545732273789042.
  Random r;
  std::uint64_t x = 0;
  for (int i = 0; i < 10000; ++i) x = r.bits();
  CHECK(x == 9981545732273789042ull);
}

TEST_CASE("Random: uniform and normal moments", "[core][random]") {
  Random r(42);
  const int n = 200000;
  double su = 0, su2 = 0, sn = 0, sn2 = 0, sn4 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    su += u;
    su2 += u * u;
    const double g = r.normal();
    sn += g;
    sn2 += g * g;
    sn4 += g * g * g * g;
  }
  CHECK(su / n == Approx(0.5).margin(0.005));
  CHECK(su2 / n - std::pow(su / n, 2) == Approx(1.0 / 12).margin(0.002));
  CHECK(sn / n == Approx(0.0).margin(0.01));
  CHECK(sn2 / n == Approx(1.0).margin(0.01));
  CHECK(sn4 / n == Approx(3.0).margin(0.06));  // kurtosis of a Gaussian
}

TEST_CASE("Random: uniformInt is unbiased and in range", "[core][random]") {
  Random r(7);
  std::vector<int> counts(6, 0);
  for (int i = 0; i < 60000; ++i) {
    const auto k = r.uniformInt(6);
    REQUIRE(k < 6);
    ++counts[k];
  }
  for (int c : counts) CHECK(std::abs(c - 10000) < 400);
  CHECK_THROWS_AS(r.uniformInt(0), InvalidArgument);
}

TEST_CASE("Random: same seed repeats, derived seeds differ", "[core][random]") {
  Random a(123), b(123);
  for (int i = 0; i < 100; ++i) REQUIRE(a.normal() == b.normal());
  CHECK(Random::deriveSeed(1, 0) != Random::deriveSeed(1, 1));
  CHECK(Random::deriveSeed(1, 0) == Random::deriveSeed(1, 0));
}
