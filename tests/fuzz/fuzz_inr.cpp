// libFuzzer target: the INR volume reader must throw morphage::Error or return a volume whose
// voxel count matches its dimensions.
#include <morphage/io/inr.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const morphage::InrVolume v = morphage::parseInr(bytes, "fuzz.inr");
    if (v.values.size() != v.size()) __builtin_trap();
  } catch (const morphage::Error&) {
  }
  return 0;
}
