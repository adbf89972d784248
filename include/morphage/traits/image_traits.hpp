/// \file image_traits.hpp
/// How morphage sees an image it does not own: interleaved channels, rows `row_stride` elements
/// apart. Specialise `image_traits<YourImage>` with:
///
///   using pixel = the channel value type (std::uint8_t, std::uint16_t, float, double);
///   static std::size_t width(const I&), height(const I&), channels(const I&);
///   static std::size_t row_stride(const I&);      // in elements of `pixel`, >= width*channels
///   static const pixel* data(const I&);           // first channel of pixel (0, 0)
///   // optional, for outputs:  static pixel* mutable_data(I&);
///
/// See docs/adaptors.md#image-traits.
#pragma once

#include <cstddef>
#include <type_traits>
#include <utility>

namespace morphage {

/// Primary template without members; check_image<I>() names what is missing.
template <class I, class = void>
struct image_traits {
  static constexpr bool morphage_unspecialised = true;
};

namespace detail {
template <class...>
using void_t_img = void;
template <class I, class = void>
struct is_image_specialised : std::true_type {};
template <class I>
struct is_image_specialised<I, void_t_img<decltype(image_traits<I>::morphage_unspecialised)>> : std::false_type {};
}  // namespace detail

template <class I, class = void>
struct has_image_pixel : std::false_type {};
template <class I>
struct has_image_pixel<I, detail::void_t_img<typename image_traits<I>::pixel>>
    : std::is_arithmetic<typename image_traits<I>::pixel> {};

#define MORPHAGE_DETAIL_IMAGE_SIZE_DETECTOR(name)                                                          \
  template <class I, class = void>                                                                        \
  struct has_image_##name : std::false_type {};                                                           \
  template <class I>                                                                                      \
  struct has_image_##name<I, detail::void_t_img<decltype(image_traits<I>::name(std::declval<const I&>()))>> \
      : std::is_convertible<decltype(image_traits<I>::name(std::declval<const I&>())), std::size_t> {};
MORPHAGE_DETAIL_IMAGE_SIZE_DETECTOR(width)
MORPHAGE_DETAIL_IMAGE_SIZE_DETECTOR(height)
MORPHAGE_DETAIL_IMAGE_SIZE_DETECTOR(channels)
MORPHAGE_DETAIL_IMAGE_SIZE_DETECTOR(row_stride)
#undef MORPHAGE_DETAIL_IMAGE_SIZE_DETECTOR

template <class I, class = void>
struct has_image_data : std::false_type {};
template <class I>
struct has_image_data<I, detail::void_t_img<typename image_traits<I>::pixel,
                                                   decltype(image_traits<I>::data(std::declval<const I&>()))>>
    : std::is_convertible<decltype(image_traits<I>::data(std::declval<const I&>())),
                          const typename image_traits<I>::pixel*> {};

template <class I, class = void>
struct has_image_mutable_data : std::false_type {};
template <class I>
struct has_image_mutable_data<I, detail::void_t_img<typename image_traits<I>::pixel,
                                                           decltype(image_traits<I>::mutable_data(std::declval<I&>()))>>
    : std::is_convertible<decltype(image_traits<I>::mutable_data(std::declval<I&>())),
                          typename image_traits<I>::pixel*> {};

/// True when I satisfies every read requirement of image_traits.
template <class I>
inline constexpr bool is_image_v = detail::is_image_specialised<I>::value && has_image_pixel<I>::value &&
                                   has_image_width<I>::value && has_image_height<I>::value &&
                                   has_image_channels<I>::value && has_image_row_stride<I>::value &&
                                   has_image_data<I>::value;
template <class I>
inline constexpr bool is_mutable_image_v = is_image_v<I> && has_image_mutable_data<I>::value;

/// One static_assert per requirement; call at the top of generic image entry points.
template <class I>
constexpr void check_image() {
  static_assert(detail::is_image_specialised<I>::value,
                "morphage: no image_traits<I> specialisation for this image type; specialise "
                "morphage::image_traits or wrap the buffer in morphage::ImageView (see docs/adaptors.md#image-traits)");
  static_assert(has_image_pixel<I>::value,
                "morphage: image_traits<I>::pixel is missing or not arithmetic (see docs/adaptors.md#image-pixel)");
  static_assert(has_image_width<I>::value && has_image_height<I>::value,
                "morphage: image_traits<I>::width/height(const I&) are missing (see docs/adaptors.md#image-size)");
  static_assert(has_image_channels<I>::value,
                "morphage: image_traits<I>::channels(const I&) is missing (see docs/adaptors.md#image-channels)");
  static_assert(has_image_row_stride<I>::value,
                "morphage: image_traits<I>::row_stride(const I&) (in elements) is missing (see docs/adaptors.md#image-stride)");
  static_assert(has_image_data<I>::value,
                "morphage: image_traits<I>::data(const I&) returning const pixel* is missing (see docs/adaptors.md#image-data)");
}
template <class I>
constexpr void check_mutable_image() {
  check_image<I>();
  static_assert(has_image_mutable_data<I>::value,
                "morphage: this algorithm writes the image and needs image_traits<I>::mutable_data(I&) "
                "(see docs/adaptors.md#image-mutable-data)");
}

#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
template <class I>
concept ImageLike = is_image_v<I>;
template <class I>
concept MutableImageLike = is_mutable_image_v<I>;
#endif

}  // namespace morphage
