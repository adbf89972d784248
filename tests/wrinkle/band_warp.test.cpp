// Band warping (thesis 5.5.3): a straight band on the pixel grid is warped exactly; a curved band
// over a smooth analytic map is warped into the band within the bilinear interpolation bound of
// the exact p_tex(u, v), and back into texture space within twice that bound, with every texel
// well inside the band covered; bad input is refused.
#include <catch2/catch.hpp>

#include <morphage/core/random.hpp>
#include <morphage/wrinkle/band_warp.hpp>

#include <cmath>
#include <vector>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace {

using BandWarpTestBand = morphage::BezierBand<double>;

// A cubic Bezier approximation of a circular arc (4 segments of 22.5 degrees each).
BandWarpTestBand bandWarpTestArc(const Eigen::Vector2d& centre, double radius, double a0, double a1, double width) {
  const int segs = 4;
  BandWarpTestBand::Points cp;
  const double da = (a1 - a0) / segs, k = 4.0 / 3.0 * std::tan(da / 4);
  for (int s = 0; s < segs; ++s) {
    const double t0 = a0 + s * da, t1 = t0 + da;
    const Eigen::Vector2d p0 = centre + radius * Eigen::Vector2d(std::cos(t0), std::sin(t0));
    const Eigen::Vector2d p3 = centre + radius * Eigen::Vector2d(std::cos(t1), std::sin(t1));
    const Eigen::Vector2d d0(-std::sin(t0), std::cos(t0)), d1(-std::sin(t1), std::cos(t1));
    if (s == 0) cp.push_back(p0);
    cp.push_back(p0 + k * radius * d0);
    cp.push_back(p3 - k * radius * d1);
    cp.push_back(p3);
  }
  return BandWarpTestBand(cp, width);
}

// Smooth test map in texture pixels (pixel centres at x + 0.5): two channels.
double bandWarpTestT(double x, double y, int c) {
  return c == 0 ? std::sin(0.2 * x + 0.3) * std::cos(0.15 * y) : 0.5 * std::cos(0.12 * x - 0.1 * y);
}
// Bilinear interpolation error bound of one resampling on the unit pixel grid:
// (max|T_xx| + max|T_yy|) / 8, here for channel 0 (the larger).
constexpr double bandWarpTestBilinearBound = (0.2 * 0.2 + 0.15 * 0.15) / 8.0;

}  // namespace

TEST_CASE("BandWarp: a straight band on the pixel grid warps exactly, both ways", "[wrinkle][band_warp]") {
  // A horizontal curve through y = 20 from x = 10 to x = 110 with width 8: band pixel (i, j) is
  // centred exactly on texel (10 + i, 16 + j).
  const BandWarpTestBand band({{10, 20}, {40, 20}, {80, 20}, {110, 20}}, 8.0);
  const morphage::BandWarp warp(band);
  REQUIRE(warp.length() == 100);
  REQUIRE(warp.width() == 8);
  morphage::Image<double> tex(128, 40, 3);
  morphage::Random rng(4);
  for (double& v : tex.pixels()) v = rng.uniform();
  const auto b = warp.toBand(tex.view());
  REQUIRE(b.values.width() == 100);
  REQUIRE(b.values.height() == 8);
  REQUIRE(b.values.channels() == 3);
  double maxErr = 0;
  for (std::size_t j = 0; j < 8; ++j)
    for (std::size_t i = 0; i < 100; ++i) {
      REQUIRE(b.mask(i, j) == 1);
      for (std::size_t c = 0; c < 3; ++c) maxErr = std::max(maxErr, std::abs(b.values(i, j, c) - tex(10 + i, 16 + j, c)));
    }
  CHECK(maxErr < 1e-7);  // arc-length inversion to ~1e-9 px
  const auto back = warp.toTexture(b.values.view(), 128, 40);
  std::size_t covered = 0;
  maxErr = 0;
  for (std::size_t y = 0; y < 40; ++y)
    for (std::size_t x = 0; x < 128; ++x) {
      const bool inside = x >= 10 && x < 110 && y >= 16 && y < 24;
      if (!back.mask(x, y)) {
        CHECK(!inside);
        continue;
      }
      ++covered;
      for (std::size_t c = 0; c < 3; ++c) maxErr = std::max(maxErr, std::abs(back.values(x, y, c) - tex(x, y, c)));
    }
  CHECK(covered == 800);
  CHECK(maxErr < 1e-7);  // arc-length inversion to ~1e-9 px
}

TEST_CASE("BandWarp: a curved band round trip stays within the bilinear error", "[wrinkle][band_warp]") {
  // Arcs of radius R over 90 degrees, w px wide, on a 160 x 160 map: the thesis-like case (60, 12),
  // a thin and a wide band, and one curved enough to stretch the band's outer pixels by 20 %.
  const auto rw = GENERATE(values<std::pair<double, double>>({{60, 12}, {40, 6}, {120, 20}, {35, 14}}));
  const Eigen::Vector2d centre(20, 25);
  const double R = rw.first, w = rw.second;
  INFO("radius " << R << ", width " << w);
  const BandWarpTestBand band = bandWarpTestArc(centre, R, 0.15, 0.15 + M_PI / 2, w);
  const std::size_t S = 160;
  morphage::Image<float> tex(S, S, 2);
  for (std::size_t y = 0; y < S; ++y)
    for (std::size_t x = 0; x < S; ++x)
      for (int c = 0; c < 2; ++c) tex(x, y, std::size_t(c)) = float(bandWarpTestT(x + 0.5, y + 0.5, c));
  const morphage::BandWarp warp(band);
  CHECK(warp.length() == std::size_t(std::lround(band.length())));
  const auto b = warp.toBand(tex.view());
  // Into the band: the sample at band pixel (i, j) is T at the exact p_tex(u, v), up to one
  // bilinear interpolation (the mesh follows the curve to far below a pixel).
  double maxBand = 0;
  for (std::size_t j = 0; j < warp.width(); ++j)
    for (std::size_t i = 0; i < warp.length(); ++i) {
      REQUIRE(b.mask(i, j) == 1);
      const Eigen::Vector2d p = band.bandPoint((i + 0.5) / double(warp.length()), (j + 0.5) / double(warp.width()));
      for (int c = 0; c < 2; ++c) maxBand = std::max(maxBand, std::abs(b.values(i, j, std::size_t(c)) - bandWarpTestT(p.x(), p.y(), c)));
    }
  INFO("into the band: max error " << maxBand << ", bilinear bound " << bandWarpTestBilinearBound);
  CHECK(maxBand <= 1.05 * bandWarpTestBilinearBound + 1e-6);
  // And back: covered texels equal the input up to the two resamplings (the band's pixels are
  // stretched by up to 1 + w / (2 R) across the arc, hence the margin on twice the bound).
  const auto back = warp.toTexture(b.values.view(), S, S);
  double maxBack = 0, sq = 0;
  std::size_t n = 0, missed = 0;
  for (std::size_t y = 0; y < S; ++y)
    for (std::size_t x = 0; x < S; ++x) {
      const Eigen::Vector2d q(x + 0.5, y + 0.5);
      const double r = (q - centre).norm(), a = std::atan2(q.y() - centre.y(), q.x() - centre.x());
      const bool wellInside = std::abs(r - R) < w / 2 - 1.5 && a > 0.15 + 0.04 && a < 0.15 + M_PI / 2 - 0.04;
      if (!back.mask(x, y)) {
        missed += wellInside ? 1 : 0;
        continue;
      }
      CHECK(std::abs(r - R) <= w / 2 + 1.0);  // nothing outside the band
      for (int c = 0; c < 2; ++c) {
        const double e = back.values(x, y, std::size_t(c)) - tex(x, y, std::size_t(c));
        maxBack = std::max(maxBack, std::abs(e));
        sq += e * e, ++n;
      }
    }
  INFO("round trip: max error " << maxBack << ", RMS " << std::sqrt(sq / double(n)) << ", over " << n / 2 << " texels");
  CHECK(missed == 0);
  CHECK(double(n / 2) >= 0.8 * R * M_PI / 2 * (w - 3));  // about the band's area
  CHECK(maxBack <= 2.5 * bandWarpTestBilinearBound);
  CHECK(std::sqrt(sq / double(n)) <= bandWarpTestBilinearBound);
  // The same bits at one thread.
#if defined(_OPENMP)
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto back1 = warp.toTexture(warp.toBand(tex.view()).values.view(), S, S);
  omp_set_num_threads(threads);
  CHECK(back1.values.pixels() == back.values.pixels());
  CHECK(back1.mask.pixels() == back.mask.pixels());
#endif
}

TEST_CASE("BandWarp: bad input is refused with the reason", "[wrinkle][band_warp]") {
  const BandWarpTestBand band({{10, 20}, {40, 20}, {80, 20}, {110, 20}}, 8.0);
  CHECK_THROWS_WITH(morphage::BandWarp(BandWarpTestBand({{10, 20}, {40, 20}, {80, 20}, {110, 20}}, 0.0)),
                    Catch::Contains("zero width"));
  CHECK_THROWS_WITH(morphage::BandWarp(BandWarpTestBand({{10, 20}, {10, 20}, {10, 20}, {10, 20}}, 4.0)),
                    Catch::Contains("zero length"));
  CHECK_THROWS_AS(morphage::BandWarp(band, 0, 0, 0.0), morphage::InvalidArgument);
  const morphage::BandWarp warp(band);
  morphage::Image<float> wrong(50, 8, 1);
  CHECK_THROWS_WITH(warp.toTexture(wrong.view(), 128, 40), Catch::Contains("50 x 8") && Catch::Contains("100 x 8"));
  morphage::Image<float> tex(128, 40, 1, 0.5f);
  tex(7, 3) = std::nanf("");
  CHECK_THROWS_WITH(warp.toBand(tex.view()), Catch::Contains("non-finite") && Catch::Contains("(7, 3)"));
  morphage::Image<float> bandImg(100, 8, 1, 0.f);
  CHECK_THROWS_WITH(warp.toTexture(bandImg.view(), 0, 40), Catch::Contains("empty"));
  CHECK_THROWS_WITH(warp.toTexture(bandImg.view(), 100000, 40), Catch::Contains("absurdly"));
  // A band reaching outside the texture: those band pixels are masked out, not extrapolated.
  morphage::Image<float> small(60, 40, 1, 1.f);
  const auto b = warp.toBand(small.view());
  CHECK(b.mask(10, 4) == 1);
  CHECK(b.mask(90, 4) == 0);
  CHECK(b.values(90, 4) == 0.f);
}
