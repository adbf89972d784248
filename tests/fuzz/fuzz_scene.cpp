// libFuzzer target: the scene file must throw morphage::Error or give a scene description.
#include <morphage/render/io/scene_json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)morphage::sceneFromJson(morphage::parseJson(text, "fuzz.json"));
  } catch (const morphage::Error&) {
  }
  return 0;
}
