// Float images in and out of the image commands (quilt, detail-transfer): .png/.jpg (8 or 16 bit,
// scaled to [0, 1]) or .npy (H x W or H x W x C, any numeric type) in; .png (16 bit when the input
// was a 16-bit PNG, else 8 bit, clamped to [0, 1]) or .npy (float32, the input's layout) out.
#pragma once

#include <morphage/image/image.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/npy.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "common.hpp"

namespace morphage_cli {

/// A float image read from a file, with what is needed to write the result in kind.
struct FloatImageFile {
  morphage::Image<float> image;
  bool sixteen = false;  // a 16-bit PNG
  bool npy2d = false;    // an H x W .npy
};

/// The samples (width x height x channels) of `path` and the bytes reading it allocates (the
/// decoded or raw samples and the float copies), from its header alone: for --max-memory before
/// anything is decoded.
struct FloatImageFileSize {
  double samples = 0, readBytes = 0;
};
inline FloatImageFileSize floatImageFileSize(const std::string& path) {
  FloatImageFileSize r;
  if (lowerExtension(path) == ".npy") {
    const morphage::NpyHeader h = morphage::readNpyHeader(path);
    r.samples = double(h.numElements);
    r.readBytes = r.samples * (double(morphage::npyTypeSize(h.type)) + 8.0);
    return r;
  }
  const morphage::ImageInfo info = morphage::readImageInfo(path);
  r.samples = double(info.width) * double(info.height) * double(info.channels);
  r.readBytes = r.samples * ((info.bitDepth == 16 ? 2.0 : 1.0) + 4.0);
  return r;
}

inline FloatImageFile readFloatImageFile(const std::string& path) {
  FloatImageFile r;
  const std::string ext = lowerExtension(path);
  if (ext == ".npy") {
    const morphage::NpyArray a = morphage::readNpy(path);
    if (a.shape.size() != 2 && a.shape.size() != 3)
      throw morphage::InvalidArgument(path + ": expected an H x W or H x W x C array, got shape " + a.shapeString());
    const std::size_t H = a.shape[0], W = a.shape[1], C = a.shape.size() == 3 ? a.shape[2] : 1;
    if (C == 0 || C > 64) throw morphage::InvalidArgument(path + ": channel count must be 1..64, got " + std::to_string(C));
    r.npy2d = a.shape.size() == 2;
    const std::vector<float> v = a.toVector<float>();
    r.image = morphage::Image<float>(W, H, C);
    std::copy(v.begin(), v.end(), r.image.data());
    return r;
  }
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    throw morphage::InvalidArgument(path + ": input must be .png, .jpg or .npy");
  const morphage::ImageInfo info = morphage::readImageInfo(path);
  r.sixteen = info.format == "png" && info.bitDepth == 16;
  if (r.sixteen) {
    const auto im = morphage::readImage16(path);
    r.image = morphage::Image<float>(im.width(), im.height(), im.channels());
    for (std::size_t i = 0; i < im.size(); ++i) r.image.pixels()[i] = float(im.pixels()[i]) / 65535.0f;
  } else {
    const auto im = morphage::readImage(path);
    r.image = morphage::Image<float>(im.width(), im.height(), im.channels());
    for (std::size_t i = 0; i < im.size(); ++i) r.image.pixels()[i] = float(im.pixels()[i]) / 255.0f;
  }
  return r;
}

inline std::string encodeFloatImageFile(const std::string& out, const morphage::Image<float>& img, bool sixteen, bool npy2d) {
  const std::string ext = lowerExtension(out);
  if (ext == ".npy") {
    if (npy2d && img.channels() == 1) return morphage::encodeNpy(img.data(), {img.height(), img.width()});
    return morphage::encodeNpy(img.data(), {img.height(), img.width(), img.channels()});
  }
  if (img.channels() > 4)
    throw morphage::InvalidArgument(out + ": a PNG holds 1..4 channels, the image has " + std::to_string(img.channels()) +
                                    " (write .npy)");
  auto quantise = [&](auto tag) {
    using T = decltype(tag);
    const double full = double(std::numeric_limits<T>::max());
    morphage::Image<T> q(img.width(), img.height(), img.channels());
    for (std::size_t i = 0; i < q.size(); ++i)
      q.pixels()[i] = T(std::lround(std::min(1.0, std::max(0.0, double(img.pixels()[i]))) * full));
    return q;
  };
  if (sixteen) return morphage::encodePNG(morphage::ImageView<const std::uint16_t>(quantise(std::uint16_t()).view()));
  return morphage::encodePNG(morphage::ImageView<const std::uint8_t>(quantise(std::uint8_t()).view()));
}

}  // namespace morphage_cli
