/// \file cameras_json.hpp
/// The cameras JSON file of a capture rig: `{"cameras": [ {...}, ... ]}`, one entry per camera,
/// in the order the photos of a capture are given. Every entry has
///
///   - `name` (string, unique in the file), `width`, `height` (integers >= 1, pixels),
///   - `model`: `"opencv"` or `"tsai"`,
///
/// and for `"opencv"` (pinhole + Brown-Conrady, as cv::calibrateCamera writes it):
///
///   - `fx`, `fy`, `cx`, `cy` (pixels, OpenCV convention: the centre of the top-left pixel is (0, 0)),
///   - `dist`: [k1, k2, p1, p2, k3] (5 numbers; optional, default zeros),
///   - `R`: 3 x 3 nested array, world to camera rotation (rows), `t`: [tx, ty, tz] (X_c = R X + t);
///
/// for `"tsai"` (thesis Appendix A, names of the scanner's calibration files, angles in radians):
///
///   - `additional_rotation` [rx, ry, rz] and `additional_translation` [tx, ty, tz]
///     (AdditionalTransformation; optional, default zeros),
///   - `rotation` [Rx, Ry, Rz] and `translation` [Tx, Ty, Tz] (calibratedParam),
///   - `f`, `kappa1` (calibratedParam), `sx`, `dx`, `dy`, `Cx`, `Cy` (cameraParameters),
///   - `recal`: {"scale", "angle", "tx", "ty"} (textureRecal; optional, default identity).
///
/// Members not listed are rejected (a misspelt `kapa1` would otherwise be silently ignored).
/// Errors throw InvalidArgument (ParseError for JSON syntax) naming the file, the line, the camera
/// index and name and the member, e.g.
/// `rig.json:7: cameras[1].fx: expected a number, got string` or
/// `rig.json: cameras[2] ('left'): camera 'left': fx and fy must be > 0, got -1, 800`.
#pragma once

#include <Eigen/Core>

#include <set>
#include <string>
#include <vector>

#include "morphage/capture/camera_model.hpp"
#include "morphage/core/error.hpp"
#include "morphage/io/json.hpp"

namespace morphage {

namespace detail {

inline void camerasJsonCheckMembers(const JsonValue& cam, const std::vector<std::string>& allowed) {
  for (const auto& m : cam.asObject()) {
    bool ok = false;
    for (const auto& a : allowed) ok = ok || a == m.first;
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw cam.error("unknown member '" + m.first + "' (expected: " + list + ")");
    }
  }
}

inline Eigen::Vector3d camerasJsonVec3(const JsonValue& cam, const std::string& key, bool optional) {
  const JsonValue* v = optional ? cam.find(key) : &cam.at(key);  // at() throws "missing required member"
  if (!v) return Eigen::Vector3d::Zero();
  const std::vector<double> d = v->asDoubles(3);
  return Eigen::Vector3d(d[0], d[1], d[2]);
}

inline CameraModel cameraFromJsonEntry(const JsonValue& cam) {
  const std::string name = cam.at("name").asString();
  const int width = cam.at("width").asInt();
  const int height = cam.at("height").asInt();
  const std::string model = cam.at("model").asString();
  if (model == "opencv") {
    camerasJsonCheckMembers(cam, {"name", "width", "height", "model", "fx", "fy", "cx", "cy", "dist", "R", "t"});
    OpenCVCameraParameters p;
    p.fx = cam.at("fx").asDouble();
    p.fy = cam.at("fy").asDouble();
    p.cx = cam.at("cx").asDouble();
    p.cy = cam.at("cy").asDouble();
    if (const JsonValue* d = cam.find("dist")) {
      const std::vector<double> k = d->asDoubles(5);
      for (int i = 0; i < 5; ++i) p.dist[std::size_t(i)] = k[std::size_t(i)];
    }
    const JsonValue& R = cam.at("R");
    if (!R.isArray() || R.size() != 3) throw R.error("expected a 3 x 3 nested array (3 rows of 3 numbers)");
    for (std::size_t r = 0; r < 3; ++r) {
      const std::vector<double> row = R.at(r).asDoubles(3);
      for (std::size_t c = 0; c < 3; ++c) p.R(Eigen::Index(r), Eigen::Index(c)) = row[c];
    }
    p.t = camerasJsonVec3(cam, "t", false);
    return CameraModel::opencv(name, width, height, p);
  }
  if (model == "tsai") {
    camerasJsonCheckMembers(cam, {"name", "width", "height", "model", "additional_rotation", "additional_translation",
                                  "rotation", "translation", "f", "kappa1", "sx", "dx", "dy", "Cx", "Cy", "recal"});
    TsaiCameraParameters p;
    p.additionalRotation = camerasJsonVec3(cam, "additional_rotation", true);
    p.additionalTranslation = camerasJsonVec3(cam, "additional_translation", true);
    p.rotation = camerasJsonVec3(cam, "rotation", false);
    p.translation = camerasJsonVec3(cam, "translation", false);
    p.f = cam.at("f").asDouble();
    p.kappa1 = cam.at("kappa1").asDouble();
    p.sx = cam.at("sx").asDouble();
    p.dx = cam.at("dx").asDouble();
    p.dy = cam.at("dy").asDouble();
    p.Cx = cam.at("Cx").asDouble();
    p.Cy = cam.at("Cy").asDouble();
    if (const JsonValue* rc = cam.find("recal")) {
      camerasJsonCheckMembers(*rc, {"scale", "angle", "tx", "ty"});
      p.recal.scale = rc->at("scale").asDouble();
      p.recal.angle = rc->at("angle").asDouble();
      p.recal.tx = rc->at("tx").asDouble();
      p.recal.ty = rc->at("ty").asDouble();
    }
    return CameraModel::tsai(name, width, height, p);
  }
  throw cam.at("model").error("expected \"opencv\" or \"tsai\", got \"" + model + "\"");
}

}  // namespace detail

/// Cameras of a parsed cameras document; `sourceName` names the file in messages.
inline std::vector<CameraModel> camerasFromJson(const JsonValue& doc, const std::string& sourceName = "<cameras>") {
  if (!doc.isObject()) throw doc.error("a cameras file is an object {\"cameras\": [...]}");
  requireKnownMembers(doc, {"cameras"});
  const JsonValue& list = doc.at("cameras");
  if (!list.isArray()) throw list.error("expected an array of cameras");
  if (list.size() == 0) throw list.error("the file lists no cameras");
  std::vector<CameraModel> out;
  std::set<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const JsonValue& cam = list.at(i);
    if (!cam.isObject()) throw cam.error("expected a camera object");
    CameraModel c;
    try {
      c = detail::cameraFromJsonEntry(cam);
    } catch (const ParseError&) {
      throw;
    } catch (const InvalidArgument& e) {
      // Errors from the JSON getters already carry the file, line and path; errors from the
      // camera's own checks get them here.
      const std::string msg = e.what();
      if (msg.rfind(sourceName, 0) == 0) throw;
      const JsonValue* nm = cam.find("name");
      const std::string label = nm && nm->isString() ? " ('" + nm->asString() + "')" : "";
      throw InvalidArgument(sourceName + ": cameras[" + std::to_string(i) + "]" + label + ": " + msg);
    }
    if (!names.insert(c.name()).second)
      throw cam.at("name").error("duplicate camera name '" + c.name() + "' (names must be unique)");
    out.push_back(c);
  }
  return out;
}

/// Reads a cameras JSON file (see the file comment for the format).
inline std::vector<CameraModel> readCamerasJson(const std::string& path) {
  return camerasFromJson(readJsonFile(path), path);
}

/// The JSON document of `cameras` (the Tsai cameras with all optional members written).
inline JsonValue camerasToJson(const std::vector<CameraModel>& cameras) {
  JsonValue list = JsonValue::array();
  auto vec = [](const Eigen::Vector3d& v) {
    JsonValue a = JsonValue::array();
    for (int i = 0; i < 3; ++i) a.push_back(v(i));
    return a;
  };
  for (const CameraModel& c : cameras) {
    JsonValue j = JsonValue::object();
    j.set("name", c.name());
    j.set("width", c.width());
    j.set("height", c.height());
    if (c.kind() == CameraModelKind::OpenCV) {
      const OpenCVCameraParameters& p = c.opencvParameters();
      j.set("model", "opencv");
      j.set("fx", p.fx);
      j.set("fy", p.fy);
      j.set("cx", p.cx);
      j.set("cy", p.cy);
      JsonValue d = JsonValue::array();
      for (double k : p.dist) d.push_back(k);
      j.set("dist", d);
      JsonValue R = JsonValue::array();
      for (int r = 0; r < 3; ++r) R.push_back(vec(p.R.row(r).transpose()));
      j.set("R", R);
      j.set("t", vec(p.t));
    } else {
      const TsaiCameraParameters& p = c.tsaiParameters();
      j.set("model", "tsai");
      j.set("additional_rotation", vec(p.additionalRotation));
      j.set("additional_translation", vec(p.additionalTranslation));
      j.set("rotation", vec(p.rotation));
      j.set("translation", vec(p.translation));
      j.set("f", p.f);
      j.set("kappa1", p.kappa1);
      j.set("sx", p.sx);
      j.set("dx", p.dx);
      j.set("dy", p.dy);
      j.set("Cx", p.Cx);
      j.set("Cy", p.Cy);
      JsonValue rc = JsonValue::object();
      rc.set("scale", p.recal.scale);
      rc.set("angle", p.recal.angle);
      rc.set("tx", p.recal.tx);
      rc.set("ty", p.recal.ty);
      j.set("recal", rc);
    }
    list.push_back(j);
  }
  JsonValue doc = JsonValue::object();
  doc.set("cameras", list);
  return doc;
}

/// Writes a cameras JSON file atomically.
inline void writeCamerasJson(const std::string& path, const std::vector<CameraModel>& cameras) {
  writeJsonFile(path, camerasToJson(cameras));
}

/// The camera a command should use: the one named `name`, or, when `name` is empty, the only
/// camera of the file. Throws InvalidArgument naming the file and listing the names when the
/// name is unknown or the file has several cameras and no name was given.
inline const CameraModel& selectCamera(const std::vector<CameraModel>& cameras, const std::string& name,
                                       const std::string& sourceName) {
  std::string names;
  for (const auto& c : cameras) names += (names.empty() ? "'" : ", '") + c.name() + "'";
  if (name.empty()) {
    require(cameras.size() == 1, sourceName + ": " + std::to_string(cameras.size()) +
                                     " cameras, choose one with --camera (" + names + ")");
    return cameras.front();
  }
  for (const auto& c : cameras)
    if (c.name() == name) return c;
  throw InvalidArgument(sourceName + ": no camera named '" + name + "' (cameras: " + names + ")");
}

}  // namespace morphage
