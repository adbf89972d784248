/// \file wrinkle_model_io.hpp
/// The wrinkle model directory (what `morphage wrinkles train` writes and `wrinkles sample`
/// reads), readable and writable from C++:
///
///     occurrence.npy   float32 (W, H, A)  occurrence density M_p, [i][j][l] (as `morphage parzen`)
///     distance.npy     float32 (W, H)     distance map M_d in pixels, [i][j] at pixel centres
///     length.npy       float32 (W, H)     length map M_l in pixels at meta.length_trend.reference_age
///     regions.npy      uint8   (W, H)     index into meta.regions of the nearest labeled point (255: none)
///     count_model.json {"mean": [c0, c1, c2], "variance": [...]}: polynomials in the age, ascending powers
///     meta.json        {"format": "morphage-wrinkle-model", "version": 1, "size": [W, H, A],
///                       "sigma_s", "sigma_phi", "length_trend": {"intercept", "slope", "reference_age"},
///                       "regions": [...], plus whatever the writer adds (training counts, "synthetic")}
///
/// saveWrinkleModel writes its files as a unit (a failed write changes none of them; other files
/// in the folder are left alone);
/// loadWrinkleModel checks every file's shape against meta.json.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "morphage/core/atomic_file.hpp"
#include "morphage/core/error.hpp"
#include "morphage/io/json.hpp"
#include "morphage/io/npy.hpp"
#include "morphage/wrinkle/wrinkle_model.hpp"

namespace morphage {

namespace detail {
template <class T>
std::vector<T> readWrinkleGrid(const std::string& path, const std::vector<std::size_t>& shape) {
  return readNpyOfShape<T>(path, shape, "meta.json size");
}
/// The members of the metadata file: those the writers put there (the library's and the
/// commands' extras), so a typo is an error on load, not a silently ignored setting.
inline void requireWrinkleMetaMembers(const JsonValue& meta) {
  requireKnownMembers(meta, {"format", "version", "texture_size", "size", "sigma_s", "sigma_phi", "length_trend", "regions",
                      "points_per_curve", "faces", "curves", "synthetic", "generator", "note", "seed", "trained_on"});
}
}  // namespace detail

/// Writes `model` into the directory `dir` (created if missing; its files as a unit, other files left alone). `extraMeta` (an
/// object) adds members to meta.json, e.g. {"faces": 120, "synthetic": true}.
inline void saveWrinkleModel(const std::string& dir, const WrinkleModel& model,
                             const JsonValue& extraMeta = JsonValue::object()) {
  const ParzenMap3D<float>& occ = model.occurrence;
  const WrinkleMaps& maps = model.maps;
  require(occ.width() == maps.width && occ.height() == maps.height,
          "saveWrinkleModel: occurrence map " + std::to_string(occ.width()) + "x" + std::to_string(occ.height()) +
              " and distance/length maps " + std::to_string(maps.width) + "x" + std::to_string(maps.height) + " differ");
  maps.validate();
  require(extraMeta.isObject(), "saveWrinkleModel: extraMeta must be a JSON object");
  const std::size_t W = std::size_t(maps.width), H = std::size_t(maps.height), A = std::size_t(occ.angles());

  JsonValue cm = JsonValue::object();
  JsonValue mean = JsonValue::array(), var = JsonValue::array();
  for (double c : model.count.meanCoefficients()) mean.push_back(c);
  for (double c : model.count.varianceCoefficients()) var.push_back(c);
  cm.set("mean", mean);
  cm.set("variance", var);
  cm.set("form", "count(age) ~ N(sum_k mean[k] age^k, sum_k variance[k] age^k), ascending powers");

  JsonValue meta = JsonValue::object();
  meta.set("format", "morphage-wrinkle-model");
  meta.set("version", 1);
  JsonValue tex = JsonValue::array(), size = JsonValue::array();
  tex.push_back(maps.width);
  tex.push_back(maps.height);
  size.push_back(maps.width);
  size.push_back(maps.height);
  size.push_back(occ.angles());
  meta.set("texture_size", tex);
  meta.set("size", size);
  meta.set("sigma_s", occ.sigmaS());
  meta.set("sigma_phi", occ.sigmaPhi());
  JsonValue trend = JsonValue::object();
  trend.set("intercept", maps.lengthIntercept);
  trend.set("slope", maps.lengthSlope);
  trend.set("reference_age", maps.referenceAge);
  meta.set("length_trend", trend);
  JsonValue regions = JsonValue::array();
  for (const auto& r : maps.regionNames) regions.push_back(r);
  meta.set("regions", regions);
  for (const auto& m : extraMeta.asObject()) meta.set(m.first, m.second);
  detail::requireWrinkleMetaMembers(meta);  // what is written can be read back

  writeDirectoryFiles(dir, [&](const std::string& d) {
    writeNpy(d + "/occurrence.npy", occ.data().data(), {W, H, A});
    writeNpy(d + "/distance.npy", maps.distance.data(), {W, H});
    writeNpy(d + "/length.npy", maps.length.data(), {W, H});
    if (!maps.region.empty()) writeNpy(d + "/regions.npy", maps.region.data(), {W, H});
    writeJsonFile(d + "/count_model.json", cm);
    writeJsonFile(d + "/meta.json", meta);
  });
}

/// Reads a wrinkle model directory. Throws IOError for a missing file and ParseError /
/// InvalidArgument naming the file for wrong shapes or values.
inline WrinkleModel loadWrinkleModel(const std::string& dir) {
  if (!std::filesystem::is_directory(dir)) throw IOError(dir, "not a wrinkle model directory (morphage wrinkles train)");
  const JsonValue meta = readJsonFile(dir + "/meta.json");
  const JsonValue cm = readJsonFile(dir + "/count_model.json");
  requireFormatVersion(meta, "morphage-wrinkle-model", {1});
  detail::requireWrinkleMetaMembers(meta);
  const std::vector<int> size = meta.at("size").asInts();
  if (size.size() != 3) throw InvalidArgument(meta.at("size").where() + ": expected [W, H, A]");
  const int W = size[0], H = size[1], A = size[2];
  if (W < 1 || H < 1 || A < 1 || W > 65536 || H > 65536 || A > 4096)
    throw InvalidArgument(meta.at("size").where() + ": " + std::to_string(W) + "x" + std::to_string(H) + "x" +
                          std::to_string(A) + " is out of range");
  const std::size_t w = std::size_t(W), h = std::size_t(H), a = std::size_t(A);
  WrinkleModel m;
  m.occurrence = ParzenMap3D<float>(W, H, A, meta.getDouble("sigma_s", 10.0), meta.getDouble("sigma_phi", 2.0));
  {  // a density: finite and non-negative, checked here so the error names the file
    std::vector<float> occ = detail::readWrinkleGrid<float>(dir + "/occurrence.npy", {w, h, a});
    for (std::size_t k = 0; k < occ.size(); ++k)
      if (!(occ[k] >= 0) || !std::isfinite(occ[k]))
        throw ParseError(dir + "/occurrence.npy", -1, -1,
                         "value " + std::to_string(occ[k]) + " at [" + std::to_string(k / (h * a)) + "][" + std::to_string(k / a % h) + "][" +
                             std::to_string(k % a) + "]: an occurrence density must be finite and >= 0");
    m.occurrence.setData(std::move(occ));
  }
  m.maps.width = W;
  m.maps.height = H;
  m.maps.distance = detail::readWrinkleGrid<float>(dir + "/distance.npy", {w, h});
  m.maps.length = detail::readWrinkleGrid<float>(dir + "/length.npy", {w, h});
  if (std::filesystem::exists(dir + "/regions.npy"))
    m.maps.region = detail::readWrinkleGrid<std::uint8_t>(dir + "/regions.npy", {w, h});
  if (const JsonValue* r = meta.find("regions"))
    for (std::size_t i = 0; i < r->size(); ++i) m.maps.regionNames.push_back(r->at(i).asString());
  const JsonValue& tr = meta.at("length_trend");
  m.maps.lengthIntercept = tr.getDouble("intercept", 0.0);
  m.maps.lengthSlope = tr.getDouble("slope", 0.0);
  m.maps.referenceAge = tr.getDouble("reference_age", 0.0);
  m.maps.validate();
  m.count = WrinkleCountModel(cm.at("mean").asDoubles(), cm.at("variance").asDoubles());
  for (double age = 0; age <= 150; age += 10) {  // counts a face can have, at every age
    const double mean = m.count.mean(age), var = m.count.variance(age);
    if (!std::isfinite(mean) || !std::isfinite(var) || std::abs(mean) > 1e5 || var > 1e10)
      throw ParseError(dir + "/count_model.json", cm.line(), -1,
                       "the count model gives mean " + std::to_string(mean) + " and variance " + std::to_string(var) + " wrinkles at age " +
                           std::to_string(int(age)) + "; expected finite counts below 100000");
  }
  return m;
}

}  // namespace morphage
