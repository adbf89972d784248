// libFuzzer target: PNG/JPEG decoding (structure checks, then stb) must throw morphage::Error
// or return an image of the size the header states; 16-bit decoding too. Encoding what was
// decoded must round-trip.
#include <morphage/io/image_io.hpp>

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  morphage::ImageReadLimits limits;
  limits.maxPixels = std::size_t(1) << 20;  // keeps each run fast; the format checks are the same
  try {
    const auto info = morphage::parseImageInfo(bytes, "fuzz", limits);
    const auto img = morphage::parseImage(bytes, "fuzz", 0, limits);
    if (img.width() != info.width || img.height() != info.height) __builtin_trap();
    const auto img16 = morphage::parseImage16(bytes, "fuzz", 0, limits);
    if (img16.width() != info.width) __builtin_trap();
    if (img.width() * img.height() <= 4096) {
      const auto again = morphage::parseImage(morphage::encodePNG(img.view()), "again");
      if (again.pixels() != img.pixels()) __builtin_trap();
    }
  } catch (const morphage::Error&) {
  }
  return 0;
}
