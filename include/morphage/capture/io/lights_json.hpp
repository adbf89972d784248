/// \file lights_json.hpp
/// The lights JSON file of a photometric-stereo rig: `{"lights": [ {...}, ... ]}`, one entry per
/// light, in the order of the images (`--images`, `cam<c>_light<j>.png`). Every entry has
///
///   - either `position`: [x, y, z], a point light at that position (the geometry's units and
///     frame), or `direction`: [x, y, z], a distant light, the vector pointing from the surface
///     towards the light (need not be unit length, must not be zero),
///   - `intensity` (optional, default 1, > 0): scales the light's radiance,
///   - `name` (optional string).
///
/// Members not listed are rejected, as are entries with both or neither of position and
/// direction. Errors throw InvalidArgument (ParseError for JSON syntax) naming the file, line and
/// entry, e.g. `lights.json:4: lights[1]: give either "position" or "direction", not both`.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <string>
#include <vector>

#include "morphage/capture/photometric_stereo.hpp"
#include "morphage/core/error.hpp"
#include "morphage/io/json.hpp"

namespace morphage {

/// The lights of a parsed lights document; `sourceName` names the file in messages.
inline std::vector<PhotometricLight> lightsFromJson(const JsonValue& doc, const std::string& sourceName = "<lights>") {
  (void)sourceName;
  if (!doc.isObject()) throw doc.error("a lights file is an object {\"lights\": [...]}");
  for (const auto& m : doc.asObject())
    if (m.first != "lights") throw doc.error("unknown member '" + m.first + "' (expected: lights)");
  const JsonValue& list = doc.at("lights");
  if (!list.isArray()) throw list.error("expected an array of lights");
  if (list.size() == 0) throw list.error("the file lists no lights");
  std::vector<PhotometricLight> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const JsonValue& e = list.at(i);
    if (!e.isObject()) throw e.error("expected a light object {\"position\": [x, y, z]} or {\"direction\": [x, y, z]}");
    for (const auto& m : e.asObject())
      if (m.first != "position" && m.first != "direction" && m.first != "intensity" && m.first != "name")
        throw e.error("unknown member '" + m.first + "' (expected: position or direction, intensity, name)");
    const JsonValue* p = e.find("position");
    const JsonValue* d = e.find("direction");
    if ((p != nullptr) == (d != nullptr)) throw e.error(std::string("give either \"position\" or \"direction\"") + (p ? ", not both" : ""));
    const std::vector<double> v = (p ? p : d)->asDoubles(3);
    const Eigen::Vector3d vec(v[0], v[1], v[2]);
    if (!vec.allFinite()) throw (p ? p : d)->error("expected 3 finite numbers");
    if (d && !(vec.norm() > 0)) throw d->error("the direction must not be zero");
    if (const JsonValue* n = e.find("name")) (void)n->asString();
    const double intensity = e.getDouble("intensity", 1.0);
    if (!(intensity > 0) || !std::isfinite(intensity)) throw e.at("intensity").error("intensity must be > 0, got " + std::to_string(intensity));
    out.push_back(p ? PhotometricLight::point(vec, intensity) : PhotometricLight::distant(vec, intensity));
  }
  return out;
}

/// Reads a lights JSON file (see the file comment for the format).
inline std::vector<PhotometricLight> readLightsJson(const std::string& path) { return lightsFromJson(readJsonFile(path), path); }

/// The JSON document of `lights`.
inline JsonValue lightsToJson(const std::vector<PhotometricLight>& lights) {
  JsonValue list = JsonValue::array();
  for (const PhotometricLight& l : lights) {
    JsonValue j = JsonValue::object();
    JsonValue a = JsonValue::array();
    const Eigen::Vector3d& v = l.directional ? l.direction : l.position;
    for (int i = 0; i < 3; ++i) a.push_back(v(i));
    j.set(l.directional ? "direction" : "position", a);
    j.set("intensity", l.intensity);
    list.push_back(j);
  }
  JsonValue doc = JsonValue::object();
  doc.set("lights", list);
  return doc;
}

/// Writes a lights JSON file atomically.
inline void writeLightsJson(const std::string& path, const std::vector<PhotometricLight>& lights) {
  writeJsonFile(path, lightsToJson(lights));
}

}  // namespace morphage
