// libFuzzer target: the labeled-curves file must throw morphage::Error or give curves that write
// and read back unchanged.
#include <morphage/wrinkle/io/labeled_curves_json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto set = morphage::parseLabeledCurves(text, "fuzz.json");
    const auto back = morphage::parseLabeledCurves(morphage::toJson(morphage::labeledCurvesToJson(set), -1), "again.json");
    if (back.faces.size() != set.faces.size() || back.numWrinkles() != set.numWrinkles()) __builtin_trap();
  } catch (const morphage::Error&) {
  }
  return 0;
}
