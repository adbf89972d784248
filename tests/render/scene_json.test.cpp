// The scene file: every field read as docs/render.md documents it, defaults kept for absent
// members, camera entries kept for the capture module, positioned errors for typos and bad values.
#include <morphage/render/io/scene_json.hpp>

#include "support/test_support.hpp"

TEST_CASE("scene JSON: all fields", "[render][scene_json]") {
  const auto d = morphage::sceneFromJson(morphage::parseJson(R"({
    "camera": {"look_at": {"eye": [0, 1, 5], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y_degrees": 20}},
    "lights": [{"type": "directional", "direction": [0, 0, 1], "color": [1, 0.5, 0.25], "intensity": 2, "size": 3},
               {"type": "point", "position": [1, 2, 3], "falloff": true},
               {"type": "spot", "position": [0, 0, 4], "direction": [0, 0, -1], "cone_degrees": 15, "size": 0.1}],
    "ambient": [0.1, 0.2, 0.3], "background": [1, 1, 1],
    "material": {"albedo": [0.5, 0.4, 0.3], "brdf": "phong", "specular": 0.2, "shininess": 50, "roughness": 0.2, "ior": 1.33},
    "shadows": "ray", "shadow_map_size": 1024, "texture_srgb": false, "environment_scale": 2.5})"));
  CHECK(d.hasLookAt);
  CHECK(d.lookAt.eye.isApprox(Eigen::Vector3d(0, 1, 5)));
  CHECK(d.lookAt.fovYDegrees == 20);
  REQUIRE(d.scene.lights.size() == 3);
  CHECK(d.scene.lights[0].type == morphage::LightType::Directional);
  CHECK(d.scene.lights[0].color.isApprox(Eigen::Vector3f(1, 0.5f, 0.25f)));
  CHECK(d.scene.lights[0].intensity == 2);
  CHECK(d.scene.lights[0].size == 3);
  CHECK(d.scene.lights[1].falloff);
  CHECK(d.scene.lights[2].coneDegrees == 15);
  CHECK(d.scene.ambient.isApprox(Eigen::Vector3f(0.1f, 0.2f, 0.3f)));
  CHECK(d.scene.background.isApprox(Eigen::Vector3f(1, 1, 1)));
  CHECK(d.scene.material.brdf == morphage::BRDF::Phong);
  CHECK(d.scene.material.shininess == 50);
  CHECK(d.scene.material.ior == Approx(1.33f));
  CHECK(d.shadows == morphage::ShadowMode::RayCast);
  CHECK(d.shadowMapSize == 1024);
  CHECK_FALSE(d.textureSrgb);
  CHECK(d.environmentScale == 2.5);
}

TEST_CASE("scene JSON: defaults and camera entries", "[render][scene_json]") {
  const auto def = morphage::defaultPortraitScene();
  CHECK(def.scene.lights.size() == 2);
  CHECK(def.scene.material.brdf == morphage::BRDF::TorranceSparrow);
  CHECK(def.scene.ambient.x() > 0);
  // A scene file starts from the neutral scene: what it does not say adds nothing.
  const auto d = morphage::sceneFromJson(morphage::parseJson(R"({"material": {"brdf": "lambert"}})"));
  CHECK(d.scene.lights.empty());
  CHECK(d.scene.ambient.isZero());
  CHECK(d.scene.background.isZero());
  CHECK(d.scene.material.albedo.isApprox(Eigen::Vector3f::Constant(0.8f)));
  CHECK_FALSE(d.hasLookAt);
  // Over the portrait scene, absent members keep its values.
  const auto over = morphage::sceneFromJson(morphage::parseJson(R"({"ambient": [0, 0, 0]})"), def);
  CHECK(over.scene.lights.size() == 2);
  CHECK(over.scene.ambient.isZero());
  const auto none = morphage::sceneFromJson(morphage::parseJson(R"({"lights": []})"));
  CHECK(none.scene.lights.empty());
  const auto cam = morphage::sceneFromJson(morphage::parseJson(R"({"camera": {"name": "c", "model": "opencv", "fx": 100}})"));
  CHECK(cam.hasCameraEntry);
  CHECK(cam.cameraEntry.at("fx").asDouble() == 100);
}

TEST_CASE("scene JSON: errors name the place", "[render][scene_json]") {
  const auto bad = [](const std::string& text) { return morphage::sceneFromJson(morphage::parseJson(text, "s.json")); };
  CHECK_THROWS_WITH(bad("{\n\"lights\": [{\"type\": \"directional\", \"direction\": [0, 0, 1], \"intensty\": 2}]}"),
                    Catch::Contains("s.json:2") && Catch::Contains("intensty"));
  CHECK_THROWS_WITH(bad(R"({"material": {"brdf": "ward"}})"), Catch::Contains("unknown BRDF 'ward'"));
  CHECK_THROWS_WITH(bad(R"({"lights": [{"type": "area"}]})"), Catch::Contains("\"area\""));
  CHECK_THROWS_WITH(bad(R"({"camera": {"look_at": {"eye": [0, 0, 1], "target": [0, 0, 1]}}})"), Catch::Contains("coincide"));
  CHECK_THROWS_WITH(bad(R"({"material": {"roughness": 0}})"), Catch::Contains("roughness"));
  CHECK_THROWS_WITH(bad(R"({"shadows": "soft"})"), Catch::Contains("\"map\""));
  CHECK_THROWS_WITH(bad(R"({"ambient": [0, 1]})"), Catch::Contains("ambient"));
  CHECK_THROWS_WITH(bad(R"({"lights": [{"type": "spot", "position": [0, 0, 1], "direction": [0, 0, -1], "cone_degrees": 120}]})"),
                    Catch::Contains("cone_degrees"));
}
