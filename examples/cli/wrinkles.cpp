// `morphage wrinkles train|sample`: learn the geometric wrinkle model from labeled curves and
// sample age-dependent constellations (thesis 5.2-5.4, Algorithm 3).
// The curves file and the model directory are the library's formats:
// wrinkle/io/labeled_curves_json.hpp and wrinkle/io/wrinkle_model_io.hpp.
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/wrinkle/constellation_picture.hpp>
#include <morphage/wrinkle/rejection_wrinkle_sampler.hpp>
#include <morphage/wrinkle/io/labeled_curves_json.hpp>
#include <morphage/wrinkle/io/wrinkle_model_io.hpp>
#include <morphage/wrinkle/wrinkle_model.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "command.hpp"
#include "common.hpp"
#include "progress_bar.hpp"

namespace morphage_cli {

namespace {

void train(const std::string& curves, const std::string& size, double sigmaS, double sigmaPhi, int points,
           const std::string& out) {
  const auto sz = parseSize(size, 3, "--size");
  morphage::LabeledCurveSet set = morphage::readLabeledCurves(curves);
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
  morphage::JsonValue extra = morphage::JsonValue::object();
  extra.set("points_per_curve", points);
  extra.set("faces", set.faces.size());
  extra.set("curves", set.numWrinkles());
  morphage::saveWrinkleModel(out, model, extra);
  std::fprintf(stderr, "wrinkles train: %zu faces, %zu curves -> %s (count mean at 40/60/80: %.1f/%.1f/%.1f)\n",
               set.faces.size(), set.numWrinkles(), out.c_str(), model.count.mean(40), model.count.mean(60),
               model.count.mean(80));
}

}  // namespace

namespace {

void sample(const std::string& modelDir, double age, std::uint64_t seed, const std::string& out, const std::string& png,
            const std::string& include, long maxAttempts, double separation) {
  if (!std::isfinite(age) || age < 0 || age > 200) throw morphage::InvalidArgument("--age must be in [0, 200]");
  const morphage::WrinkleModel model = morphage::loadWrinkleModel(modelDir);
  morphage::RejectionWrinkleSampler::Options opt;
  if (maxAttempts > 0) opt.maxAttempts = maxAttempts;
  opt.separation = separation;
  std::vector<morphage::BezierBand<double>> user;
  if (!include.empty()) {
    const morphage::LabeledCurveSet inc = morphage::readLabeledCurves(include);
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
  morphage::JsonValue sampling = morphage::JsonValue::object();
  sampling.set("seed", seed);
  sampling.set("requested", r.requested);
  sampling.set("accepted", r.accepted);
  sampling.set("user_wrinkles", r.userWrinkles);
  sampling.set("attempts", r.attempts);
  sampling.set("max_attempts", opt.maxAttempts);
  sampling.set("traced", r.seeds);
  sampling.set("rejected_length", r.rejectedLength);
  sampling.set("rejected_border", r.rejectedBorder);
  sampling.set("rejected_overlap", r.rejectedOverlap);
  sampling.set("reached_count", r.reachedCount);
  sampling.set("max_length_tolerance_used", r.maxToleranceUsed);
  sampling.set("separation", opt.separation);
  morphage::JsonValue extra = morphage::JsonValue::object();
  extra.set("sampling", sampling);
  // Both outputs are prepared before either is written.
  morphage::Image<std::uint8_t> img;
  if (!png.empty()) {
    img = morphage::ConstellationPicture::densityBackground(model.occurrence);
    std::vector<morphage::BezierBand<double>> curves;
    for (const auto& w : res.wrinkles) curves.push_back(w.curve);
    morphage::ConstellationPicture::draw(img, curves, &model.maps, opt.separation);
  }
  morphage::writeLabeledCurves(out, set, extra);
  if (!png.empty()) morphage::writePNG(png, img);
  if (!r.reachedCount)
    std::fprintf(stderr, "wrinkles sample: warning: %d of %d wrinkles after %ld attempts (bound reached)\n",
                 int(res.wrinkles.size()), r.requested, r.attempts);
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
