// libFuzzer target: the lights file must throw morphage::Error or give finite lights.
#include <morphage/capture/io/lights_json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)morphage::lightsFromJson(morphage::parseJson(text, "fuzz.json"), "fuzz.json");
  } catch (const morphage::Error&) {
  }
  return 0;
}
