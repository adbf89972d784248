// `morphage wrinkles train|sample`: learn the geometric wrinkle model from labeled curves and
// sample age-dependent constellations (thesis 5.2-5.4, Algorithm 3).
//
// Curves JSON: {"texture_size": [W, H], "faces": [{"age": 45, "wrinkles": [{"region": "HF",
// "control_points": [[u, v], ...]}]}]}, control points in texture pixels, 3k+1 per wrinkle.
//
// Model directory written by `train`:
//   occurrence.npy   float32 (W, H, A)  occurrence density, [i][j][l] (as `morphage parzen`)
//   distance.npy     float32 (W, H)     distance map M_d in pixels, [i][j] at pixel centres
//   length.npy       float32 (W, H)     length map M_l in pixels at meta.length_trend.reference_age
//   regions.npy      uint8   (W, H)     index into meta.regions of the nearest labeled point (255: none)
//   count_model.json {"mean": [c0, c1, c2], "variance": [...]}  polynomials in the age, ascending powers
//   meta.json        sizes, sigmas, length trend, training counts
#include <morphage/io/atomic_file.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/wrinkle/constellation_picture.hpp>
#include <morphage/wrinkle/rejection_wrinkle_sampler.hpp>
#include <morphage/wrinkle/wrinkle_model.hpp>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>

#include "command.hpp"
#include "progress_bar.hpp"

namespace morphage_cli {

using nlohmann::json;

/// Reads the labeled-curve JSON (shared with `morphage parzen`).
morphage::LabeledCurveSet readCurvesJson(const std::string& path) {
  const std::string text = morphage::io::readFileBytes(path);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw morphage::ParseError(path, -1, std::int64_t(e.byte), std::string("invalid JSON: ") + e.what());
  }
  auto fail = [&](const std::string& what) { return morphage::ParseError(path, -1, -1, what); };
  if (!j.is_object()) throw fail("expected a JSON object at the top level");
  if (!j.contains("texture_size") || !j["texture_size"].is_array() || j["texture_size"].size() != 2 ||
      !j["texture_size"][0].is_number() || !j["texture_size"][1].is_number())
    throw fail("\"texture_size\" must be [W, H]");
  morphage::LabeledCurveSet set;
  set.width = j["texture_size"][0].get<int>();
  set.height = j["texture_size"][1].get<int>();
  if (set.width < 1 || set.height < 1 || set.width > 65536 || set.height > 65536)
    throw fail("texture_size " + std::to_string(set.width) + "x" + std::to_string(set.height) + " out of range");
  if (!j.contains("faces") || !j["faces"].is_array()) throw fail("\"faces\" must be an array");
  std::size_t fi = 0;
  for (const auto& f : j["faces"]) {
    const std::string where = "faces[" + std::to_string(fi) + "]";
    if (!f.is_object() || !f.contains("age") || !f["age"].is_number()) throw fail(where + ": needs a numeric \"age\"");
    morphage::LabeledFace face;
    face.age = f["age"].get<double>();
    if (f.contains("wrinkles")) {
      if (!f["wrinkles"].is_array()) throw fail(where + ".wrinkles must be an array");
      std::size_t wi = 0;
      for (const auto& w : f["wrinkles"]) {
        const std::string ww = where + ".wrinkles[" + std::to_string(wi) + "]";
        if (!w.is_object() || !w.contains("control_points") || !w["control_points"].is_array())
          throw fail(ww + ": needs \"control_points\"");
        morphage::LabeledWrinkle lw;
        if (w.contains("region") && w["region"].is_string()) lw.region = w["region"].get<std::string>();
        for (const auto& p : w["control_points"]) {
          if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
            throw fail(ww + ": control points must be [u, v] numbers");
          lw.controlPoints.emplace_back(p[0].get<double>(), p[1].get<double>());
        }
        if (lw.controlPoints.size() < 4 || (lw.controlPoints.size() - 1) % 3 != 0)
          throw fail(ww + ": " + std::to_string(lw.controlPoints.size()) + " control points, expected 3k+1 (k >= 1)");
        if (w.contains("probability") && w["probability"].is_number()) lw.probability = w["probability"].get<double>();
        face.wrinkles.push_back(std::move(lw));
        ++wi;
      }
    }
    set.faces.push_back(std::move(face));
    ++fi;
  }
  try {
    set.validate(path);
  } catch (const morphage::InvalidArgument& e) {
    throw fail(e.what());
  }
  return set;
}

/// Writes the labeled-curve JSON (plus optional extra top-level keys).
void writeCurvesJson(const std::string& path, const morphage::LabeledCurveSet& set, const json& extra = json::object()) {
  json j;
  j["texture_size"] = {set.width, set.height};
  j["faces"] = json::array();
  for (const auto& f : set.faces) {
    json jf;
    jf["age"] = f.age;
    jf["wrinkles"] = json::array();
    for (const auto& w : f.wrinkles) {
      json jw;
      jw["region"] = w.region;
      jw["control_points"] = json::array();
      for (const auto& p : w.controlPoints) jw["control_points"].push_back({p.x(), p.y()});
      if (std::isfinite(w.probability)) jw["probability"] = w.probability;
      jf["wrinkles"].push_back(jw);
    }
    j["faces"].push_back(jf);
  }
  for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  const std::string text = j.dump(1);
  morphage::io::writeAtomically(path, [&](std::ostream& o) { o << text << "\n"; });
}

/// Parses "WxH" or "WxHxA".
std::vector<int> parseSize(const std::string& s, std::size_t parts, const std::string& flag) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, 'x')) {
    try {
      std::size_t used = 0;
      const int v = std::stoi(tok, &used);
      if (used != tok.size() || v < 1) throw std::invalid_argument(tok);
      out.push_back(v);
    } catch (const std::exception&) {
      throw morphage::InvalidArgument(flag + ": '" + s + "' is not a size (expected " +
                                      (parts == 3 ? "WxHxA" : "WxH") + " with positive integers)");
    }
  }
  if (out.size() != parts)
    throw morphage::InvalidArgument(flag + ": '" + s + "' has " + std::to_string(out.size()) + " parts, expected " +
                                    std::to_string(parts));
  return out;
}

namespace {

json readJsonFile(const std::string& path) {
  try {
    return json::parse(morphage::io::readFileBytes(path));
  } catch (const json::parse_error& e) {
    throw morphage::ParseError(path, -1, std::int64_t(e.byte), std::string("invalid JSON: ") + e.what());
  }
}

void writeJsonFile(const std::string& path, const json& j) {
  const std::string text = j.dump(2);
  morphage::io::writeAtomically(path, [&](std::ostream& o) { o << text << "\n"; });
}

void makeDir(const std::string& dir) {
  struct stat st;
  if (::stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) throw morphage::IOError(dir, "exists and is not a directory");
    return;
  }
  if (::mkdir(dir.c_str(), 0755) != 0) throw morphage::IOError(dir, "cannot create directory");
}

void train(const std::string& curves, const std::string& size, double sigmaS, double sigmaPhi, int points,
           const std::string& out) {
  const auto sz = parseSize(size, 3, "--size");
  morphage::LabeledCurveSet set = readCurvesJson(curves);
  if (sz[0] != set.width || sz[1] != set.height)
    throw morphage::InvalidArgument("--size " + size + ": W x H must equal the curves' texture_size " +
                                    std::to_string(set.width) + "x" + std::to_string(set.height));
  if (set.numWrinkles() == 0) throw morphage::InvalidArgument(curves + ": no wrinkles to train on");
  morphage::WrinkleModel::Options opt;
  opt.angles = sz[2];
  opt.sigmaS = sigmaS;
  opt.sigmaPhi = sigmaPhi;
  opt.pointsPerCurve = points;
  ProgressBar bar("wrinkles train");
  const morphage::WrinkleModel model = morphage::WrinkleModel::train(set, opt, bar.callback());
  bar.finish();
  makeDir(out);
  const std::size_t W = std::size_t(set.width), H = std::size_t(set.height), A = std::size_t(sz[2]);
  morphage::io::writeNpy(out + "/occurrence.npy", model.occurrence.data().data(), {W, H, A});
  morphage::io::writeNpy(out + "/distance.npy", model.maps.distance.data(), {W, H});
  morphage::io::writeNpy(out + "/length.npy", model.maps.length.data(), {W, H});
  morphage::io::writeNpy(out + "/regions.npy", model.maps.region.data(), {W, H});
  json cm;
  cm["mean"] = model.count.meanCoefficients();
  cm["variance"] = model.count.varianceCoefficients();
  cm["form"] = "count(age) ~ N(sum_k mean[k] age^k, sum_k variance[k] age^k), ascending powers";
  writeJsonFile(out + "/count_model.json", cm);
  json meta;
  meta["format"] = "morphage-wrinkle-model";
  meta["version"] = 1;
  meta["texture_size"] = {set.width, set.height};
  meta["size"] = {set.width, set.height, sz[2]};
  meta["sigma_s"] = sigmaS;
  meta["sigma_phi"] = sigmaPhi;
  meta["points_per_curve"] = points;
  meta["length_trend"] = {{"intercept", model.maps.lengthIntercept},
                          {"slope", model.maps.lengthSlope},
                          {"reference_age", model.maps.referenceAge}};
  meta["regions"] = model.maps.regionNames;
  meta["faces"] = set.faces.size();
  meta["curves"] = set.numWrinkles();
  writeJsonFile(out + "/meta.json", meta);
  std::fprintf(stderr, "wrinkles train: %zu faces, %zu curves -> %s (count mean at 40/60/80: %.1f/%.1f/%.1f)\n",
               set.faces.size(), set.numWrinkles(), out.c_str(), model.count.mean(40), model.count.mean(60),
               model.count.mean(80));
}

template <class T>
std::vector<T> readGrid(const std::string& path, const std::vector<std::size_t>& shape) {
  const morphage::io::NpyArray a = morphage::io::readNpy(path);
  if (a.shape != shape) {
    std::string got, want;
    for (auto s : a.shape) got += (got.empty() ? "" : "x") + std::to_string(s);
    for (auto s : shape) want += (want.empty() ? "" : "x") + std::to_string(s);
    throw morphage::ParseError(path, -1, -1, "shape " + got + ", expected " + want);
  }
  return a.toVector<T>();
}

}  // namespace

/// Loads a model directory written by `wrinkles train`.
morphage::WrinkleModel loadWrinkleModel(const std::string& dir) {
  const json meta = readJsonFile(dir + "/meta.json");
  const json cm = readJsonFile(dir + "/count_model.json");
  auto fail = [&](const std::string& what) { return morphage::ParseError(dir + "/meta.json", -1, -1, what); };
  if (!meta.contains("size") || !meta["size"].is_array() || meta["size"].size() != 3) throw fail("needs \"size\": [W, H, A]");
  const int W = meta["size"][0].get<int>(), H = meta["size"][1].get<int>(), A = meta["size"][2].get<int>();
  if (W < 1 || H < 1 || A < 1 || W > 65536 || H > 65536 || A > 4096) throw fail("size out of range");
  morphage::WrinkleModel m;
  const std::size_t w = std::size_t(W), h = std::size_t(H), a = std::size_t(A);
  m.occurrence = morphage::ParzenMap3D<float>(W, H, A, meta.value("sigma_s", 10.0), meta.value("sigma_phi", 2.0));
  m.occurrence.setData(readGrid<float>(dir + "/occurrence.npy", {w, h, a}));
  m.maps.width = W;
  m.maps.height = H;
  m.maps.distance = readGrid<float>(dir + "/distance.npy", {w, h});
  m.maps.length = readGrid<float>(dir + "/length.npy", {w, h});
  struct stat st;
  if (::stat((dir + "/regions.npy").c_str(), &st) == 0) m.maps.region = readGrid<std::uint8_t>(dir + "/regions.npy", {w, h});
  if (meta.contains("regions")) m.maps.regionNames = meta["regions"].get<std::vector<std::string>>();
  const json& tr = meta.at("length_trend");
  m.maps.lengthIntercept = tr.value("intercept", 0.0);
  m.maps.lengthSlope = tr.value("slope", 0.0);
  m.maps.referenceAge = tr.value("reference_age", 0.0);
  m.maps.validate();
  if (!cm.contains("mean") || !cm.contains("variance"))
    throw morphage::ParseError(dir + "/count_model.json", -1, -1, "needs \"mean\" and \"variance\" coefficient arrays");
  m.count = morphage::WrinkleCountModel(cm["mean"].get<std::vector<double>>(), cm["variance"].get<std::vector<double>>());
  return m;
}

namespace {

void sample(const std::string& modelDir, double age, std::uint64_t seed, const std::string& out, const std::string& png,
            const std::string& include, long maxAttempts, double separation) {
  if (!std::isfinite(age) || age < 0 || age > 200) throw morphage::InvalidArgument("--age must be in [0, 200]");
  const morphage::WrinkleModel model = loadWrinkleModel(modelDir);
  morphage::RejectionWrinkleSampler::Options opt;
  if (maxAttempts > 0) opt.maxAttempts = maxAttempts;
  opt.separation = separation;
  std::vector<morphage::BezierBand<double>> user;
  if (!include.empty()) {
    const morphage::LabeledCurveSet inc = readCurvesJson(include);
    for (const auto& f : inc.faces)
      for (const auto& w : f.wrinkles) user.push_back(w.curve());
  }
  const morphage::RejectionWrinkleSampler sampler(model.occurrence, model.maps, model.count, opt);
  const auto res = sampler.sample(age, seed, user);
  morphage::LabeledCurveSet set;
  set.width = model.maps.width;
  set.height = model.maps.height;
  morphage::LabeledFace face;
  face.age = age;
  for (const auto& w : res.wrinkles) {
    morphage::LabeledWrinkle lw;
    lw.region = w.region;
    for (const auto& p : w.curve.controlPoints()) lw.controlPoints.push_back(p);
    lw.probability = w.probability;
    face.wrinkles.push_back(std::move(lw));
  }
  set.faces.push_back(std::move(face));
  const auto& r = res.report;
  json extra;
  extra["sampling"] = {{"seed", seed},
                       {"requested", r.requested},
                       {"accepted", r.accepted},
                       {"user_wrinkles", r.userWrinkles},
                       {"attempts", r.attempts},
                       {"max_attempts", opt.maxAttempts},
                       {"traced", r.seeds},
                       {"rejected_length", r.rejectedLength},
                       {"rejected_border", r.rejectedBorder},
                       {"rejected_overlap", r.rejectedOverlap},
                       {"reached_count", r.reachedCount},
                       {"max_length_tolerance_used", r.maxToleranceUsed},
                       {"separation", opt.separation}};
  writeCurvesJson(out, set, extra);
  if (!r.reachedCount)
    std::fprintf(stderr, "wrinkles sample: warning: %d of %d wrinkles after %ld attempts (bound reached)\n",
                 int(res.wrinkles.size()), r.requested, r.attempts);
  if (!png.empty()) {
    morphage::Image<std::uint8_t> img = morphage::ConstellationPicture::densityBackground(model.occurrence);
    std::vector<morphage::BezierBand<double>> curves;
    for (const auto& w : res.wrinkles) curves.push_back(w.curve);
    morphage::ConstellationPicture::draw(img, curves, &model.maps, opt.separation);
    morphage::io::writePNG(png, img);
  }
}

void setup(CLI::App& app) {
  auto* w = app.add_subcommand("wrinkles", "Learn wrinkle occurrence from labeled curves and sample constellations");
  w->require_subcommand(1);

  auto* t = w->add_subcommand("train", "Occurrence, distance and length maps and the count model from labeled curves");
  auto curves = std::make_shared<std::string>();
  auto size = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto sigmaS = std::make_shared<double>(10.0);
  auto sigmaPhi = std::make_shared<double>(2.0);
  auto points = std::make_shared<int>(50);
  t->add_option("--curves", *curves, "labeled curves JSON")->required();
  t->add_option("--size", *size, "occurrence map size WxHxA (W x H = texture_size)")->required();
  t->add_option("--sigma-s", *sigmaS, "spatial kernel sigma in pixels")->required();
  t->add_option("--sigma-phi", *sigmaPhi, "angle kernel sigma in bins of pi/A")->required();
  t->add_option("--points-per-curve", *points, "equidistant points per curve")->capture_default_str();
  t->add_option("--out", *out, "model directory")->required();
  t->callback([=] { train(*curves, *size, *sigmaS, *sigmaPhi, *points, *out); });

  auto* s = w->add_subcommand("sample", "Sample an age-dependent wrinkle constellation (Algorithm 3)");
  auto model = std::make_shared<std::string>();
  auto age = std::make_shared<double>(0);
  auto seed = std::make_shared<std::uint64_t>(0);
  auto sout = std::make_shared<std::string>();
  auto png = std::make_shared<std::string>();
  auto include = std::make_shared<std::string>();
  auto maxAttempts = std::make_shared<long>(0);
  auto separation = std::make_shared<double>(1.0);
  s->add_option("--model", *model, "model directory from `wrinkles train`")->required();
  s->add_option("--age", *age, "age in years")->required();
  s->add_option("--seed", *seed, "random seed")->required();
  s->add_option("--out", *sout, "output curves JSON")->required();
  s->add_option("--png", *png, "picture of the constellation with occupied areas");
  s->add_option("--include", *include, "curves JSON of user wrinkles to include (counted)");
  s->add_option("--max-attempts", *maxAttempts, "bound on seed draws (default 4000000)");
  s->add_option("--separation", *separation, "occupied radius = separation * M_d / 2")->capture_default_str();
  s->callback([=] { sample(*model, *age, *seed, *sout, *png, *include, *maxAttempts, *separation); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
