// A library user writes and reads a wrinkle model directory and a labeled-curves file with the
// public headers alone (no CLI): wrinkle/io/wrinkle_model_io.hpp, wrinkle/io/labeled_curves_json.hpp.
#include <morphage/synth/synthetic_curves.hpp>
#include <morphage/wrinkle/io/labeled_curves_json.hpp>
#include <morphage/wrinkle/io/wrinkle_model_io.hpp>
#include <morphage/wrinkle/wrinkle_model.hpp>

#include <filesystem>
#include <fstream>

#include "support/test_support.hpp"

namespace {

morphage::LabeledCurveSet smallPopulation() {
  morphage::SyntheticCurveGenerator::Options o;
  o.width = 96;
  o.height = 96;
  o.countScale = 0.004;
  return morphage::SyntheticCurveGenerator(o).population(12, 30, 80, 7);
}

morphage::WrinkleModel smallModel(const morphage::LabeledCurveSet& set) {
  morphage::WrinkleModel::Options opt;
  opt.angles = 8;
  opt.sigmaS = 4;
  opt.sigmaPhi = 1.5;
  return morphage::WrinkleModel::train(set, opt);
}

}  // namespace

TEST_CASE("labeled curves: JSON round trip is exact; extra members survive; bad files name the path",
          "[wrinkle][io][curves]") {
  morphage::LabeledCurveSet set = smallPopulation();
  REQUIRE(set.numWrinkles() > 5);
  set.faces[0].id = "face-000";
  set.faces[0].wrinkles[0].probability = 0.25;
  morphage::JsonValue extra = morphage::JsonValue::object();
  extra.set("synthetic", true);
  const std::string path = morphage_test::tmpPath("curves_roundtrip.json");
  morphage::writeLabeledCurves(path, set, extra);
  const morphage::LabeledCurveSet back = morphage::readLabeledCurves(path);
  REQUIRE(back.width == set.width);
  REQUIRE(back.height == set.height);
  REQUIRE(back.faces.size() == set.faces.size());
  CHECK(back.faces[0].id == "face-000");
  CHECK(back.faces[1].id.empty());
  CHECK(back.faces[0].wrinkles[0].probability == 0.25);
  for (std::size_t f = 0; f < set.faces.size(); ++f) {
    CHECK(back.faces[f].age == set.faces[f].age);
    REQUIRE(back.faces[f].wrinkles.size() == set.faces[f].wrinkles.size());
    for (std::size_t w = 0; w < set.faces[f].wrinkles.size(); ++w) {
      CHECK(back.faces[f].wrinkles[w].region == set.faces[f].wrinkles[w].region);
      REQUIRE(back.faces[f].wrinkles[w].controlPoints.size() == set.faces[f].wrinkles[w].controlPoints.size());
      for (std::size_t i = 0; i < set.faces[f].wrinkles[w].controlPoints.size(); ++i)
        CHECK(back.faces[f].wrinkles[w].controlPoints[i] == set.faces[f].wrinkles[w].controlPoints[i]);  // exact
    }
  }
  CHECK(morphage::readJsonFile(path).at("synthetic").asBool());

  auto rejects = [](const std::string& text, const std::string& needle) {
    INFO(text);
    try {
      morphage::parseLabeledCurves(text, "bad.json");
      FAIL("accepted");
    } catch (const morphage::Error& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(needle) != std::string::npos);
      CHECK(std::string(e.what()).find("bad.json") != std::string::npos);
    }
  };
  const std::string head = R"({"texture_size": [100, 100], "faces": [)";
  rejects(head + R"({"age": 200, "wrinkles": []}]})", "age");
  rejects(head + R"({"age": 40, "wrinkles": [{"region": 7, "control_points": [[1,1],[2,2],[3,3],[4,4]]}]}]})",
          "region");
  rejects(head + R"({"age": 40, "wrinkles": [{"control_points": [[1,1],[2,2],[3,3],[4000,4]]}]}]})", "far outside");
  rejects(head + R"({"age": 40, "wrinkles": [{"control_points": [[1,1],[2,2],[3,3]]}]}]})", "3k+1");
  rejects(head + R"({"age": 40, "wrinkles": [{"control_points": [[1,1],[2,2,5],[3,3],[4,4]]}]}]})",
          "control_points[1]");
  rejects(R"({"texture_size": [100], "faces": []})", "texture_size");
}

TEST_CASE("wrinkle model directory: save, load, same sampler input; a failed save keeps the old model",
          "[wrinkle][io][model]") {
  namespace fs = std::filesystem;
  const morphage::LabeledCurveSet set = smallPopulation();
  const morphage::WrinkleModel model = smallModel(set);
  const std::string dir = morphage_test::tmpPath("wrinkle_model_io");
  fs::remove_all(dir);
  morphage::JsonValue extra = morphage::JsonValue::object();
  extra.set("faces", set.faces.size());
  morphage::saveWrinkleModel(dir, model, extra);
  for (const char* f : {"occurrence.npy", "distance.npy", "length.npy", "regions.npy", "count_model.json", "meta.json"})
    CHECK(fs::exists(fs::path(dir) / f));

  const morphage::WrinkleModel back = morphage::loadWrinkleModel(dir);
  CHECK(back.occurrence.width() == model.occurrence.width());
  CHECK(back.occurrence.angles() == model.occurrence.angles());
  CHECK(back.occurrence.sigmaS() == model.occurrence.sigmaS());
  CHECK(back.occurrence.sigmaPhi() == model.occurrence.sigmaPhi());
  CHECK(std::equal(back.occurrence.data().begin(), back.occurrence.data().end(), model.occurrence.data().begin()));
  CHECK(back.maps.distance == model.maps.distance);
  CHECK(back.maps.length == model.maps.length);
  CHECK(back.maps.region == model.maps.region);
  CHECK(back.maps.regionNames == model.maps.regionNames);
  CHECK(back.maps.lengthSlope == model.maps.lengthSlope);
  CHECK(back.maps.referenceAge == model.maps.referenceAge);
  CHECK(back.count.meanCoefficients() == model.count.meanCoefficients());
  CHECK(back.count.varianceCoefficients() == model.count.varianceCoefficients());
  CHECK(morphage::readJsonFile(dir + "/meta.json").at("faces").asInt() == int(set.faces.size()));

  // A save that fails half-way (a bad extra member is refused before anything is written; a
  // throwing writer inside writeDirectoryFiles) leaves the old directory untouched.
  CHECK_THROWS_AS(morphage::saveWrinkleModel(dir, model, morphage::JsonValue(3.0)), morphage::InvalidArgument);
  CHECK_THROWS_AS(morphage::writeDirectoryFiles(dir,
                                                     [](const std::string& tmp) {
                                                       std::ofstream(tmp + "/meta.json") << "{}";
                                                       throw morphage::IOError(tmp, "disk full (simulated)");
                                                     }),
                  morphage::IOError);
  CHECK(morphage::loadWrinkleModel(dir).maps.distance == model.maps.distance);
  std::size_t leftovers = 0;
  for (const auto& e : fs::directory_iterator(fs::path(dir).parent_path()))
    if (e.path().filename().string().rfind(".wrinkle_model_io.", 0) == 0) ++leftovers;
  CHECK(leftovers == 0);

  // Shapes are checked against meta.json.
  morphage::writeNpy(dir + "/distance.npy", std::vector<float>(10, 1.f).data(), {2, 5});
  CHECK_THROWS_AS(morphage::loadWrinkleModel(dir), morphage::ParseError);
  fs::remove_all(dir);
  CHECK_THROWS_AS(morphage::loadWrinkleModel(dir), morphage::IOError);
}
