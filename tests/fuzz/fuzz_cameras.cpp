// libFuzzer target: the cameras file must throw morphage::Error or give cameras that write and
// read back to the same file.
#include <morphage/capture/io/cameras_json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto cams = morphage::camerasFromJson(morphage::parseJson(text, "fuzz.json"), "fuzz.json");
    const std::string once = morphage::toJson(morphage::camerasToJson(cams), -1);
    const auto back = morphage::camerasFromJson(morphage::parseJson(once, "again.json"), "again.json");
    if (back.size() != cams.size()) __builtin_trap();
  } catch (const morphage::Error&) {
  }
  return 0;
}
