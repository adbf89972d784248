// libFuzzer target: the LIBSVM model reader must throw morphage::Error or return a model that
// predicts a finite value at the origin.
#include <morphage/learn/libsvm_format.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto m = morphage::parseLibsvmModel<double>(text, "fuzz.svm");
    if (m.dimension() > 0 && m.dimension() < 4096) {
      const Eigen::VectorXd x = Eigen::VectorXd::Zero(m.dimension());
      if (!std::isfinite(double(m.predict(x)))) __builtin_trap();
    }
  } catch (const morphage::Error&) {
  }
  return 0;
}
