/// \file image.hpp
/// `Image<T>` owns an interleaved multi-channel raster; `ImageView<T>` borrows one (a raw buffer,
/// an stb buffer, a cv::Mat's data, a row of a bigger image) without copying.
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/large_buffer.hpp"
#include "morphage/traits/image_traits.hpp"

namespace morphage {

/// Non-owning view: pointer, width, height, channels and row stride (in elements of T, so a
/// sub-rectangle of a bigger image is a view too). T may be const for read-only views.
template <class T>
class ImageView {
public:
  using value_type = std::remove_const_t<T>;

  ImageView() = default;
  /// `stride` = 0 means tightly packed rows (width * channels).
  ImageView(T* data, std::size_t width, std::size_t height, std::size_t channels, std::size_t stride = 0)
      : data_(data), width_(width), height_(height), channels_(channels),
        stride_(stride ? stride : width * channels) {
    if (channels_ == 0) throw InvalidArgument("ImageView: channels must be positive");
    if (stride_ < width_ * channels_)
      throw InvalidArgument("ImageView: row stride " + std::to_string(stride_) + " is smaller than width*channels = " +
                            std::to_string(width_ * channels_));
    if (!data_ && width_ * height_ > 0) throw InvalidArgument("ImageView: null data for a non-empty image");
  }
  /// A mutable view converts to a const one.
  template <class U, class = std::enable_if_t<std::is_same_v<const U, T> && !std::is_same_v<U, T>>>
  ImageView(const ImageView<U>& o)  // NOLINT(google-explicit-constructor)
      : data_(o.data()), width_(o.width()), height_(o.height()), channels_(o.channels()), stride_(o.stride()) {}

  std::size_t width() const noexcept { return width_; }
  std::size_t height() const noexcept { return height_; }
  std::size_t channels() const noexcept { return channels_; }
  std::size_t stride() const noexcept { return stride_; }  ///< elements between row starts
  bool empty() const noexcept { return width_ == 0 || height_ == 0; }
  T* data() const noexcept { return data_; }
  T* row(std::size_t y) const noexcept { return data_ + y * stride_; }

  /// Channel c of pixel (x, y); no bounds check (use at() for checked access).
  T& operator()(std::size_t x, std::size_t y, std::size_t c = 0) const noexcept {
    return data_[y * stride_ + x * channels_ + c];
  }
  /// Checked access: throws InvalidArgument naming the index and the size.
  T& at(std::size_t x, std::size_t y, std::size_t c = 0) const {
    if (x >= width_ || y >= height_ || c >= channels_)
      throw InvalidArgument("ImageView::at(" + std::to_string(x) + ", " + std::to_string(y) + ", " +
                            std::to_string(c) + ") outside " + std::to_string(width_) + "x" +
                            std::to_string(height_) + "x" + std::to_string(channels_));
    return (*this)(x, y, c);
  }
  bool contains(long long x, long long y) const noexcept {
    return x >= 0 && y >= 0 && x < (long long)width_ && y < (long long)height_;
  }

private:
  T* data_ = nullptr;
  std::size_t width_ = 0, height_ = 0, channels_ = 1, stride_ = 0;
};

/// Owning image, rows tightly packed. Copyable and movable; `view()` borrows it.
template <class T>
class Image {
public:
  using value_type = T;

  Image() = default;
  Image(std::size_t width, std::size_t height, std::size_t channels = 1, T fill = T{})
      : width_(width), height_(height), channels_(channels) {
    if (channels == 0) throw InvalidArgument("Image: channels must be positive");
    pixels_.assign(width * height * channels, fill);
  }
  /// Deep copy of any view (any stride).
  template <class U>
  static Image fromView(const ImageView<U>& v) {
    Image img(v.width(), v.height(), v.channels());
    for (std::size_t y = 0; y < v.height(); ++y)
      for (std::size_t x = 0; x < v.width() * v.channels(); ++x) img.pixels_[y * img.stride() + x] = T(v.row(y)[x]);
    return img;
  }

  std::size_t width() const noexcept { return width_; }
  std::size_t height() const noexcept { return height_; }
  std::size_t channels() const noexcept { return channels_; }
  std::size_t stride() const noexcept { return width_ * channels_; }
  std::size_t size() const noexcept { return pixels_.size(); }  ///< number of elements
  bool empty() const noexcept { return pixels_.empty(); }

  T* data() noexcept { return pixels_.data(); }
  const T* data() const noexcept { return pixels_.data(); }
  T* row(std::size_t y) noexcept { return pixels_.data() + y * stride(); }
  const T* row(std::size_t y) const noexcept { return pixels_.data() + y * stride(); }
  /// The texels (a std::vector whose blocks of 2 MiB and more are huge-page backed).
  LargeVector<T>& pixels() noexcept { return pixels_; }
  const LargeVector<T>& pixels() const noexcept { return pixels_; }

  T& operator()(std::size_t x, std::size_t y, std::size_t c = 0) noexcept {
    return pixels_[(y * width_ + x) * channels_ + c];
  }
  const T& operator()(std::size_t x, std::size_t y, std::size_t c = 0) const noexcept {
    return pixels_[(y * width_ + x) * channels_ + c];
  }
  T& at(std::size_t x, std::size_t y, std::size_t c = 0) { return view().at(x, y, c); }
  const T& at(std::size_t x, std::size_t y, std::size_t c = 0) const { return view().at(x, y, c); }
  bool contains(long long x, long long y) const noexcept {
    return x >= 0 && y >= 0 && x < (long long)width_ && y < (long long)height_;
  }

  ImageView<T> view() noexcept { return ImageView<T>(data(), width_, height_, channels_); }
  ImageView<const T> view() const noexcept { return ImageView<const T>(data(), width_, height_, channels_); }

  void fill(T value) { std::fill(pixels_.begin(), pixels_.end(), value); }

private:
  std::size_t width_ = 0, height_ = 0, channels_ = 1;
  LargeVector<T> pixels_;  // huge pages: first-touch faults dominated full-size maps
};

// --- image_traits for the library's own types ---------------------------------------------
template <class T>
struct image_traits<Image<T>> {
  using pixel = T;
  static std::size_t width(const Image<T>& i) { return i.width(); }
  static std::size_t height(const Image<T>& i) { return i.height(); }
  static std::size_t channels(const Image<T>& i) { return i.channels(); }
  static std::size_t row_stride(const Image<T>& i) { return i.stride(); }
  static const T* data(const Image<T>& i) { return i.data(); }
  static T* mutable_data(Image<T>& i) { return i.data(); }
};
template <class T>
struct image_traits<ImageView<T>, std::enable_if_t<std::is_const_v<T>>> {
  using pixel = std::remove_const_t<T>;
  static std::size_t width(const ImageView<T>& i) { return i.width(); }
  static std::size_t height(const ImageView<T>& i) { return i.height(); }
  static std::size_t channels(const ImageView<T>& i) { return i.channels(); }
  static std::size_t row_stride(const ImageView<T>& i) { return i.stride(); }
  static const pixel* data(const ImageView<T>& i) { return i.data(); }
};
template <class T>
struct image_traits<ImageView<T>, std::enable_if_t<!std::is_const_v<T>>> {
  using pixel = T;
  static std::size_t width(const ImageView<T>& i) { return i.width(); }
  static std::size_t height(const ImageView<T>& i) { return i.height(); }
  static std::size_t channels(const ImageView<T>& i) { return i.channels(); }
  static std::size_t row_stride(const ImageView<T>& i) { return i.stride(); }
  static const T* data(const ImageView<T>& i) { return i.data(); }
  static T* mutable_data(ImageView<T>& i) { return i.data(); }
};

/// Borrows any adapted image as a read-only view, so algorithms need one code path.
/// (Returns ImageView<const pixel>; `auto` so an unadapted type reaches check_image's message.)
template <class I>
auto makeView(const I& img) {
  check_image<I>();
  using tr = image_traits<I>;
  using P = typename tr::pixel;
  return ImageView<const P>(tr::data(img), tr::width(img), tr::height(img), tr::channels(img), tr::row_stride(img));
}

}  // namespace morphage
