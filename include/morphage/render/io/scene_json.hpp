/// \file scene_json.hpp
/// The scene file of `morphage render` (docs/render.md documents every field) and the default
/// portrait scene used without one.
///
/// {
///   "camera": {"look_at": {"eye": [x,y,z], "target": [x,y,z], "up": [x,y,z], "fov_y_degrees": f}}
///             or an entry of the cameras JSON (an object with "model": "opencv" | "tsai"; kept
///             as JSON here, capture/io/cameras_json.hpp parses it),
///   "lights": [{"type": "directional", "direction": [..]}      (towards the light)
///              | {"type": "point", "position": [..], "falloff": bool}
///              | {"type": "spot", "position": [..], "direction": [..], "cone_degrees": f, "falloff": bool},
///              each with optional "color" [r,g,b], "intensity" f, "size" f],
///   "ambient": [r,g,b], "background": [r,g,b],
///   "material": {"albedo": [r,g,b], "brdf": "lambert" | "phong" | "torrance-sparrow",
///                "specular": ks, "shininess": s, "roughness": m, "ior": n},
///   "shadows": "none" | "map" | "ray", "shadow_map_size": N, "texture_srgb": bool,
///   "environment_scale": f
/// }
/// Every member is optional. A scene file starts from neutralScene() (no lights, no ambient, black
/// background, the default Material), so what a file does not say adds nothing; the portrait
/// scene (defaultPortraitScene()) is what `morphage render` uses without a scene file. Unknown
/// members are errors (they are usually typos), reported with the file, line and JSON path.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/io/json.hpp"
#include "morphage/render/brdf.hpp"
#include "morphage/render/light.hpp"
#include "morphage/render/scene_renderer.hpp"

namespace morphage {

/// A look-at perspective camera as the scene file gives it.
struct LookAtCamera {
  Eigen::Vector3d eye = Eigen::Vector3d(0, 0, 1);
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  Eigen::Vector3d up = Eigen::Vector3d(0, 1, 0);
  double fovYDegrees = 25.0;
};

/// Everything a scene file sets.
struct SceneDescription {
  RenderScene scene;               ///< lights, ambient, background, material
  bool hasLookAt = false;          ///< camera.look_at given
  LookAtCamera lookAt;
  bool hasCameraEntry = false;     ///< camera is a cameras-JSON entry
  JsonValue cameraEntry;           ///< that entry, unparsed
  ShadowMode shadows = ShadowMode::None;
  bool hasShadows = false;         ///< "shadows" given
  int shadowMapSize = 2048;
  bool textureSrgb = true;         ///< decode 8-bit textures and vertex colours from sRGB
  double environmentScale = 1.0;   ///< multiplies the environment map's radiance
};

/// The default scene: a portrait light for a face looking towards +z, seen from +z. A warm key
/// light from the upper left (as the viewer sees it), a cool fill from the right, a little
/// ambient, a dark background, and a skin-like Torrance-Sparrow material.
inline SceneDescription defaultPortraitScene() {
  SceneDescription d;
  Light key = Light::directional(Eigen::Vector3d(-0.5, 0.55, 0.8), 1.15f, Eigen::Vector3f(1.0f, 0.96f, 0.9f));
  key.size = 4.0;
  Light fill = Light::directional(Eigen::Vector3d(0.7, 0.05, 0.6), 0.35f, Eigen::Vector3f(0.85f, 0.92f, 1.0f));
  fill.size = 12.0;
  d.scene.lights = {key, fill};
  d.scene.ambient = Eigen::Vector3f(0.06f, 0.06f, 0.065f);
  d.scene.background = Eigen::Vector3f(0.03f, 0.03f, 0.035f);
  d.scene.material = Material();  // albedo 0.8, torrance-sparrow, ks 0.25, m 0.35, ior 1.4
  return d;
}

/// The starting point of a scene file: no lights, ambient 0, black background, the default
/// Material, shadows off, camera framing the mesh from +z.
inline SceneDescription neutralScene() {
  SceneDescription d;
  d.scene.lights.clear();
  d.scene.ambient.setZero();
  d.scene.background.setZero();
  d.scene.material = Material();
  return d;
}

namespace detail {

inline void sceneJsonCheckMembers(const JsonValue& v, const std::vector<std::string>& allowed) {
  for (const auto& m : v.asObject()) {
    bool ok = false;
    for (const auto& a : allowed) ok = ok || m.first == a;
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw m.second.error("unknown member \"" + m.first + "\" (expected one of: " + list + ")");
    }
  }
}

inline Eigen::Vector3d sceneJsonVec3(const JsonValue& v) {
  const std::vector<double> x = v.asDoubles(3);
  const Eigen::Vector3d r(x[0], x[1], x[2]);
  if (!r.allFinite()) throw v.error("expected 3 finite numbers");
  return r;
}

inline Eigen::Vector3f sceneJsonColor(const JsonValue& v) {
  const Eigen::Vector3d c = sceneJsonVec3(v);
  if ((c.array() < 0).any()) throw v.error("colour components must be >= 0");
  return c.cast<float>();
}

inline double sceneJsonNumber(const JsonValue& v, double lo, double hi, const char* range) {
  const double x = v.asDouble();
  if (!(x >= lo && x <= hi)) throw v.error(std::string("expected a number in ") + range + ", got " + std::to_string(x));
  return x;
}

inline Light sceneJsonLight(const JsonValue& v) {
  if (!v.isObject()) throw v.error("a light is an object {\"type\": ...}");
  const std::string type = v.at("type").asString();
  Light l;
  if (type == "directional") {
    sceneJsonCheckMembers(v, {"type", "direction", "color", "intensity", "size"});
    l.type = LightType::Directional;
    l.direction = sceneJsonVec3(v.at("direction"));
    if (!(l.direction.norm() > 0)) throw v.at("direction").error("direction is zero");
  } else if (type == "point") {
    sceneJsonCheckMembers(v, {"type", "position", "color", "intensity", "size", "falloff"});
    l.type = LightType::Point;
    l.position = sceneJsonVec3(v.at("position"));
  } else if (type == "spot") {
    sceneJsonCheckMembers(v, {"type", "position", "direction", "cone_degrees", "color", "intensity", "size", "falloff"});
    l.type = LightType::Spot;
    l.position = sceneJsonVec3(v.at("position"));
    l.direction = sceneJsonVec3(v.at("direction"));
    if (!(l.direction.norm() > 0)) throw v.at("direction").error("direction is zero");
    l.coneDegrees = sceneJsonNumber(v.at("cone_degrees"), 1e-6, 90, "(0, 90]");
  } else {
    throw v.at("type").error("expected \"directional\", \"point\" or \"spot\", got \"" + type + "\"");
  }
  if (const JsonValue* c = v.find("color")) l.color = sceneJsonColor(*c);
  if (const JsonValue* c = v.find("intensity")) l.intensity = float(sceneJsonNumber(*c, 0, 1e30, "[0, 1e30]"));
  if (const JsonValue* c = v.find("size"))
    l.size = sceneJsonNumber(*c, 0, l.type == LightType::Directional ? 89.9 : 1e30,
                             l.type == LightType::Directional ? "[0, 90) degrees" : "[0, 1e30]");
  if (const JsonValue* c = v.find("falloff")) l.falloff = c->asBool();
  return l;
}

}  // namespace detail

/// Reads a parsed scene document over `base` (members the document sets replace base's). Throws
/// InvalidArgument with the file, line and JSON path of the offending value.
inline SceneDescription sceneFromJson(const JsonValue& doc, SceneDescription base = neutralScene()) {
  if (!doc.isObject()) throw doc.error("a scene file is a JSON object");
  detail::sceneJsonCheckMembers(doc, {"camera", "lights", "ambient", "background", "material", "shadows",
                                      "shadow_map_size", "texture_srgb", "environment_scale"});
  SceneDescription d = std::move(base);
  if (const JsonValue* cam = doc.find("camera")) {
    if (!cam->isObject()) throw cam->error("camera is an object: {\"look_at\": {...}} or a cameras-JSON entry");
    if (const JsonValue* la = cam->find("look_at")) {
      detail::sceneJsonCheckMembers(*cam, {"look_at"});
      detail::sceneJsonCheckMembers(*la, {"eye", "target", "up", "fov_y_degrees"});
      d.hasLookAt = true;
      d.lookAt.eye = detail::sceneJsonVec3(la->at("eye"));
      d.lookAt.target = detail::sceneJsonVec3(la->at("target"));
      if (const JsonValue* u = la->find("up")) d.lookAt.up = detail::sceneJsonVec3(*u);
      if (const JsonValue* f = la->find("fov_y_degrees")) d.lookAt.fovYDegrees = detail::sceneJsonNumber(*f, 1e-3, 179, "(0, 180)");
      if (!((d.lookAt.target - d.lookAt.eye).norm() > 0)) throw la->error("eye and target coincide");
      if (!((d.lookAt.target - d.lookAt.eye).normalized().cross(d.lookAt.up).norm() > 1e-9))
        throw la->error("up is parallel to the view direction (or zero)");
    } else if (cam->contains("model")) {
      d.hasCameraEntry = true;
      d.cameraEntry = *cam;
    } else {
      throw cam->error("camera needs \"look_at\" or a cameras-JSON entry (with \"model\")");
    }
  }
  if (const JsonValue* ls = doc.find("lights")) {
    if (!ls->isArray()) throw ls->error("lights is an array");
    d.scene.lights.clear();
    for (const JsonValue& l : ls->asArray()) d.scene.lights.push_back(detail::sceneJsonLight(l));
  }
  if (const JsonValue* a = doc.find("ambient")) d.scene.ambient = detail::sceneJsonColor(*a);
  if (const JsonValue* b = doc.find("background")) d.scene.background = detail::sceneJsonVec3(*b).cast<float>();
  if (const JsonValue* m = doc.find("material")) {
    if (!m->isObject()) throw m->error("material is an object");
    detail::sceneJsonCheckMembers(*m, {"albedo", "brdf", "specular", "shininess", "roughness", "ior"});
    Material& mat = d.scene.material;
    if (const JsonValue* v = m->find("albedo")) mat.albedo = detail::sceneJsonColor(*v);
    if (const JsonValue* v = m->find("brdf")) {
      try {
        mat.brdf = parseBRDF(v->asString());
      } catch (const InvalidArgument& e) {
        throw v->error(e.what());
      }
    }
    if (const JsonValue* v = m->find("specular")) mat.specular = float(detail::sceneJsonNumber(*v, 0, 1e30, "[0, 1e30]"));
    if (const JsonValue* v = m->find("shininess")) mat.shininess = float(detail::sceneJsonNumber(*v, 0, 1e6, "[0, 1e6]"));
    if (const JsonValue* v = m->find("roughness")) mat.roughness = float(detail::sceneJsonNumber(*v, 1e-4, 1e3, "[1e-4, 1e3]"));
    if (const JsonValue* v = m->find("ior")) mat.ior = float(detail::sceneJsonNumber(*v, 1, 100, "[1, 100]"));
  }
  if (const JsonValue* s = doc.find("shadows")) {
    const std::string v = s->asString();
    d.hasShadows = true;
    if (v == "none") d.shadows = ShadowMode::None;
    else if (v == "map") d.shadows = ShadowMode::ShadowMap;
    else if (v == "ray") d.shadows = ShadowMode::RayCast;
    else throw s->error("expected \"none\", \"map\" or \"ray\", got \"" + v + "\"");
  }
  if (const JsonValue* s = doc.find("shadow_map_size")) d.shadowMapSize = int(detail::sceneJsonNumber(*s, 8, 16384, "[8, 16384]"));
  if (const JsonValue* s = doc.find("texture_srgb")) d.textureSrgb = s->asBool();
  if (const JsonValue* s = doc.find("environment_scale")) d.environmentScale = detail::sceneJsonNumber(*s, 0, 1e30, "[0, 1e30]");
  return d;
}

/// Reads a scene file (readJsonFile's limits and errors apply).
inline SceneDescription readSceneJson(const std::string& path) { return sceneFromJson(readJsonFile(path)); }

}  // namespace morphage
