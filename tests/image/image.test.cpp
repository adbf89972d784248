// The ready image adaptors: owning Image<T> and borrowing ImageView<T> (strides, sub-views,
// const conversion, checked access).
#include <morphage/image/image.hpp>

#include <cstdint>
#include <numeric>
#include <type_traits>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("Image: interleaved layout and checked access", "[image]") {
  Image<std::uint8_t> img(4, 3, 3, 7);
  CHECK(img.width() == 4);
  CHECK(img.height() == 3);
  CHECK(img.channels() == 3);
  CHECK(img.stride() == 12);
  CHECK(img.size() == 36);
  CHECK(std::vector<std::uint8_t>(img.pixels().begin(), img.pixels().end()) == std::vector<std::uint8_t>(36, 7));
  img(2, 1, 1) = 200;
  CHECK(img.data()[(1 * 4 + 2) * 3 + 1] == 200);  // row-major, channels interleaved
  CHECK(img.row(1)[2 * 3 + 1] == 200);
  CHECK(img.at(2, 1, 1) == 200);

  CHECK_THROWS_MATCHES(img.at(4, 0, 0), InvalidArgument, Catch::Matchers::Message("ImageView::at(4, 0, 0) outside 4x3x3"));
  CHECK_THROWS_MATCHES(img.at(0, 3, 0), InvalidArgument, Catch::Matchers::Message("ImageView::at(0, 3, 0) outside 4x3x3"));
  CHECK_THROWS_MATCHES(img.at(0, 0, 3), InvalidArgument, Catch::Matchers::Message("ImageView::at(0, 0, 3) outside 4x3x3"));
  const auto& cimg = img;
  CHECK_THROWS_AS(cimg.at(9, 9), InvalidArgument);
  CHECK(cimg.at(3, 2, 2) == 7);

  CHECK(img.contains(3, 2));
  CHECK_FALSE(img.contains(-1, 0));
  CHECK_FALSE(img.contains(4, 0));
  CHECK_FALSE(img.contains(0, 3));

  CHECK_THROWS_AS(Image<float>(2, 2, 0), InvalidArgument);
  Image<float> empty;
  CHECK(empty.empty());
  CHECK(empty.channels() == 1);

  Image<std::uint8_t> copy = img;  // deep copy
  copy(0, 0, 0) = 1;
  CHECK(img(0, 0, 0) == 7);
  img.fill(3);
  CHECK(img(3, 2, 2) == 3);
  CHECK(copy(3, 2, 2) == 7);
}

TEST_CASE("ImageView: packed, padded and sub-rectangle views", "[image]") {
  // 5x4 single-channel buffer with rows padded to 8 elements.
  std::vector<float> buf(8 * 4);
  std::iota(buf.begin(), buf.end(), 0.0f);
  ImageView<float> padded(buf.data(), 5, 4, 1, 8);
  CHECK(padded.stride() == 8);
  CHECK(padded(4, 3) == 28.0f);
  CHECK(padded.row(2) == buf.data() + 16);

  ImageView<float> packed(buf.data(), 4, 2, 2);  // stride 0 = width*channels
  CHECK(packed.stride() == 8);
  CHECK(packed(1, 1, 1) == 11.0f);

  // The 2x2 window at (1, 2) of the padded image, as its own view: no copy.
  ImageView<float> sub(padded.row(2) + 1, 2, 2, 1, padded.stride());
  CHECK(sub(0, 0) == 17.0f);
  CHECK(sub(1, 1) == 26.0f);
  sub(1, 0) = -1.0f;
  CHECK(buf[18] == -1.0f);  // writes land in the parent
  CHECK(sub.at(1, 1) == 26.0f);
  CHECK_THROWS_MATCHES(sub.at(2, 0), InvalidArgument, Catch::Matchers::Message("ImageView::at(2, 0, 0) outside 2x2x1"));
  CHECK_FALSE(sub.contains(2, 0));

  // A deep copy of the strided sub-view is tightly packed and converts the type.
  const auto owned = Image<double>::fromView(sub);
  CHECK(owned.stride() == 2);
  CHECK(std::vector<double>(owned.pixels().begin(), owned.pixels().end()) == std::vector<double>{17, -1, 25, 26});

  CHECK_THROWS_MATCHES(ImageView<float>(buf.data(), 5, 4, 2, 8), InvalidArgument,
                       Catch::Matchers::Message("ImageView: row stride 8 is smaller than width*channels = 10"));
  CHECK_THROWS_AS(ImageView<float>(buf.data(), 5, 4, 0), InvalidArgument);
  CHECK_THROWS_AS(ImageView<float>(nullptr, 5, 4, 1), InvalidArgument);
  CHECK_NOTHROW(ImageView<float>(nullptr, 0, 4, 1));
  CHECK(ImageView<float>(nullptr, 0, 4, 1).empty());
}

TEST_CASE("ImageView: const conversion goes one way only", "[image]") {
  STATIC_REQUIRE(std::is_convertible<ImageView<float>, ImageView<const float>>::value);
  STATIC_REQUIRE_FALSE(std::is_convertible<ImageView<const float>, ImageView<float>>::value);
  STATIC_REQUIRE_FALSE(std::is_constructible<ImageView<float>, ImageView<const float>>::value);
  STATIC_REQUIRE_FALSE(std::is_convertible<ImageView<float>, ImageView<const double>>::value);
  STATIC_REQUIRE(std::is_same<decltype(std::declval<const Image<float>&>().view()), ImageView<const float>>::value);
  STATIC_REQUIRE(std::is_same<decltype(std::declval<Image<float>&>().view()), ImageView<float>>::value);

  Image<std::uint16_t> img(3, 2, 2);
  img(2, 1, 1) = 65535;
  ImageView<std::uint16_t> v = img.view();
  ImageView<const std::uint16_t> cv = v;
  CHECK(cv.data() == img.data());
  CHECK(cv.stride() == v.stride());
  CHECK(cv(2, 1, 1) == 65535);
}

TEST_CASE("image_traits and makeView for Image and ImageView", "[image]") {
  STATIC_REQUIRE(is_mutable_image_v<Image<float>>);
  STATIC_REQUIRE(is_mutable_image_v<ImageView<std::uint8_t>>);
  STATIC_REQUIRE(is_image_v<ImageView<const std::uint8_t>>);
  STATIC_REQUIRE_FALSE(is_mutable_image_v<ImageView<const std::uint8_t>>);
  STATIC_REQUIRE(std::is_same<image_traits<ImageView<const float>>::pixel, float>::value);

  std::vector<std::uint8_t> buf(10 * 3, 0);
  buf[1 * 10 + 2 * 3 + 2] = 99;
  ImageView<std::uint8_t> view(buf.data(), 3, 3, 3, 10);
  const auto v = makeView(view);
  STATIC_REQUIRE(std::is_same<decltype(v), const ImageView<const std::uint8_t>>::value);
  CHECK(v.data() == buf.data());
  CHECK(v.stride() == 10);
  CHECK(v(2, 1, 2) == 99);
  CHECK(image_traits<ImageView<std::uint8_t>>::row_stride(view) == 10);
  CHECK(image_traits<ImageView<std::uint8_t>>::mutable_data(view) == buf.data());

  Image<float> img(2, 2, 1, 0.5f);
  const auto iv = makeView(img);
  CHECK(iv.data() == img.data());
  CHECK(iv.width() == 2);
  CHECK(image_traits<Image<float>>::row_stride(img) == 2);
}
