// `morphage wrinkles train|sample`: learn the geometric wrinkle model from labeled curves and
// sample age-dependent constellations (thesis 5.2-5.4, Algorithm 3).
// The curves file and the model directory are the library's formats:
// wrinkle/io/labeled_curves_json.hpp and wrinkle/io/wrinkle_model_io.hpp.
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/synth/synthetic_curves.hpp>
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
#include "wrinkle_appearance_cli.hpp"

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
  if (points < 2 || points > 100000)
    throw morphage_cli::OptionError("--points-per-curve must be in 2..100000, got " + std::to_string(points));
  if (std::filesystem::exists(out) && !std::filesystem::is_directory(out))
    throw morphage::IOError(out, "exists and is not a directory");
  // Occurrence map plus the fast path's buffers, distance/length/region maps, the samples.
  requireMemory(16.0 * double(sz[0]) * sz[1] * sz[2] + 12.0 * double(sz[0]) * sz[1] +
                    24.0 * double(set.numWrinkles()) * points,
                "wrinkles train " + size);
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

struct SampleArgs {
  std::string model, out, png, include, ages;
  double age = -1, separation = 1.0;
  std::uint64_t seed = 0;
  long maxAttempts = morphage::RejectionWrinkleSampler::Options().maxAttempts;
  bool quiet = false;
};

std::vector<double> parseAges(const std::string& s) {
  const std::vector<double> out = parseNumbers(s, ',', "--ages", "ages in [0, 150], e.g. 40,60,80");
  for (double a : out)
    if (a < 0 || a > 150) throw morphage_cli::OptionError("--ages: " + std::to_string(a) + " is not an age in [0, 150]");
  return out;
}

morphage::LabeledWrinkle toLabeled(const morphage::RejectionWrinkleSampler::Wrinkle& w, const morphage::BezierBand<double>& curve,
                                   std::size_t index) {
  morphage::LabeledWrinkle lw;
  lw.id = "w" + std::to_string(index);
  lw.region = w.region;
  for (const auto& p : curve.controlPoints()) lw.controlPoints.push_back(p);
  lw.probability = w.probability;
  return lw;
}

void sample(const SampleArgs& a) {
  const bool nested = !a.ages.empty();
  if (nested == (a.age >= 0)) throw morphage_cli::OptionError("wrinkles sample: give exactly one of --age A or --ages A1,A2,...");
  if (!nested && (!std::isfinite(a.age) || a.age > 150)) throw morphage_cli::OptionError("--age must be in [0, 150]");
  if (nested && !a.include.empty()) throw morphage_cli::OptionError("--include goes with --age, not --ages");
  if (a.maxAttempts < 1) throw morphage_cli::OptionError("--max-attempts must be >= 1, got " + std::to_string(a.maxAttempts));
  morphage::OutputSet::checkWritable(a.out);
  if (!a.png.empty()) morphage::OutputSet::checkWritable(a.png);
  const std::vector<double> ages = nested ? parseAges(a.ages) : std::vector<double>{a.age};
  const morphage::WrinkleModel model = morphage::loadWrinkleModel(a.model);
  morphage::RejectionWrinkleSampler::Options opt;
  opt.maxAttempts = a.maxAttempts;
  opt.separation = a.separation;
  std::vector<morphage::BezierBand<double>> user;
  if (!a.include.empty()) {
    const morphage::LabeledCurveSet inc = morphage::readLabeledCurves(a.include);
    for (const auto& f : inc.faces)
      for (const auto& w : f.wrinkles) user.push_back(w.curve());
  }
  const morphage::RejectionWrinkleSampler sampler(model.occurrence, model.maps, model.count, opt);
  morphage::RejectionWrinkleSampler::Result res;
  morphage::LabeledCurveSet set;
  set.width = model.maps.width;
  set.height = model.maps.height;
  std::vector<morphage::BezierBand<double>> pictured;  // the oldest constellation
  if (nested) {
    const auto prog = sampler.sampleNested(ages, a.seed);
    res = prog.oldest;
    for (std::size_t i = 0; i < ages.size(); ++i) {
      morphage::LabeledFace face;
      char id[32];
      std::snprintf(id, sizeof id, "age_%g", ages[i]);
      face.id = id;
      face.age = ages[i];
      for (int w = 0; w < prog.counts[i]; ++w)
        face.wrinkles.push_back(toLabeled(res.wrinkles[std::size_t(w)], prog.curves[i][std::size_t(w)], std::size_t(w)));
      set.faces.push_back(std::move(face));
    }
  } else {
    res = sampler.sample(a.age, a.seed, user);
    morphage::LabeledFace face;
    face.age = a.age;
    for (std::size_t w = 0; w < res.wrinkles.size(); ++w) face.wrinkles.push_back(toLabeled(res.wrinkles[w], res.wrinkles[w].curve, w));
    set.faces.push_back(std::move(face));
  }
  for (const auto& w : res.wrinkles) pictured.push_back(w.curve);
  const auto& r = res.report;
  morphage::JsonValue sampling = morphage::JsonValue::object();
  sampling.set("seed", a.seed);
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
  sampling.set("nested", nested);
  morphage::JsonValue extra = morphage::JsonValue::object();
  extra.set("sampling", sampling);
  morphage::OutputSet outputs;  // curves and picture as a unit
  outputs.addBytes(a.out, morphage::toJson(morphage::labeledCurvesToJson(set, extra), 1) + "\n");
  if (!a.png.empty()) {
    morphage::Image<std::uint8_t> img = morphage::ConstellationPicture::densityBackground(model.occurrence);
    morphage::ConstellationPicture::draw(img, pictured, &model.maps, opt.separation);
    outputs.addBytes(a.png, morphage::encodePNG(img.view()));
  }
  outputs.commit();
  if (!r.reachedCount)
    std::fprintf(stderr, "wrinkles sample: warning: %d of %d wrinkles after %ld attempts (bound reached)\n",
                 int(res.wrinkles.size()), r.requested, r.attempts);
  if (!a.quiet) {
    std::string counts;
    for (const auto& f : set.faces) counts += (counts.empty() ? "" : ", ") + std::to_string(f.wrinkles.size());
    std::fprintf(stderr, "wrinkles sample: %s wrinkles -> %s\n", counts.c_str(), a.out.c_str());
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

  auto* s = w->add_subcommand("sample", "Sample an age-dependent wrinkle constellation (Algorithm 3), or nested ones for several ages");
  auto sa = std::make_shared<SampleArgs>();
  s->add_option("--model", sa->model, "model directory from `wrinkles train`")->required();
  s->add_option("--age", sa->age, "age in years");
  s->add_option("--ages", sa->ages, "ages A1,A2,...: nested constellations, one face per age (thesis 5.4.1)");
  s->add_option("--seed", sa->seed, "random seed")->required();
  s->add_option("--out", sa->out, "output curves JSON")->required();
  s->add_option("--png", sa->png, "picture of the (oldest) constellation with occupied areas");
  s->add_option("--include", sa->include, "curves JSON of user wrinkles to include (counted; with --age)");
  s->add_option("--max-attempts", sa->maxAttempts, "bound on seed draws (>= 1)")->capture_default_str();
  s->add_option("--separation", sa->separation, "occupied radius = separation * M_d / 2")->capture_default_str();
  s->add_flag("--quiet", sa->quiet, "no summary line");
  s->callback([sa] { sample(*sa); });

  wrinkle_appearance::setup(w);

  auto* g = w->add_subcommand("synth-curves", "SYNTHETIC labeled curves from the library's documented generator (synth/synthetic_curves.hpp)");
  auto faces = std::make_shared<int>(100);
  auto gseed = std::make_shared<std::uint64_t>(0);
  auto gsize = std::make_shared<int>(512);
  auto minAge = std::make_shared<double>(20), maxAge = std::make_shared<double>(85);
  auto gout = std::make_shared<std::string>();
  g->add_option("--faces", *faces, "number of faces")->required();
  g->add_option("--seed", *gseed, "random seed")->required();
  g->add_option("--size", *gsize, "texture size S (S x S pixels)")->capture_default_str();
  g->add_option("--min-age", *minAge, "youngest age")->capture_default_str();
  g->add_option("--max-age", *maxAge, "oldest age")->capture_default_str();
  g->add_option("--out", *gout, "curves JSON (marked \"synthetic\": true)")->required();
  g->callback([=] {
    if (*faces < 1 || *faces > 1000000) throw morphage_cli::OptionError("--faces must be in 1..1000000, got " + std::to_string(*faces));
    if (*gsize < 16 || *gsize > 65536) throw morphage_cli::OptionError("--size must be in 16..65536, got " + std::to_string(*gsize));
    if (!(*minAge >= 0 && *maxAge <= 150 && *minAge <= *maxAge))
      throw morphage_cli::OptionError("--min-age/--max-age must satisfy 0 <= min <= max <= 150");
    morphage::OutputSet::checkWritable(*gout);
    morphage::SyntheticCurveGenerator::Options o;
    o.width = o.height = *gsize;
    const morphage::LabeledCurveSet set = morphage::SyntheticCurveGenerator(o).population(*faces, *minAge, *maxAge, *gseed);
    morphage::JsonValue extra = morphage::JsonValue::object();
    extra.set("synthetic", true);
    extra.set("generator", "morphage SyntheticCurveGenerator (synth/synthetic_curves.hpp): not measured data");
    extra.set("seed", *gseed);
    morphage::writeLabeledCurves(*gout, set, extra);
    std::fprintf(stderr, "wrinkles synth-curves: %zu synthetic faces, %zu curves -> %s\n", set.faces.size(),
                 set.numWrinkles(), gout->c_str());
  });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
