// libFuzzer target: the OBJ reader must throw morphage::Error or return a valid mesh on any
// input, never crash, hang or allocate without bound.
#include <morphage/io/obj.hpp>

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  morphage::TriangleMesh<double> m;
  morphage::TriangleMesh<float> f;
  try {
    m = morphage::parseOBJ<double>(text, "fuzz.obj");
  } catch (const morphage::Error&) {
    return 0;
  }
  // What the reader returns must be consistent (validate throws, i.e. aborts the fuzzer, if not),
  // and the float reader must agree on the counts.
  m.validate("fuzz obj");
  try {
    f = morphage::parseOBJ<float>(text, "fuzz.obj");
  } catch (const morphage::Error&) {
    return 0;  // e.g. a coordinate beyond float's range
  }
  f.validate("fuzz obj float");
  if (f.numFaces() != m.numFaces() || f.numVertices() != m.numVertices()) __builtin_trap();
  return 0;
}
