// libFuzzer target: the Radiance .hdr reader must throw morphage::Error or return a float RGB
// image with non-negative, finite values.
#include <morphage/render/io/radiance_hdr.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto im = morphage::parseRadianceHDR(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.hdr");
    if (im.channels() != 3) __builtin_trap();
    for (float v : im.pixels())
      if (!(v >= 0) || !std::isfinite(v)) __builtin_trap();
  } catch (const morphage::Error&) {
  }
  return 0;
}
