// libFuzzer target: the JSON parser must throw morphage::Error or return a value that
// serialises and parses back to the same text.
#include <morphage/io/json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const morphage::JsonValue v = morphage::parseJson(text, "fuzz.json");
    const std::string once = morphage::toJson(v, -1);
    if (morphage::toJson(morphage::parseJson(once, "again.json"), -1) != once) __builtin_trap();
  } catch (const morphage::Error&) {
  }
  return 0;
}
