// The error hierarchy: positions in ParseError messages, IOError's file, and the public
// argument checks (requireFinite names the first non-finite entry).
#include <morphage/core/error.hpp>

#include <Eigen/Core>

#include <cmath>
#include <string>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("error hierarchy carries positions", "[core][error]") {
  const auto e = ParseError::atLine("a.obj", 12, "bad vertex");
  CHECK(std::string(e.what()) == "a.obj:12: bad vertex");
  CHECK(e.line() == 12);
  const auto b = ParseError::atByte("a.npy", 80, "truncated");
  CHECK(b.byteOffset() == 80);
  CHECK(std::string(b.what()).find("byte 80") != std::string::npos);
  try {
    throw IOError("x.png", "cannot open");
  } catch (const Error& err) {
    CHECK(std::string(err.what()) == "x.png: cannot open");
  }
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(2, 2);
  m(1, 0) = std::nan("");
  CHECK_THROWS_WITH(morphage::requireFinite(m, "samples"), Catch::Contains("(1, 0)"));
}
