/// \file image_conformance.hpp
/// A reusable conformance test for `morphage::image_traits` adaptors: run it on an instance of
/// your own image type (a cv::Mat wrapper, a framebuffer struct, ...).
///
///   #include "image_conformance.hpp"
///   TEST_CASE("my image adapts") {
///     MyImage img = makeImage(7, 5, 3);             // width 7, height 5, 3 channels
///     morphage::conformance::checkImageAdaptor(img, 7, 5, 3,
///         [&](std::size_t x, std::size_t y, std::size_t c) { return img.get(x, y, c); });
///     morphage::conformance::checkMutableImageAdaptor(img, 7, 5, 3);
///   }
///
/// The optional `expected(x, y, c)` callback gives the value your own accessor reports, so the
/// test proves that image_traits' data()/row_stride() address the same pixels your type does.
/// `imageAdaptorProblems` and `mutableImageAdaptorProblems` are framework-free and return the
/// problems found (empty = conforming). See docs/adaptors.md#conformance.
#pragma once

#include <morphage/image/image.hpp>
#include <morphage/traits/image_traits.hpp>

#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace morphage {
namespace conformance {

namespace detail {
template <class T>
std::string istr(const T& v) {
  std::ostringstream os;
  os.precision(std::numeric_limits<double>::max_digits10);
  if constexpr (std::is_integral<T>::value && sizeof(T) == 1)
    os << int(v);
  else
    os << v;
  return os.str();
}
/// No expected-value callback.
struct NoPixelReference {};
template <class P>
bool isNaN(P v) {
  if constexpr (std::is_floating_point<P>::value)
    return std::isnan(v);
  else
    return false;
}
}  // namespace detail

/// Read-only checks. Returns one message per problem (empty = conforming):
///  - the compile-time requirements hold (check_image<I>() static_asserts them);
///  - width/height/channels equal the expected values and are stable between calls;
///  - row_stride >= width * channels; data() is non-null for a non-empty image;
///  - makeView(img) sees the same buffer, sizes and stride;
///  - every element data()[y * row_stride + x * channels + c] is read (so AddressSanitizer
///    catches a stride or size that overstates the buffer) and, when `expected` is given,
///    equals expected(x, y, c).
template <class I, class Expected = detail::NoPixelReference>
std::vector<std::string> imageAdaptorProblems(const I& img, std::size_t expectedWidth, std::size_t expectedHeight,
                                              std::size_t expectedChannels, Expected expected = {}) {
  check_image<I>();
  using tr = image_traits<I>;
  using P = typename tr::pixel;
  std::vector<std::string> problems;
  auto bad = [&](const std::string& s) { problems.push_back(s); };
  const std::size_t w = tr::width(img), h = tr::height(img), c = tr::channels(img), s = tr::row_stride(img);
  if (w != expectedWidth) bad("width() = " + detail::istr(w) + ", expected " + detail::istr(expectedWidth));
  if (h != expectedHeight) bad("height() = " + detail::istr(h) + ", expected " + detail::istr(expectedHeight));
  if (c != expectedChannels) bad("channels() = " + detail::istr(c) + ", expected " + detail::istr(expectedChannels));
  if (tr::width(img) != w || tr::height(img) != h || tr::channels(img) != c || tr::row_stride(img) != s)
    bad("sizes change between calls");
  if (c == 0) bad("channels() is 0");
  if (s < w * c) bad("row_stride() = " + detail::istr(s) + " is less than width*channels = " + detail::istr(w * c));
  const P* data = tr::data(img);
  if (w * h > 0 && data == nullptr) bad("data() is null for a " + detail::istr(w) + "x" + detail::istr(h) + " image");
  if (!problems.empty()) return problems;  // addressing pixels would be unsafe

  const auto v = makeView(img);
  if (v.data() != data || v.width() != w || v.height() != h || v.channels() != c || v.stride() != s)
    bad("makeView() disagrees with image_traits (data, size or stride)");

  std::size_t mismatches = 0;
  double checksum = 0;  // reading every element lets ASan see an overstated buffer
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x)
      for (std::size_t k = 0; k < c; ++k) {
        const P value = data[y * s + x * c + k];
        checksum += double(value);
        if constexpr (!std::is_same<Expected, detail::NoPixelReference>::value) {
          const P want = static_cast<P>(expected(x, y, k));
          const bool same = value == want || (detail::isNaN(value) && detail::isNaN(want));
          if (!same && mismatches++ < 5)
            bad("pixel (" + detail::istr(x) + ", " + detail::istr(y) + ") channel " + detail::istr(k) + " = " +
                detail::istr(value) + " through image_traits, " + detail::istr(want) + " through the type's accessor");
        }
      }
  if (mismatches > 5) bad(detail::istr(mismatches - 5) + " more pixel mismatches");
  (void)checksum;
  return problems;
}

/// Read-only checks plus: mutable_data() addresses the same buffer as data(), a value written
/// through it at the first and last pixel reads back through data() (and through `expected`,
/// when given), and the image is restored afterwards.
template <class I, class Expected = detail::NoPixelReference>
std::vector<std::string> mutableImageAdaptorProblems(I& img, std::size_t expectedWidth, std::size_t expectedHeight,
                                                     std::size_t expectedChannels, Expected expected = {}) {
  check_mutable_image<I>();
  using tr = image_traits<I>;
  using P = typename tr::pixel;
  auto problems = imageAdaptorProblems(img, expectedWidth, expectedHeight, expectedChannels, expected);
  if (!problems.empty()) return problems;
  auto bad = [&](const std::string& s) { problems.push_back(s); };
  P* mdata = tr::mutable_data(img);
  if (mdata != tr::data(img)) {
    bad("mutable_data() and data() point to different buffers");
    return problems;
  }
  const std::size_t w = tr::width(img), h = tr::height(img), c = tr::channels(img), s = tr::row_stride(img);
  if (w * h == 0) return problems;
  const std::size_t corners[2][3] = {{0, 0, 0}, {w - 1, h - 1, c - 1}};
  for (const auto& xyz : corners) {
    const std::size_t off = xyz[1] * s + xyz[0] * c + xyz[2];
    const P orig = mdata[off];
    const P probe = orig == P(1) ? P(2) : P(1);
    mdata[off] = probe;
    if (tr::data(img)[off] != probe) bad("a write through mutable_data() is not visible through data()");
    if constexpr (!std::is_same<Expected, detail::NoPixelReference>::value) {
      if (static_cast<P>(expected(xyz[0], xyz[1], xyz[2])) != probe)
        bad("a write through mutable_data() at (" + detail::istr(xyz[0]) + ", " + detail::istr(xyz[1]) + ", " +
            detail::istr(xyz[2]) + ") is not where the type's accessor looks");
    }
    mdata[off] = orig;
  }
  return problems;
}

namespace detail {
inline std::string joinImageProblems(const std::vector<std::string>& p) {
  std::string s;
  for (const auto& x : p) s += "\n  - " + x;
  return s;
}
}  // namespace detail

}  // namespace conformance
}  // namespace morphage

#if __has_include(<catch2/catch.hpp>) && !defined(MORPHAGE_CONFORMANCE_NO_CATCH)
#include <catch2/catch.hpp>
#define MORPHAGE_IMAGE_CONFORMANCE_HAVE_CATCH 1
#elif __has_include(<catch2/catch_test_macros.hpp>) && !defined(MORPHAGE_CONFORMANCE_NO_CATCH)
#include <catch2/catch_test_macros.hpp>
#define MORPHAGE_IMAGE_CONFORMANCE_HAVE_CATCH 1
#endif

#ifdef MORPHAGE_IMAGE_CONFORMANCE_HAVE_CATCH
namespace morphage {
namespace conformance {
/// Catch2 check: fails the current test case with every problem imageAdaptorProblems finds.
template <class I, class Expected = detail::NoPixelReference>
void checkImageAdaptor(const I& img, std::size_t w, std::size_t h, std::size_t c, Expected expected = {}) {
  const auto problems = imageAdaptorProblems(img, w, h, c, expected);
  INFO("image adaptor problems:" << detail::joinImageProblems(problems));
  CHECK(problems.empty());
}
/// Catch2 check including the mutable_data() write round trip.
template <class I, class Expected = detail::NoPixelReference>
void checkMutableImageAdaptor(I& img, std::size_t w, std::size_t h, std::size_t c, Expected expected = {}) {
  const auto problems = mutableImageAdaptorProblems(img, w, h, c, expected);
  INFO("mutable image adaptor problems:" << detail::joinImageProblems(problems));
  CHECK(problems.empty());
}
}  // namespace conformance
}  // namespace morphage
#endif
