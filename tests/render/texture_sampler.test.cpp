// TextureSampler: texel centres and the v axis (row 0 at v = 1), bilinear interpolation exact on
// a linear ramp, clamp to edge, mip levels as 2 x 2 box averages, trilinear blending, sRGB.
#include <morphage/render/texture_sampler.hpp>

#include <cmath>

#include "support/test_support.hpp"

TEST_CASE("TextureSampler: convention, bilinear, clamp", "[render][texture]") {
  const std::size_t W = 8, H = 4;
  std::vector<float> d(W * H * 2);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      d[(y * W + x) * 2] = float(3 * x + 1);   // ramp in x
      d[(y * W + x) * 2 + 1] = float(10 * y);  // ramp in y (row index)
    }
  const morphage::TextureSampler t(d.data(), W, H, 2);
  float o[2];
  // Texel (x, y) centre: u = (x + 0.5) / W, v = 1 - (y + 0.5) / H.
  t.sampleLevel(0, (5 + 0.5f) / W, 1 - (1 + 0.5f) / H, o);
  CHECK(o[0] == Approx(16.0f));
  CHECK(o[1] == Approx(10.0f));
  // Between centres: linear.
  t.sampleLevel(0, (2.25f + 0.5f) / W, 1 - (2.5f + 0.5f) / H, o);
  CHECK(o[0] == Approx(3 * 2.25 + 1));
  CHECK(o[1] == Approx(25.0f));
  // Beyond the edge: clamped.
  t.sampleLevel(0, -0.3f, 1.4f, o);
  CHECK(o[0] == Approx(1.0f));
  CHECK(o[1] == Approx(0.0f));
}

TEST_CASE("TextureSampler: mipmaps and trilinear", "[render][texture]") {
  const std::size_t W = 16, H = 8;
  std::vector<float> d(W * H);
  for (std::size_t k = 0; k < d.size(); ++k) d[k] = float((k * 37) % 11);
  const morphage::TextureSampler t(d.data(), W, H, 1);
  REQUIRE(t.levels() == 5);  // 16x8, 8x4, 4x2, 2x1, 1x1
  CHECK(t.levelWidth(1) == 8);
  CHECK(t.levelHeight(4) == 1);
  for (std::size_t y = 0; y < 4; ++y)
    for (std::size_t x = 0; x < 8; ++x)
      CHECK(t.texel(1, x, y, 0) == Approx(0.25 * (d[2 * y * W + 2 * x] + d[2 * y * W + 2 * x + 1] +
                                                  d[(2 * y + 1) * W + 2 * x] + d[(2 * y + 1) * W + 2 * x + 1])));
  double mean = 0;
  for (float v : d) mean += v;
  mean /= double(d.size());
  CHECK(t.texel(4, 0, 0, 0) == Approx(mean));
  float a, b, c;
  t.sampleLevel(1, 0.3f, 0.6f, &a);
  t.sampleLevel(2, 0.3f, 0.6f, &b);
  t.sample(0.3f, 0.6f, 1.25f, &c);
  CHECK(c == Approx(0.75 * a + 0.25 * b));
  t.sample(0.3f, 0.6f, 99.0f, &c);
  CHECK(c == Approx(mean));
}

TEST_CASE("TextureSampler: sRGB decoding of 8-bit images", "[render][texture]") {
  morphage::Image<std::uint8_t> img(2, 1, 4);
  img(0, 0, 0) = 255;
  img(0, 0, 1) = 128;
  img(0, 0, 2) = 0;
  img(0, 0, 3) = 128;
  const auto t = morphage::TextureSampler::fromImage(img.view(), true, false);
  CHECK(t.texel(0, 0, 0, 0) == Approx(1.0f));
  CHECK(t.texel(0, 0, 0, 1) == Approx(std::pow((128 / 255.0 + 0.055) / 1.055, 2.4)).epsilon(1e-5));
  CHECK(t.texel(0, 0, 0, 2) == 0.0f);
  CHECK(t.texel(0, 0, 0, 3) == Approx(128 / 255.0));  // alpha stays linear
  for (float v = 0; v <= 1.0f; v += 0.01f) CHECK(morphage::srgbToLinear(morphage::linearToSrgb(v)) == Approx(v).margin(1e-6));
  CHECK_THROWS_AS(morphage::TextureSampler(nullptr, 0, 4, 3), morphage::InvalidArgument);
}
