// A translation unit that uses stb itself (its own STB_IMAGE_IMPLEMENTATION, included before
// morphage) links together with the other io tests, which include image_io.hpp with its
// private stb copy: no duplicate symbols, and both decoders agree.
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

#include <morphage/io/image_io.hpp>

#include "support/test_support.hpp"

TEST_CASE("image_io coexists with a user's own stb_image implementation", "[io][png][stb]") {
  morphage::Image<std::uint8_t> img(9, 5, 3);
  for (std::size_t i = 0; i < img.size(); ++i) img.data()[i] = std::uint8_t(i * 37 % 251);
  const std::string png = morphage::encodePNG(img.view());
  int w = 0, h = 0, n = 0;
  unsigned char* px = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(png.data()), int(png.size()), &w,
                                            &h, &n, 0);
  REQUIRE(px != nullptr);
  CHECK(w == 9);
  CHECK(h == 5);
  CHECK(n == 3);
  CHECK(std::equal(px, px + img.size(), img.data()));
  stbi_image_free(px);
  CHECK(morphage::parseImage(png, "user.png").pixels() == img.pixels());
}
