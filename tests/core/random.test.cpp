#include <morphage/core/error.hpp>
#include <morphage/core/parallel_for.hpp>
#include <morphage/core/progress.hpp>
#include <morphage/core/random.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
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

TEST_CASE("parallel_for visits each index once and rethrows", "[core][parallel]") {
  std::vector<int> hits(10000, 0);
  parallel_for<int>(0, 10000, [&](int i) { hits[std::size_t(i)] += 1; });
  CHECK(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; }));
  CHECK_THROWS_AS(parallel_for<int>(0, 100, [](int i) { if (i == 57) throw InvalidArgument("57"); }), InvalidArgument);
  int calls = 0;
  parallel_for<int>(5, 5, [&](int) { ++calls; });
  CHECK(calls == 0);
}

TEST_CASE("progress callback cancels with Cancelled", "[core][progress]") {
  int seen = 0;
  ProgressCallback cb = [&](const Progress& p) { ++seen; return p.done < 3; };
  CHECK_NOTHROW(reportProgress(cb, "stage", 1, 10));
  CHECK_THROWS_AS(reportProgress(cb, "stage", 3, 10), Cancelled);
  CHECK(seen == 2);
  CHECK_NOTHROW(reportProgress(ProgressCallback{}, "none", 1, 1));
}

TEST_CASE("error hierarchy carries positions", "[core][error]") {
  const auto e = ParseError::atLine("a.obj", 12, "bad vertex");
  CHECK(std::string(e.what()) == "a.obj:12: bad vertex");
  CHECK(e.line() == 12);
  const auto b = ParseError::atByte("a.npy", 80, "truncated");
  CHECK(b.byteOffset() == 80);
  CHECK(std::string(b.what()).find("byte 80") != std::string::npos);
  try {
    throw IOError("x.png", "cannot open");
  } catch (const Error& err) {
    CHECK(std::string(err.what()) == "x.png: cannot open");
  }
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(2, 2);
  m(1, 0) = std::nan("");
  CHECK_THROWS_WITH(::morphage::detail::requireFinite(m, "samples"), Catch::Contains("(1, 0)"));
}
