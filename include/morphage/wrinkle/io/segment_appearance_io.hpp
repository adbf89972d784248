/// \file segment_appearance_io.hpp
/// The segment appearance model on disk (what `morphage wrinkles appearance` writes and
/// `wrinkles render` reads), readable and writable from C++. In the directory, per part
/// P = shape (displacement) and shading (shading ratio):
///
///     P_mean.npy     float32 (D)       mean segment, D = segment_length x segment_width x channels, row-major
///     P_basis.npy    float32 (D, K)    orthonormal principal directions
///     P_stddev.npy   float32 (K)       standard deviations
///     P_beta.npy     float64 (K)       coefficients of flat skin
///     P_map.npy      float64 (N, K)    B-spline lattice of the coefficient map, N = (spans + 3)^2 nodes, C order
///     appearance.json {"format": "morphage-segment-appearance", "version": 1, "texture_size": [W, H],
///                      "segment": {"length", "width", "overlap"}, and per part {"channels", "flat",
///                      "intensity": {"intercept", "slope"}, "map": {"initial_spans", "levels"}},
///                      plus whatever the writer adds (training counts, "synthetic")}
///
/// saveSegmentAppearanceModel writes its files as a unit (other files in the folder are left
/// alone); loadSegmentAppearanceModel checks every file's shape against appearance.json.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "morphage/core/atomic_file.hpp"
#include "morphage/core/error.hpp"
#include "morphage/io/json.hpp"
#include "morphage/io/npy.hpp"
#include "morphage/wrinkle/segment_appearance_model.hpp"

namespace morphage {

namespace detail {
/// The members of appearance.json: those the writers put there (the library's and the command's
/// extras), so a typo is an error on load, not a silently ignored setting.
inline void requireSegmentAppearanceMembers(const JsonValue& meta) {
  requireKnownMembers(meta, {"format", "version", "texture_size", "segment", "training_segments", "shape", "shading", "band_width",
                             "shading_sigma", "faces", "curves", "skipped_segments", "synthetic", "trained_on", "generator", "note",
                             "seed"});
}
}  // namespace detail



/// Writes `model` into `dir` (created if missing; its files as a unit, other files left alone); `extraMeta` (an object) adds
/// members to appearance.json, `extraFiles` (name, bytes) more files to the same unit (a picture).
inline void saveSegmentAppearanceModel(const std::string& dir, const SegmentAppearanceModel& model,
                                       const JsonValue& extraMeta = JsonValue::object(),
                                       const std::vector<std::pair<std::string, std::string>>& extraFiles = {}) {
  require(extraMeta.isObject(), "saveSegmentAppearanceModel: extraMeta must be a JSON object");
  require(model.shape().channels > 0, "saveSegmentAppearanceModel: the model is not trained");
  JsonValue meta = JsonValue::object();
  meta.set("format", "morphage-segment-appearance");
  meta.set("version", 1);
  JsonValue tex = JsonValue::array();
  tex.push_back(double(model.textureWidth()));
  tex.push_back(double(model.textureHeight()));
  meta.set("texture_size", tex);
  JsonValue seg = JsonValue::object();
  seg.set("length", double(model.segmenter().segmentLength()));
  seg.set("width", double(model.segmenter().segmentWidth()));
  seg.set("overlap", double(model.segmenter().overlap()));
  meta.set("segment", seg);
  meta.set("training_segments", double(model.trainingSegments()));
  for (const char* name : {"shape", "shading"}) {
    const auto& p = std::string(name) == "shape" ? model.shape() : model.shading();
    JsonValue j = JsonValue::object();
    j.set("channels", double(p.channels));
    j.set("flat", double(p.flat));
    j.set("components", double(p.pca.numComponents()));
    JsonValue in = JsonValue::object();
    in.set("intercept", p.intercept);
    in.set("slope", p.slope);
    in.set("form", "lambda(age) = intercept + slope * age");
    j.set("intensity", in);
    JsonValue mp = JsonValue::object();
    JsonValue sp = JsonValue::array();
    sp.push_back(double(p.map.initialSpans()[0]));
    sp.push_back(double(p.map.initialSpans()[1]));
    mp.set("initial_spans", sp);
    mp.set("levels", double(p.map.levels()));
    j.set("map", mp);
    meta.set(name, j);
  }
  for (const auto& m : extraMeta.asObject()) meta.set(m.first, m.second);
  detail::requireSegmentAppearanceMembers(meta);  // what is written can be read back
  writeDirectoryFiles(dir, [&](const std::string& d) {
    for (const char* name : {"shape", "shading"}) {
      const auto& p = std::string(name) == "shape" ? model.shape() : model.shading();
      const std::string b = d + "/" + name;
      writeNpy(b + "_mean.npy", p.pca.mean());
      writeNpy(b + "_basis.npy", p.pca.basis());
      writeNpy(b + "_stddev.npy", p.pca.stddev());
      writeNpy(b + "_beta.npy", p.beta);
      const std::size_t K = std::size_t(p.pca.numComponents());
      writeNpy(b + "_map.npy", p.map.lattice().data(), {p.map.lattice().size() / K, K});
    }
    writeJsonFile(d + "/appearance.json", meta);
    for (const auto& f : extraFiles)
      writeAtomically(d + "/" + f.first, [&](std::ostream& o) { o.write(f.second.data(), std::streamsize(f.second.size())); });
  });
}

/// Reads a segment appearance model directory. Throws IOError for a missing file and
/// ParseError / InvalidArgument naming the file for wrong shapes or values.
inline SegmentAppearanceModel loadSegmentAppearanceModel(const std::string& dir) {
  if (!std::filesystem::is_directory(dir))
    throw IOError(dir, "not a segment appearance model directory (morphage wrinkles appearance)");
  const JsonValue meta = readJsonFile(dir + "/appearance.json");
  requireFormatVersion(meta, "morphage-segment-appearance", {1});
  detail::requireSegmentAppearanceMembers(meta);
  const std::vector<int> tex = meta.at("texture_size").asInts();
  if (tex.size() != 2 || tex[0] < 1 || tex[1] < 1 || tex[0] > 65536 || tex[1] > 65536)
    throw InvalidArgument(meta.at("texture_size").where() + ": expected [W, H] in 1..65536");
  const JsonValue& seg = meta.at("segment");
  const int L = int(seg.getDouble("length", 0)), Wd = int(seg.getDouble("width", 0)), O = int(seg.getDouble("overlap", -1));
  if (L < 2 || Wd < 1 || O < 0) throw InvalidArgument(seg.where() + ": segment length, width and overlap out of range");
  SegmentAppearanceModel::Parts parts;
  for (const char* name : {"shape", "shading"}) {
    const JsonValue& j = meta.at(name);
    SegmentAppearanceModel::Part& p = std::string(name) == "shape" ? parts.shape : parts.shading;
    const int C = int(j.getDouble("channels", 0)), K = int(j.getDouble("components", 0));
    if (C < 1 || C > 64 || K < 1) throw InvalidArgument(j.where() + ": channels or components out of range");
    p.channels = std::size_t(C);
    p.flat = float(j.getDouble("flat", 0));
    const std::size_t D = std::size_t(L) * std::size_t(Wd) * std::size_t(C), k = std::size_t(K);
    const std::string b = dir + "/" + name;
    const auto mean = readNpyOfShape<float>(b + "_mean.npy", {D}, "appearance.json");
    const auto basis = readNpyOfShape<float>(b + "_basis.npy", {D, k}, "appearance.json");
    const auto sd = readNpyOfShape<float>(b + "_stddev.npy", {k}, "appearance.json");
    const auto beta = readNpyOfShape<double>(b + "_beta.npy", {k}, "appearance.json");
    Eigen::MatrixXf B(static_cast<Eigen::Index>(D), static_cast<Eigen::Index>(k));
    for (std::size_t r = 0; r < D; ++r)
      for (std::size_t c = 0; c < k; ++c) B(Eigen::Index(r), Eigen::Index(c)) = basis[r * k + c];
    p.pca = PCAModel<float>(Eigen::Map<const Eigen::VectorXf>(mean.data(), Eigen::Index(D)), B,
                            Eigen::Map<const Eigen::VectorXf>(sd.data(), Eigen::Index(k)));
    p.beta = Eigen::Map<const Eigen::VectorXd>(beta.data(), Eigen::Index(k));
    const JsonValue& in = j.at("intensity");
    p.intercept = in.getDouble("intercept", 0);
    p.slope = in.getDouble("slope", 0);
    const JsonValue& mp = j.at("map");
    const std::vector<int> sp = mp.at("initial_spans").asInts();
    if (sp.size() != 2) throw InvalidArgument(mp.at("initial_spans").where() + ": expected [su, sv]");
    const int levels = int(mp.getDouble("levels", 0));
    using Map = BSplineScatteredApprox<2, Eigen::Dynamic, double>;
    Map probe({0.0, 0.0}, {double(tex[0]), double(tex[1])}, {sp[0], sp[1]}, levels);
    const std::size_t nodes = std::size_t(probe.spans()[0] + 3) * std::size_t(probe.spans()[1] + 3);
    auto lattice = readNpyOfShape<double>(b + "_map.npy", {nodes, k}, "appearance.json");
    p.map = Map::fromLattice({0.0, 0.0}, {double(tex[0]), double(tex[1])}, {sp[0], sp[1]}, levels, K, std::move(lattice));
  }
  return SegmentAppearanceModel::fromParts(WrinkleSegmenter(std::size_t(L), std::size_t(Wd), std::size_t(O)), std::size_t(tex[0]),
                                           std::size_t(tex[1]), std::move(parts));
}

}  // namespace morphage
