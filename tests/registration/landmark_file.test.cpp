// Landmark files (registration/io/landmark_file.hpp): exact round trip, and every malformed line
// is refused with its line number and what is wrong.
#include <morphage/registration/io/landmark_file.hpp>

#include "support/test_support.hpp"

TEST_CASE("landmark files: round trip and line-numbered errors", "[registration][io][landmarks]") {
  std::vector<morphage::PointLandmark> lm = {{3, Eigen::Vector3d(0.1, -2.5e-7, 1e3), 1.0},
                                             {0, Eigen::Vector3d(1.0 / 3.0, 2, -4), 1.0}};
  const std::string path = morphage_test::tmpPath("landmarks_roundtrip.txt");
  morphage::writeLandmarks(path, lm);
  const auto back = morphage::readLandmarks(path, 10);
  REQUIRE(back.size() == 2);
  for (std::size_t i = 0; i < lm.size(); ++i) {
    CHECK(back[i].vertex == lm[i].vertex);
    CHECK(back[i].target == lm[i].target);  // exact: shortest round-trip decimals
  }
  CHECK(morphage::parseLandmarks("# only a comment\n\n  4 1 2 3 # tail comment\n", 5).size() == 1);

  auto rejects = [](const std::string& text, int line, const std::string& needle) {
    INFO(text);
    try {
      morphage::parseLandmarks(text, 10, "lm.txt");
      FAIL("accepted");
    } catch (const morphage::ParseError& e) {
      INFO(e.what());
      CHECK(e.line() == line);
      CHECK(std::string(e.what()).find(needle) != std::string::npos);
    }
  };
  rejects("1 0 0 0\n2 nan 0 0\n", 2, "finite");
  rejects("1 0 0 inf\n", 1, "finite");
  rejects("1 0 0\n", 1, "fields");
  rejects("x 0 0 0\n", 1, "vertex index");
  rejects("10 0 0 0\n", 1, "outside");
  rejects("-1 0 0 0\n", 1, "outside");
  rejects("1 0 0 0\n\n1 5 5 5\n", 3, "already has a landmark");
  rejects("1 0 0 0 7\n", 1, "fields");
  rejects("1 0 0 1e999\n", 1, "finite");
}
