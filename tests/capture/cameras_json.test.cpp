// Cameras JSON files: round trip, every documented field read, errors naming file, camera and field.
#include <catch2/catch.hpp>

#include <morphage/capture/io/cameras_json.hpp>

#include <string>
#include <vector>

#include "support/test_support.hpp"

namespace {

const char* camerasJsonTestGood = R"({"cameras": [
  {"name": "left", "width": 640, "height": 480, "model": "opencv",
   "fx": 800, "fy": 810, "cx": 319.5, "cy": 239.5, "dist": [0.1, -0.05, 0.001, 0.002, 0.01],
   "R": [[1, 0, 0], [0, 0, -1], [0, 1, 0]], "t": [0.1, 0.2, 3]},
  {"name": "scanner", "width": 3504, "height": 2336, "model": "tsai",
   "additional_rotation": [0.01, 0.02, 0.03], "additional_translation": [1, 2, 3],
   "rotation": [0.1, 0.2, 0.3], "translation": [4, 5, 1000], "f": 25, "kappa1": 2e-4,
   "sx": 1.01, "dx": 0.0064, "dy": 0.0065, "Cx": 1750, "Cy": 1170,
   "recal": {"scale": 1.05, "angle": 0.01, "tx": 3, "ty": -2}}
]})";

std::string camerasJsonTestWrite(const std::string& name, const std::string& text) {
  const std::string p = morphage_test::tmpPath(name);
  morphage_test::writeTestFile(p, text);
  return p;
}

std::string camerasJsonTestError(const std::string& text) {
  const std::string p = camerasJsonTestWrite("cams_bad.json", text);
  try {
    morphage::readCamerasJson(p);
  } catch (const morphage::Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("cameras JSON: every field is read and survives a round trip", "[capture][cameras_json]") {
  const std::string p = camerasJsonTestWrite("cams_good.json", camerasJsonTestGood);
  const auto cams = morphage::readCamerasJson(p);
  REQUIRE(cams.size() == 2);
  const auto& o = cams[0].opencvParameters();
  CHECK(cams[0].name() == "left");
  CHECK(cams[0].width() == 640);
  CHECK(cams[0].height() == 480);
  CHECK(o.fx == 800);
  CHECK(o.fy == 810);
  CHECK(o.cx == 319.5);
  CHECK(o.cy == 239.5);
  CHECK(o.dist[4] == 0.01);
  CHECK(o.R(1, 2) == -1);
  CHECK(o.R(2, 1) == 1);
  CHECK(o.t.z() == 3);
  const auto& t = cams[1].tsaiParameters();
  CHECK(t.additionalRotation.z() == 0.03);
  CHECK(t.additionalTranslation.y() == 2);
  CHECK(t.rotation.y() == 0.2);
  CHECK(t.translation.z() == 1000);
  CHECK(t.f == 25);
  CHECK(t.kappa1 == 2e-4);
  CHECK(t.sx == 1.01);
  CHECK(t.dx == 0.0064);
  CHECK(t.dy == 0.0065);
  CHECK(t.Cx == 1750);
  CHECK(t.Cy == 1170);
  CHECK(t.recal.scale == 1.05);
  CHECK(t.recal.angle == 0.01);
  CHECK(t.recal.tx == 3);
  CHECK(t.recal.ty == -2);

  const std::string q = morphage_test::tmpPath("cams_roundtrip.json");
  morphage::writeCamerasJson(q, cams);
  const auto back = morphage::readCamerasJson(q);
  REQUIRE(back.size() == 2);
  const Eigen::Vector3d P0(0.3, 2.5, -0.1), P1(10, -20, 30);
  CHECK((back[0].project(P0) - cams[0].project(P0)).norm() == 0);
  CHECK((back[1].project(P1) - cams[1].project(P1)).norm() == 0);
  CHECK(std::isfinite(cams[0].project(P0).x()));
  CHECK(std::isfinite(cams[1].project(P1).x()));
}

TEST_CASE("cameras JSON: optional members default", "[capture][cameras_json]") {
  const auto p = camerasJsonTestWrite("cams_min.json", R"({"cameras": [
    {"name": "a", "width": 10, "height": 8, "model": "opencv", "fx": 5, "fy": 5, "cx": 4.5, "cy": 3.5,
     "R": [[1,0,0],[0,1,0],[0,0,1]], "t": [0,0,0]},
    {"name": "b", "width": 10, "height": 8, "model": "tsai", "rotation": [0,0,0], "translation": [0,0,10],
     "f": 1, "kappa1": 0, "sx": 1, "dx": 0.1, "dy": 0.1, "Cx": 4.5, "Cy": 3.5}]})");
  const auto cams = morphage::readCamerasJson(p);
  REQUIRE(cams.size() == 2);
  CHECK(cams[0].opencvParameters().dist[0] == 0);
  CHECK(cams[1].tsaiParameters().recal.scale == 1);
  CHECK(cams[1].tsaiParameters().additionalRotation.norm() == 0);
  // A point on the optical axis projects to the principal point (OpenCV pixel convention).
  CHECK((cams[0].project(Eigen::Vector3d(0, 0, 2)) - Eigen::Vector2d(4.5, 3.5)).norm() < 1e-12);
  CHECK((cams[1].project(Eigen::Vector3d(0, 0, 0)) - Eigen::Vector2d(4.5, 3.5)).norm() < 1e-12);
}

TEST_CASE("cameras JSON: errors name the file, the camera and the field", "[capture][cameras_json]") {
  const std::string base = R"({"name": "c0", "width": 10, "height": 8, "model": "opencv", "fx": 5, "fy": 5, "cx": 4.5, "cy": 3.5, "R": [[1,0,0],[0,1,0],[0,0,1]])";
  std::string e = camerasJsonTestError(R"({"cameras": [)" + base + R"(, "t": [0,0,0]}, )" + base + R"(}]})");
  CHECK_THAT(e, Catch::Contains("cams_bad.json") && Catch::Contains("cameras[1]") && Catch::Contains("\"t\""));
  e = camerasJsonTestError(R"({"cameras": [)" + base + R"(, "t": [0,0,"x"]}]})");
  CHECK_THAT(e, Catch::Contains("cams_bad.json") && Catch::Contains("cameras[0].t[2]"));
  e = camerasJsonTestError(R"({"cameras": [)" + base + R"(, "t": [0,0,0], "kapa1": 1}]})");
  CHECK_THAT(e, Catch::Contains("cameras[0]") && Catch::Contains("unknown member 'kapa1'"));
  e = camerasJsonTestError(R"({"cameras": [{"name": "c0", "width": 10, "height": 8, "model": "pinhole"}]})");
  CHECK_THAT(e, Catch::Contains("cameras[0].model") && Catch::Contains("opencv"));
  e = camerasJsonTestError(R"({"cameras": [)" + base + R"(, "t": [0,0,0]}, )" + base + R"(, "t": [0,0,0]}]})");
  CHECK_THAT(e, Catch::Contains("duplicate camera name 'c0'"));
  e = camerasJsonTestError(R"({"cameras": [{"name": "neg", "width": 10, "height": 8, "model": "opencv", "fx": -5, "fy": 5, "cx": 4.5, "cy": 3.5, "R": [[1,0,0],[0,1,0],[0,0,1]], "t": [0,0,0]}]})");
  CHECK_THAT(e, Catch::Contains("cams_bad.json: cameras[0] ('neg')") && Catch::Contains("fx and fy"));
  e = camerasJsonTestError(R"({"cameras": [{"name": "r", "width": 10, "height": 8, "model": "opencv", "fx": 5, "fy": 5, "cx": 4.5, "cy": 3.5, "R": [[1,0,0],[0,1,0]], "t": [0,0,0]}]})");
  CHECK_THAT(e, Catch::Contains("cameras[0].R") && Catch::Contains("3 x 3"));
  e = camerasJsonTestError(R"({"cameras": []})");
  CHECK_THAT(e, Catch::Contains("no cameras"));
  e = camerasJsonTestError(R"({"cameras": [)" + base + R"(, "t": [0,0,0]})");
  CHECK_THAT(e, Catch::Contains("cams_bad.json"));  // syntax error: ParseError with the line
  e = camerasJsonTestError(R"({"cameras": [{"name": "t", "width": 10, "height": 8, "model": "tsai", "rotation": [0,0,0], "translation": [0,0,10], "f": 1, "kappa1": 0, "sx": 1, "dx": 0.1, "dy": 0.1, "Cx": 4.5, "Cy": 3.5, "recal": {"scale": 1, "angle": 0, "tx": 0}}]})");
  CHECK_THAT(e, Catch::Contains("cameras[0].recal") && Catch::Contains("\"ty\""));
}

TEST_CASE("cameras JSON: selecting a camera", "[capture][cameras_json]") {
  const auto cams = morphage::readCamerasJson(camerasJsonTestWrite("cams_sel.json", camerasJsonTestGood));
  CHECK(morphage::selectCamera(cams, "scanner", "x.json").name() == "scanner");
  CHECK_THROWS_WITH(morphage::selectCamera(cams, "", "x.json"),
                    Catch::Contains("x.json: 2 cameras, choose one with --camera") && Catch::Contains("'left', 'scanner'"));
  CHECK_THROWS_WITH(morphage::selectCamera(cams, "right", "x.json"), Catch::Contains("no camera named 'right'"));
  const std::vector<morphage::CameraModel> one(cams.begin(), cams.begin() + 1);
  CHECK(morphage::selectCamera(one, "", "x.json").name() == "left");
}
