// Tests for image/push_pull.hpp: known pixels unchanged, no hole left, a smooth function
// reconstructed in its holes (closed form).
#include <catch2/catch.hpp>

#include <morphage/core/random.hpp>
#include <morphage/image/push_pull.hpp>

#include <cmath>
#include <cstdint>

namespace {
double pushPullTestFn(double x, double y, std::size_t c) {
  return std::sin(2 * M_PI * x / 160.0 + 0.5 * double(c)) * std::cos(2 * M_PI * y / 120.0) + 0.002 * x;
}
}  // namespace

TEST_CASE("pushPullFill keeps known pixels, fills every hole, reconstructs a smooth function", "[image][push_pull]") {
  const std::size_t W = 129, H = 97, C = 3;
  morphage::Image<float> im(W, H, C);
  morphage::Image<std::uint8_t> mask(W, H, 1, 0);
  morphage::Random rng(7);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      const double dx = double(x) - 60, dy = double(y) - 50;
      const bool hole = dx * dx + dy * dy < 12 * 12 || (x > 100 && y < 20) || rng.uniform() < 0.5;
      mask(x, y) = hole ? 0 : 1;
      for (std::size_t c = 0; c < C; ++c) im(x, y, c) = hole ? std::nanf("") : float(pushPullTestFn(double(x), double(y), c));
    }
  const auto before = im;
  double lo = 1e9, hi = -1e9;
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x)
      if (mask(x, y)) lo = std::min(lo, double(im(x, y, 0))), hi = std::max(hi, double(im(x, y, 0)));
  morphage::pushPullFill(im.view(), morphage::ImageView<const std::uint8_t>(mask.view()));
  double maxErr = 0, bigHoleErr = 0;
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x)
      for (std::size_t c = 0; c < C; ++c) {
        REQUIRE(std::isfinite(im(x, y, c)));
        if (mask(x, y)) {
          REQUIRE(im(x, y, c) == before(x, y, c));
          continue;
        }
        // a convex combination of known values: never outside their range
        if (c == 0) REQUIRE((im(x, y, 0) >= lo - 1e-6 && im(x, y, 0) <= hi + 1e-6));
        const double e = std::abs(im(x, y, c) - pushPullTestFn(double(x), double(y), c));
        if (x > 100 && y < 20) continue;  // the corner hole needs extrapolation: range check only
        maxErr = std::max(maxErr, e);
        const double dx = double(x) - 60, dy = double(y) - 50;
        if (dx * dx + dy * dy < 144) bigHoleErr = std::max(bigHoleErr, e);
      }
  INFO("max error " << maxErr << ", in the radius-12 hole " << bigHoleErr << " (function range 2)");
  CHECK(maxErr < 0.11);
  CHECK(bigHoleErr < 0.11);
}

TEST_CASE("pushPullFill: a single known pixel fills everything with its value; bad input throws", "[image][push_pull]") {
  morphage::Image<double> im(17, 5, 2, 0.0);
  morphage::Image<std::uint8_t> mask(17, 5, 1, 0);
  mask(3, 4) = 1;
  im(3, 4, 0) = 2.5, im(3, 4, 1) = -1;
  const auto out = morphage::pushPull(morphage::ImageView<const double>(im.view()), morphage::ImageView<const std::uint8_t>(mask.view()));
  for (std::size_t y = 0; y < 5; ++y)
    for (std::size_t x = 0; x < 17; ++x) {
      CHECK(out(x, y, 0) == Approx(2.5));
      CHECK(out(x, y, 1) == Approx(-1.0));
    }
  mask(3, 4) = 0;
  CHECK_THROWS_AS(morphage::pushPullFill(im.view(), morphage::ImageView<const std::uint8_t>(mask.view())), morphage::InvalidArgument);
  morphage::Image<std::uint8_t> small(4, 4, 1, 1);
  CHECK_THROWS_AS(morphage::pushPullFill(im.view(), morphage::ImageView<const std::uint8_t>(small.view())), morphage::InvalidArgument);
}
