// Wrinkle segments (thesis 5.5.4, Figure 5.15): counts and band lengths; cutting a band and
// concatenating its own segments gives the band back (the cross-fade weights sum to one); the
// ends fade to flat skin; mirroring is an involution; sizes are checked.
#include <catch2/catch.hpp>

#include <morphage/core/random.hpp>
#include <morphage/wrinkle/wrinkle_segments.hpp>

#include <cmath>
#include <vector>

TEST_CASE("WrinkleSegmenter: length-dependent segment counts and band lengths", "[wrinkle][segments]") {
  const morphage::WrinkleSegmenter seg;  // 64 x 64, overlap 16 (thesis Table 5.1)
  CHECK(seg.stride() == 48);
  CHECK(seg.segmentCount(0.0) == 1);
  CHECK(seg.segmentCount(40.0) == 1);
  CHECK(seg.segmentCount(64.0) == 1);
  CHECK(seg.segmentCount(112.0) == 2);  // 2 x 48 + 16
  CHECK(seg.segmentCount(300.0) == 6);  // (300 - 16) / 48 = 5.9
  CHECK(seg.bandLength(1) == 64);
  CHECK(seg.bandLength(6) == 304);
  // the warp of a curve is as long as its segments span and segmentWidth rows wide
  const morphage::BezierBand<double> band({{10, 50}, {100, 60}, {200, 40}, {300, 50}}, 10.0);
  const auto warp = seg.bandWarp(band);
  CHECK(warp.length() == seg.bandLength(seg.segmentCount(band.length())));
  CHECK(warp.width() == 64);
  CHECK_THROWS_AS(seg.segmentCount(std::nan("")), morphage::InvalidArgument);
  CHECK_THROWS_WITH(morphage::WrinkleSegmenter(16, 16, 16), Catch::Contains("overlap"));
  CHECK_THROWS_AS(morphage::WrinkleSegmenter(1, 16, 0), morphage::InvalidArgument);
}

TEST_CASE("WrinkleSegmenter: cut and concatenate give the band back; the ends fade to flat skin", "[wrinkle][segments]") {
  for (const auto& sizes : std::vector<std::array<std::size_t, 3>>{{64, 64, 16}, {32, 12, 8}, {20, 6, 12}, {16, 8, 0}}) {
    const morphage::WrinkleSegmenter seg(sizes[0], sizes[1], sizes[2]);
    INFO("segment " << sizes[0] << " x " << sizes[1] << ", overlap " << sizes[2]);
    for (const std::size_t n : {std::size_t(1), std::size_t(2), std::size_t(5)}) {
      morphage::Image<float> band(seg.bandLength(n), seg.segmentWidth(), 3);
      morphage::Random rng(n);
      for (float& v : band.pixels()) v = float(rng.uniform());
      const auto parts = seg.cut(band.view());
      REQUIRE(parts.size() == n);
      for (std::size_t k = 0; k < n; ++k) {  // segment k starts k strides in
        CHECK(parts[k](0, 0, 1) == band(k * seg.stride(), 0, 1));
        CHECK(parts[k](seg.segmentLength() - 1, seg.segmentWidth() - 1, 2) ==
              band(k * seg.stride() + seg.segmentLength() - 1, seg.segmentWidth() - 1, 2));
      }
      const auto whole = seg.concatenate(parts, {0.f}, false);
      REQUIRE(whole.width() == band.width());
      double maxErr = 0;
      for (std::size_t i = 0; i < band.size(); ++i) maxErr = std::max(maxErr, double(std::abs(whole.data()[i] - band.data()[i])));
      CHECK(maxErr < 1e-6);
      // with faded ends: flat at the very ends, untouched from `overlap` pixels inwards
      const auto faded = seg.concatenate(parts, {1.f, 2.f, 3.f});
      const std::size_t O = seg.overlap(), L = band.width();
      for (std::size_t y = 0; y < seg.segmentWidth(); ++y)
        for (std::size_t c = 0; c < 3; ++c) {
          if (O > 0) {
            CHECK(std::abs(faded(0, y, c) - float(c + 1)) < 0.05f * (std::abs(band(0, y, c) - float(c + 1)) + 1e-3f));
            CHECK(std::abs(faded(L - 1, y, c) - float(c + 1)) < 0.05f * (std::abs(band(L - 1, y, c) - float(c + 1)) + 1e-3f));
          }
          for (std::size_t x = O; x + O < L; ++x) CHECK(std::abs(faded(x, y, c) - band(x, y, c)) < 1e-6f);
        }
    }
  }
}

TEST_CASE("WrinkleSegmenter: cross-fades blend different segments smoothly; mirroring", "[wrinkle][segments]") {
  const morphage::WrinkleSegmenter seg(32, 4, 8);
  // two constant segments, 0 and 1: the overlap ramps monotonically from 0 to 1
  std::vector<morphage::Image<double>> parts{morphage::Image<double>(32, 4, 1, 0.0), morphage::Image<double>(32, 4, 1, 1.0)};
  const auto b = seg.concatenate(parts, {0.0}, false);
  REQUIRE(b.width() == 56);
  for (std::size_t x = 0; x < 24; ++x) CHECK(b(x, 2) == 0.0);
  for (std::size_t x = 32; x < 56; ++x) CHECK(b(x, 2) == Approx(1.0));
  for (std::size_t x = 24; x < 32; ++x) {
    CHECK(b(x, 2) > b(x - 1, 2));
    CHECK(b(x, 2) < b(x + 1, 2) + 1e-12);
  }
  for (std::size_t i = 0; i < 8; ++i) CHECK(b(24 + i, 1) + b(31 - i, 1) == Approx(1.0));  // symmetric ramp
  // mirroring
  morphage::Image<float> s(5, 3, 2);
  morphage::Random rng(2);
  for (float& v : s.pixels()) v = float(rng.uniform());
  const auto m = morphage::WrinkleSegmenter::mirrored(s);
  CHECK(m[0].pixels() == s.pixels());
  CHECK(m[1](4, 1, 1) == s(0, 1, 1));
  CHECK(m[2](1, 2, 0) == s(1, 0, 0));
  CHECK(m[3](4, 2, 1) == s(0, 0, 1));
  CHECK(morphage::WrinkleSegmenter::mirrored(m[1])[1].pixels() == s.pixels());
  CHECK(morphage::WrinkleSegmenter::mirrored(m[3])[3].pixels() == s.pixels());
  // sizes are checked
  morphage::Image<float> wrong(50, 4, 1);
  CHECK_THROWS_WITH(seg.cut(wrong.view()), Catch::Contains("50 x 4") && Catch::Contains("24"));
  std::vector<morphage::Image<double>> bad{morphage::Image<double>(32, 4, 1), morphage::Image<double>(31, 4, 1)};
  CHECK_THROWS_WITH(seg.concatenate(bad, {0.0}), Catch::Contains("segment 1"));
  CHECK_THROWS_WITH(seg.concatenate(parts, {0.0, 1.0}), Catch::Contains("flat"));
  CHECK_THROWS_AS(seg.concatenate(std::vector<morphage::Image<double>>{}, {0.0}), morphage::InvalidArgument);
}
