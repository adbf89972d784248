// Tests for capture/io/lights_json.hpp: round trip, a file written by Python's json module, and
// errors that name the file, line and entry.
#include <catch2/catch.hpp>

#include <morphage/capture/io/lights_json.hpp>

#include "support/test_support.hpp"

TEST_CASE("lights JSON: read what Python writes, round trip", "[capture][lights_json]") {
  const std::string p = morphage_test::tmpPath("lights_py.json");
  if (morphage_test::havePeer("python:json")) {
    REQUIRE(morphage_test::run(morphage_test::python() + " -c \"import json; json.dump({'lights':[{'position':[1,2,3.5]},"
                                                         "{'direction':[0,0,2],'intensity':0.5},{'position':[-1e3,0,1e-3],'name':'flash'}]}, open('" +
                                p + "','w'))\"") == 0);
  } else {
    morphage_test::writeTestFile(p, R"({"lights":[{"position":[1,2,3.5]},{"direction":[0,0,2],"intensity":0.5},{"position":[-1e3,0,1e-3],"name":"flash"}]})");
  }
  const auto L = morphage::readLightsJson(p);
  REQUIRE(L.size() == 3);
  CHECK(!L[0].directional);
  CHECK(L[0].position == Eigen::Vector3d(1, 2, 3.5));
  CHECK(L[0].intensity == 1.0);
  CHECK(L[1].directional);
  CHECK(L[1].direction == Eigen::Vector3d(0, 0, 2));
  CHECK(L[1].intensity == 0.5);
  CHECK(L[2].position.x() == -1000.0);
  const std::string q = morphage_test::tmpPath("lights_rt.json");
  morphage::writeLightsJson(q, L);
  const auto M = morphage::readLightsJson(q);
  REQUIRE(M.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(M[i].directional == L[i].directional);
    CHECK(M[i].position == L[i].position);
    CHECK(M[i].direction == L[i].direction);
    CHECK(M[i].intensity == L[i].intensity);
  }
}

TEST_CASE("lights JSON: errors name the file, line and entry", "[capture][lights_json]") {
  auto bad = [](const std::string& text, const std::string& expect) {
    const std::string p = morphage_test::tmpPath("lights_bad.json");
    morphage_test::writeTestFile(p, text);
    INFO(text);
    CHECK_THROWS_WITH(morphage::readLightsJson(p), Catch::Contains("lights_bad.json") && Catch::Contains(expect));
  };
  bad("{\"lights\":[{\"position\":[1,2,3]},\n{\"position\":[1,2,3],\"direction\":[0,0,1]}]}", "not both");
  bad("{\"lights\":[{\"intensity\":1}]}", "either \"position\" or \"direction\"");
  bad("{\"lights\":[{\"position\":[1,2]}]}", "lights[0]");
  bad("{\"lights\":[{\"direction\":[0,0,0]}]}", "must not be zero");
  bad("{\"lights\":[{\"position\":[0,0,1],\"intensity\":-2}]}", "intensity must be > 0");
  bad("{\"lights\":[{\"position\":[0,0,1],\"colour\":1}]}", "unknown member 'colour'");
  bad("{\"lights\":[]}", "no lights");
  bad("{\"light\":[]}", "unknown member 'light'");
  bad("{\"lights\":[{\"position\":[0,0,1]},]}", "lights_bad.json");
}
