// libFuzzer target: the landmark file reader must throw morphage::Error or return landmarks
// whose indices lie in the template and whose targets are finite.
#include <morphage/registration/io/landmark_file.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    for (const auto& l : morphage::parseLandmarks(text, 1000)) {
      if (l.vertex < 0 || l.vertex >= 1000) __builtin_trap();
      if (!l.target.allFinite()) __builtin_trap();
    }
  } catch (const morphage::Error&) {
  }
  return 0;
}
