// libFuzzer target: the NPY reader must throw morphage::Error or return a consistent array.
#include <morphage/io/npy.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const auto a = morphage::parseNpy(bytes, "fuzz.npy");
    if (a.bytes.size() != a.numElements() * morphage::npyTypeSize(a.type)) __builtin_trap();
    const auto v = a.toVector<double>();
    if (v.size() != a.numElements()) __builtin_trap();
  } catch (const morphage::Error&) {
  }
  return 0;
}
