/// \file labeled_curves_json.hpp
/// The labeled-curves JSON file: wrinkle curves of many faces on one texture layout, as the
/// occurrence, distance, length and count models are trained from them and as the sampler writes
/// constellations.
///
///     {"texture_size": [W, H],
///      "faces": [{"id": "f001", "age": 45,
///                 "wrinkles": [{"id": "w3", "region": "HF", "control_points": [[u, v], ...], "probability": 0.8}]}],
///      ...any further top-level members (kept by tools that copy the file)}
///
/// Control points are in texture pixels (u to the right, v down), 3k+1 per wrinkle (a cubic
/// Bezier spline); The face and wrinkle `id`, `region` and `probability` are optional. Ages must lie in [0, 150] and
/// control points within a quarter of the texture size of it (labeling noise is fine, a point far
/// outside is an error in the file).
#pragma once

#include <string>
#include <utility>

#include "morphage/core/error.hpp"
#include "morphage/io/json.hpp"
#include "morphage/wrinkle/labeled_curves.hpp"

namespace morphage {

namespace detail {
/// The top-level members of a labeled-curves file: the curves and the provenance the writers
/// record, so a typo is an error rather than silently ignored metadata.
inline void requireLabeledCurvesMembers(const JsonValue& j) {
  requireKnownMembers(j, {"format", "version", "texture_size", "faces", "synthetic", "generator", "seed", "note", "source",
                          "license", "units", "sampling", "valley", "depth_model", "skin", "detected_from", "prior", "threshold",
                          "sigma", "scales", "response_maximum", "noise_per_scale", "ridge_threshold"});
}
}  // namespace detail

/// The JSON document of `set`; `extra` (an object) adds top-level members after "faces".
inline JsonValue labeledCurvesToJson(const LabeledCurveSet& set, const JsonValue& extra = JsonValue::object()) {
  set.validate();
  JsonValue j = JsonValue::object();
  JsonValue size = JsonValue::array();
  size.push_back(set.width);
  size.push_back(set.height);
  j.set("texture_size", size);
  JsonValue faces = JsonValue::array();
  for (const auto& f : set.faces) {
    JsonValue jf = JsonValue::object();
    if (!f.id.empty()) jf.set("id", f.id);
    jf.set("age", f.age);
    JsonValue ws = JsonValue::array();
    for (const auto& w : f.wrinkles) {
      JsonValue jw = JsonValue::object();
      if (!w.id.empty()) jw.set("id", w.id);
      jw.set("region", w.region);
      JsonValue cps = JsonValue::array();
      for (const auto& p : w.controlPoints) {
        JsonValue pt = JsonValue::array();
        pt.push_back(p.x());
        pt.push_back(p.y());
        cps.push_back(std::move(pt));
      }
      jw.set("control_points", std::move(cps));
      if (std::isfinite(w.probability)) jw.set("probability", w.probability);
      ws.push_back(std::move(jw));
    }
    jf.set("wrinkles", std::move(ws));
    faces.push_back(std::move(jf));
  }
  j.set("faces", std::move(faces));
  if (!extra.isObject()) throw InvalidArgument("labeledCurvesToJson: extra members must be a JSON object");
  for (const auto& m : extra.asObject()) {
    if (m.first == "texture_size" || m.first == "faces")
      throw InvalidArgument("labeledCurvesToJson: extra member \"" + m.first + "\" would replace the curves");
    j.set(m.first, m.second);
  }
  detail::requireLabeledCurvesMembers(j);  // what is written can be read back
  return j;
}

/// The curves of a parsed labeled-curves document; errors name the file and the JSON path
/// (e.g. "curves.json: faces[3].wrinkles[0].control_points[2]: expected 2 numbers, got 3").
inline LabeledCurveSet labeledCurvesFromJson(const JsonValue& j) {
  if (!j.isObject()) throw j.error("a labeled-curves file is an object {\"texture_size\": [W, H], \"faces\": [...]}");
  detail::requireLabeledCurvesMembers(j);
  const std::string file = j.sourceName().empty() ? std::string("labeled curves") : j.sourceName();
  LabeledCurveSet set;
  const std::vector<int> size = j.at("texture_size").asInts();
  if (size.size() != 2) throw InvalidArgument(j.at("texture_size").where() + ": expected [W, H]");
  set.width = size[0];
  set.height = size[1];
  if (set.width < 1 || set.height < 1 || set.width > 65536 || set.height > 65536)
    throw InvalidArgument(j.at("texture_size").where() + ": " + std::to_string(set.width) + "x" +
                          std::to_string(set.height) + " is outside 1..65536");
  const JsonValue& faces = j.at("faces");
  for (std::size_t fi = 0; fi < faces.size(); ++fi) {
    const JsonValue& f = faces.at(fi);
    LabeledFace face;
    face.id = f.getString("id", "");
    face.age = f.at("age").asDouble();
    if (const JsonValue* ws = f.find("wrinkles")) {
      for (std::size_t wi = 0; wi < ws->size(); ++wi) {
        const JsonValue& w = ws->at(wi);
        LabeledWrinkle lw;
        lw.id = w.getString("id", "");
        lw.region = w.getString("region", "");
        const JsonValue& cps = w.at("control_points");
        for (std::size_t pi = 0; pi < cps.size(); ++pi) {
          const std::vector<double> p = cps.at(pi).asDoubles(2);
          lw.controlPoints.emplace_back(p[0], p[1]);
        }
        if (const JsonValue* pr = w.find("probability")) lw.probability = pr->asDouble();
        face.wrinkles.push_back(std::move(lw));
      }
    }
    set.faces.push_back(std::move(face));
  }
  set.validate(file);
  return set;
}

/// Parses labeled-curves JSON text; `name` is used in messages.
inline LabeledCurveSet parseLabeledCurves(const std::string& text, const std::string& name = "<curves>") {
  return labeledCurvesFromJson(parseJson(text, name));
}

/// Reads a labeled-curves file.
inline LabeledCurveSet readLabeledCurves(const std::string& path) { return labeledCurvesFromJson(readJsonFile(path)); }

/// Writes a labeled-curves file atomically (validated first: nothing is written for a bad set).
inline void writeLabeledCurves(const std::string& path, const LabeledCurveSet& set,
                               const JsonValue& extra = JsonValue::object()) {
  writeJsonFile(path, labeledCurvesToJson(set, extra), 1);
}

}  // namespace morphage
