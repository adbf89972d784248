// ParzenMap3D cases from the 0.1 test suite (exact grid against the formula, fast path error,
// interpolation and kernel subtraction), kept until parzen_map3d.test.cpp covers them. Helper
// names carry a Legacy prefix so they cannot clash with that file in a unity batch.
#include <morphage/core/constants.hpp>
#include <morphage/core/random.hpp>
#include <morphage/wrinkle/parzen_map3d.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;

namespace {

using LegacyMap = ParzenMap3D<float>;

std::vector<LegacyMap::Sample> legacyClusterSamples(int n, int W, int H, std::uint64_t seed) {
  Random rng(seed);
  std::vector<LegacyMap::Sample> s;
  for (int i = 0; i < n; ++i) {
    // a few clusters with coherent angles, some near the borders and near phi = 0 / pi
    const int c = int(rng.uniformInt(4));
    const double cu[4] = {0.25 * W, 0.6 * W, 0.05 * W, 0.8 * W}, cv[4] = {0.3 * H, 0.7 * H, 0.5 * H, 0.1 * H};
    const double cp[4] = {0.1, 1.2, 3.1, 2.0};
    s.push_back({cu[c] + rng.normal(0, 0.08 * W), cv[c] + rng.normal(0, 0.05 * H), cp[c] + rng.normal(0, 0.2)});
  }
  return s;
}

}  // namespace

TEST_CASE("ParzenMap3D exact grid equals the formula; symmetry, periodicity, normalisation", "[wrinkle][parzen]") {
  const int W = 40, H = 30, A = 12;
  const auto s = legacyClusterSamples(60, W, H, 5);
  const LegacyMap ex = LegacyMap::build(s, W, H, A, 3.0, 1.5, LegacyMap::Method::Exact);
  Random rng(99);
  for (int k = 0; k < 200; ++k) {
    const int i = int(rng.uniformInt(W)), j = int(rng.uniformInt(H)), l = int(rng.uniformInt(A));
    const double ref = LegacyMap::evaluateExact(s, W, A, 3.0, 1.5, i + 0.5, j + 0.5, (l + 0.5) * kPi / A);
    REQUIRE(double(ex(i, j, l)) == Approx(ref).epsilon(1e-5).margin(1e-12));
    // mirror: (W - u, v, pi - phi) lands on cell (W-1-i, j, A-1-l)
    REQUIRE(double(ex(W - 1 - i, j, A - 1 - l)) == Approx(double(ex(i, j, l))).epsilon(1e-5).margin(1e-12));
  }
  // A single sample near phi = 0 spreads into the last bins (period pi).
  const LegacyMap one = LegacyMap::build({{20, 15, 0.01}}, W, H, A, 3.0, 1.5, LegacyMap::Method::Exact);
  REQUIRE(double(one(20, 15, A - 1)) > 0.3 * double(one(20, 15, 0)));
  // Integral over the grid (cell volume 1 x 1 x pi/A) is 1 for samples far from the borders.
  const LegacyMap mid = LegacyMap::build({{20, 15, 0.7}, {17, 14, 2.9}}, W, H, A, 2.0, 1.5, LegacyMap::Method::Fast);
  double sum = 0;
  for (float x : mid.data()) sum += double(x);
  REQUIRE(sum * kPi / A == Approx(1.0).epsilon(1e-4));
}

TEST_CASE("ParzenMap3D fast path equals the formula to 1e-3 of its maximum everywhere", "[wrinkle][parzen]") {
  const int W = 96, H = 80, A = 18;
  for (double sigmaS : {2.0, 4.0, 10.0}) {
    const auto s = legacyClusterSamples(400, W, H, std::uint64_t(sigmaS * 7));
    const LegacyMap fast = LegacyMap::build(s, W, H, A, sigmaS, 2.0);
    const LegacyMap ex = LegacyMap::build(s, W, H, A, sigmaS, 2.0, LegacyMap::Method::Exact);
    const double mx = double(ex.maximum());
    REQUIRE(mx > 0);
    double worst = 0;
    for (std::size_t k = 0; k < ex.data().size(); ++k)
      worst = std::max(worst, std::abs(double(fast.data()[k]) - double(ex.data()[k])));
    INFO("sigma_s " << sigmaS << " spacing " << fast.fastSpacing() << " worst/max " << worst / mx);
    REQUIRE(worst <= 1e-3 * mx);
    REQUIRE(worst <= LegacyMap::fastErrorBound(sigmaS, fast.fastSpacing(), 2.0) * mx + 1e-6 * mx);  // float rounding
  }
}

TEST_CASE("ParzenMap3D interpolation, kernel subtraction and HSV picture", "[wrinkle][parzen]") {
  const int W = 50, H = 40, A = 12;
  const auto s = legacyClusterSamples(100, W, H, 3);
  LegacyMap m = LegacyMap::build(s, W, H, A, 3.0, 1.5);
  for (int i : {0, 7, 49})
    for (int j : {0, 13, 39})
      for (int l : {0, 5, 11})
        REQUIRE(m.interpolate(i + 0.5, j + 0.5, (l + 0.5) * kPi / A) == Approx(double(m(i, j, l))).epsilon(1e-6).margin(1e-12));
  // periodic in phi
  REQUIRE(m.interpolate(20.3, 11.7, 0.05) == Approx(m.interpolate(20.3, 11.7, 0.05 + kPi)).epsilon(1e-9));
  // trilinear: midway between two cell centres along u is their mean
  REQUIRE(m.interpolate(11.0, 8.5, (3 + 0.5) * kPi / A) ==
          Approx(0.5 * (double(m(10, 8, 3)) + double(m(11, 8, 3)))).epsilon(1e-6));
  const double before = double(m(12, 12, 3));
  const float peak = m.maximum();
  m.subtractKernel(12.5, 12.5, (3 + 0.5) * kPi / A, 3.0, 1.5, double(peak) * 10);
  REQUIRE(double(m(12, 12, 3)) == 0.0);  // clamped
  for (float x : m.data()) REQUIRE(x >= 0.0f);
  LegacyMap z(W, H, A, 3.0, 1.5);
  z(5, 5, 2) = 1.0f;
  z.subtractKernel(5.5, 5.5, (2 + 0.5) * kPi / A, 3.0, 1.5, 0.25);
  REQUIRE(double(z(5, 5, 2)) == Approx(0.75).epsilon(1e-6));
  (void)before;
  const auto img = LegacyMap::build(s, W, H, A, 3.0, 1.5).hsvPicture();
  REQUIRE(img.width() == std::size_t(W));
  REQUIRE(img.height() == std::size_t(H));
  REQUIRE(img.channels() == 3);
  REQUIRE_THROWS_AS(LegacyMap::build({{NAN, 1, 1}}, W, H, A, 3, 1.5), InvalidArgument);
  REQUIRE_THROWS_AS(LegacyMap(0, 1, 1, 1, 1), InvalidArgument);
}
