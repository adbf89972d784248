// `morphage age`: age progression of a 3D face with shape aging and wrinkles, rendered
// (thesis 6.1, 6.4), and `morphage aging build-model`: the model directory from a population.
//   morphage age --model M --face F.obj [--texture T.png] [--age 35] --to 45,55,65,75 [--seed S]
//       [--sigma 0.01] [--linear] [--no-wrinkles] [--size 1024] [--render-size 1024] --out-dir O
//   morphage aging build-model --population P --out-dir M
// Outputs of `age` (per target a): age_<a>.obj, age_<a>_texture.png, age_<a>_displacement.npy,
// age_<a>_normals_{r,g,b}.png, age_<a>_render.png, age_<a>_shading.png; progression.png,
// progression.html, report.json - written as one unit after everything has been computed.
#if MORPHAGE_HAVE_HDF5
#include <morphage/aging/age_progression.hpp>
#include <morphage/aging/aging_model.hpp>
#include <morphage/aging/aging_model_builder.hpp>
#include <morphage/aging/face_from_skull.hpp>
#endif
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/io/obj.hpp>
#include <morphage/io/png_encoder.hpp>

#include <morphage/io/json.hpp>

#include <chrono>
#include <functional>
#include <future>
#include <map>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include "command.hpp"
#include "common.hpp"
#include "contact_sheet.hpp"
#include "learned_appearance.hpp"
#include "progress_bar.hpp"
#include "progression_page.hpp"
#include "scan_aging.hpp"

namespace morphage_cli {

namespace {

struct AgeArgs {
  std::string model, face, texture, outDir, to, appearance;
  std::string scan, scanTexture, landmarks, registration;  // scan in, aged scan out
  std::optional<double> age;
  std::uint64_t seed = 0;
  double sigma = 0.01;
  bool linear = false, noWrinkles = false, clampAges = false, force = false;
  int size = 1024, renderSize = 1024;
};

#if MORPHAGE_HAVE_HDF5
/// "45" for whole ages, "45.5" otherwise: the file-name part of an age.
std::string ageName(double a) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", a);
  return b;
}

void runAge(const AgeArgs& a) {
  // Check everything before the long work: arguments, model, face, texture, output folder.
  const std::vector<double> requested = parseNumbers(a.to, ',', "--to", "target ages A1,A2,...");
  for (std::size_t i = 0; i < requested.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (ageName(requested[i]) == ageName(requested[j])) throw morphage_cli::OptionError("--to: age " + ageName(requested[i]) + " given twice");
  if (std::filesystem::exists(a.outDir) && !std::filesystem::is_directory(a.outDir))
    throw morphage::IOError(a.outDir, "exists and is not a directory");
  {  // the folder (or the nearest existing parent that will hold it) must be writable now
    std::filesystem::path p = std::filesystem::absolute(a.outDir);
    while (!std::filesystem::exists(p) && p.has_parent_path() && p != p.parent_path()) p = p.parent_path();
    if (::access(p.c_str(), W_OK) != 0) throw morphage::IOError(p.string(), "is not writable (for --out-dir " + a.outDir + ")");
    for (double t : requested)
      if (std::filesystem::is_directory(a.outDir + "/age_" + ageName(t) + ".obj"))
        throw morphage::IOError(a.outDir + "/age_" + ageName(t) + ".obj", "is a directory");
  }
  const bool withScan = !a.scan.empty();
  if (withScan == !a.face.empty()) throw OptionError("give either --face (registered onto the template) or --scan");
  if (withScan && a.landmarks.empty() == a.registration.empty())
    throw OptionError("--scan needs either --landmarks L.txt (the template is registered onto the scan) or --registration R.obj");
  if (!withScan && (!a.landmarks.empty() || !a.registration.empty() || !a.scanTexture.empty()))
    throw OptionError("--landmarks, --registration and --scan-texture go with --scan");
  const morphage::AgingModel model = morphage::AgingModel::load(a.model);
  // With --scan: the scan, its texture and its registration (read, or computed now), checked
  // before anything is written; the face to age is the registered template, in the scan's frame.
  std::optional<ScanInput> scan;
  if (withScan) scan = readScanInput(a, model);
  const morphage::TriangleMesh<double> face = withScan ? scan->registration : morphage::readOBJ<double>(a.face);
  morphage::Image<std::uint8_t> texture;
  if (!a.texture.empty()) texture = morphage::readImage(a.texture);
  else if (!withScan && !face.textureFile.empty() && std::filesystem::exists(face.textureFile)) texture = morphage::readImage(face.textureFile);
  morphage::AgeProgressionOptions opt;
  opt.linear = a.linear;
  opt.wrinkles = !a.noWrinkles;
  opt.clampAges = a.clampAges;
  opt.mapSize = a.size;
  opt.renderSize = a.renderSize;
  opt.sigma = a.sigma;
  opt.seed = a.seed;
  opt.force = a.force;
  // the learned segment appearance (wrinkles appearance) instead of the parametric groove
  std::optional<LearnedAppearance> learned;
  if (!a.appearance.empty()) {
    if (a.noWrinkles) throw morphage_cli::OptionError("--appearance draws wrinkles; it cannot go with --no-wrinkles");
    learned = loadLearnedAppearance(a.appearance);
    opt.learnedAppearance = &learned->model;
    opt.learnedBandWidth = learned->bandWidth;
  }
  requireMemory(double(requested.size()) * (double(a.size) * a.size * 70.0 + double(a.renderSize) * a.renderSize * 60.0),
                "age: " + std::to_string(requested.size()) + " ages at " + std::to_string(a.size) + "^2");
  ProgressBar bar("age");
  opt.progress = bar.callback();
  std::vector<std::string> warnings;
  morphage::AgeProgression(model, opt).checkInputs(face, requested, &warnings);
  for (const auto& w : warnings) std::fprintf(stderr, "age: warning: %s\n", w.c_str());

  // Each frame's files are encoded and staged by a helper thread while the next age is
  // computed (the aging leaves a core idle in its serial parts), and the frame's maps are
  // released: memory stays at two frames' worth. Nothing is renamed into place before every
  // file is written (OutputSet); a failed run removes its staged files and the output folder if
  // this run created it, and nothing else.
  const std::string dir = a.outDir + "/";
  morphage::OutputSet out;
  out.createDirectories(a.outDir);
  std::vector<ProgressionFrame> pageFrames;
  std::future<void> encoding;   // destroyed first: waits for the helper thread
  const morphage::AgeProgression job(model, opt);
  std::optional<ScanOutputs> scanOut;
  std::vector<morphage::Image<std::uint8_t>> scanRenders;
  if (scan) scanOut.emplace(*scan, job, texture.empty() ? nullptr : &texture);
  opt.onFrame = [&](morphage::AgeFrame& f) {
    if (encoding.valid()) encoding.get();  // one frame in flight; rethrows its error
    if (scanOut) scanRenders.push_back(scanOut->stageAge(f, out, dir + "scan_age_" + ageName(f.target)));
    auto maps = std::make_shared<morphage::AgeFrame>();
    maps->target = f.target;
    maps->mesh = std::move(f.mesh);
    maps->texture = std::move(f.texture);
    maps->displacement = std::move(f.displacement);
    maps->normals = std::move(f.normals);
    maps->render = f.render;  // the frame keeps its renders for the contact sheet
    maps->shading = f.shading;
    f.mesh = {};
    f.texture = {};
    f.displacement = {};
    f.normals = {};
    encoding = std::async(std::launch::async, [&out, &pageFrames, maps, p = dir + "age_" + ageName(f.target)] {
      const morphage::AgeFrame& m = *maps;
      const std::string render = morphage::encodePNG(m.render.view()), shading = morphage::encodePNG(m.shading.view());
      out.stage(p + "_render.png", render);
      out.stage(p + "_shading.png", shading);
      pageFrames.push_back({m.target, render, shading});  // also inlined into progression.html
      out.stage(p + ".obj", morphage::encodeOBJ(m.mesh));
      out.stage(p + "_texture.png", morphage::encodePNGFast(m.texture.view()));
      out.stage(p + "_displacement.npy", morphage::encodeNpy(m.displacement.data(), {m.displacement.height(), m.displacement.width(), 3}));
      const char* ch = "rgb";
      for (std::size_t c = 0; c < 3; ++c) {
        const morphage::Image<float>& nm = m.normals[c];
        morphage::Image<std::uint8_t> n(nm.width(), nm.height(), 3);
        for (std::size_t k = 0; k < n.size(); ++k) n.data()[k] = std::uint8_t(127.5f * (nm.data()[k] + 1.0f) + 0.5f);
        out.stage(p + "_normals_" + std::string(1, ch[c]) + ".png", morphage::encodePNGFast(n.view()));
      }
    });
  };
  const morphage::AgeProgression runJob(model, opt);  // with the frame hook

  const auto t0 = std::chrono::steady_clock::now();
  const morphage::AgeProgressionResult res = runJob.run(face, texture.empty() ? nullptr : &texture, a.age, requested);
  const double computeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (encoding.valid()) encoding.get();
  bar.finish();
  for (std::size_t i = warnings.size(); i < res.warnings.size(); ++i) std::fprintf(stderr, "age: warning: %s\n", res.warnings[i].c_str());

  Json rep;
  rep["model"] = a.model;
  rep["face"] = withScan ? std::string("registration.obj") : a.face;
  rep["synthetic_model"] = model.synthetic;
  if (model.synthetic) rep["note"] = "SYNTHETIC model: " + model.note;
  rep["start_age"] = res.startAge;
  rep["start_age_estimated"] = res.startAgeEstimated;
  rep["seed"] = jsonUnsigned(a.seed);
  rep["sigma"] = a.sigma;
  rep["method"] = a.linear ? "linear" : "svr";
  rep["wrinkles"] = !a.noWrinkles;
  rep["wrinkle_appearance"] = a.appearance.empty() ? std::string("parametric") : "learned: " + a.appearance;
  if (learned) rep["wrinkle_appearance_synthetic"] = learned->synthetic;
  rep["map_size"] = a.size;
  rep["sampled_wrinkles"] = res.sampledWrinkles;
  rep["warnings"] = jsonArray(res.warnings);  // input clamping, sampler shortfalls, a forced face
  for (const auto& kv : res.startAttributes) rep["start_attributes"][kv.first] = kv.second;
  {  // how the input sat against the model: x_model = scale R x_input + translation
    const morphage::FaceAlignment& fa = res.alignment;
    Json al;
    al["scale"] = fa.toModel.scale;
    for (int r = 0; r < 3; ++r) al["rotation"].push_back(jsonArray({fa.toModel.rotation(r, 0), fa.toModel.rotation(r, 1), fa.toModel.rotation(r, 2)}));
    al["translation"] = jsonArray({fa.toModel.translation.x(), fa.toModel.translation.y(), fa.toModel.translation.z()});
    al["rms"] = fa.rms;
    al["rms_relative"] = fa.rmsRelative;
    al["rms_relative_limit"] = fa.rmsLimit;
    al["maps"] = "input -> model: x_model = scale * rotation * x_input + translation; meshes are written in the input's frame";
    rep["alignment"] = al;
    rep["plausibility"] = jsonObject({{"mahalanobis", fa.mahalanobis}, {"threshold", fa.mahalanobisThreshold}, {"plausible", fa.plausible},
                                      {"forced", !fa.plausible}});
    rep["model_units"] = model.units;
  }
  std::vector<const morphage::Image<std::uint8_t>*> tiles;
  std::vector<std::string> captions;
  for (std::size_t i = 0; i < res.frames.size(); ++i) {
    const morphage::AgeFrame& f = res.frames[i];
    tiles.push_back(scan ? &scanRenders[i] : &f.render);  // with --scan the sheet shows the aged scan
    captions.push_back("age " + ageName(f.target));
    Json j;
    j["target"] = f.target;
    j["predicted"] = f.predicted;
    j["wrinkle_ids"] = jsonArray(f.wrinkleIds);
    j["wrinkle_count"] = f.wrinkleIds.size();
    j["expected_wrinkles"] = f.expectedWrinkles;
    j["seconds"] = f.seconds;
    j["fit_rounds"] = f.fitRounds;
    for (const auto& kv : f.stageSeconds) j["stage_seconds"][kv.first] = kv.second;
    for (const auto& kv : f.attributes) j["attributes"][kv.first] = kv.second;
    for (const auto& kv : f.colorAttributes) j["color_attributes"][kv.first] = kv.second;
    rep["ages"].push_back(j);
  }
  if (scan) {
    scan->stageRegistration(out, dir);
    rep["scan"] = scanOut->report();
  }
  const std::string footer = model.synthetic ? "synthetic model - not measured data" : "";
  const morphage::Image<std::uint8_t> sheet = contactSheet(tiles, captions, std::min(512, a.renderSize), footer);
  out.addBytes(dir + "progression.png", morphage::encodePNG(sheet.view()));
  out.addBytes(dir + "progression.html",
               progressionHtml(pageFrames, "morphage age progression: " + std::filesystem::path(withScan ? a.scan : a.face).filename().string(),
                               model.synthetic ? "Synthetic aging model (generated faces, not measured data)." : "Aging model: " + a.model));
  rep["compute_seconds"] = computeSeconds;  // the aging (the first frames' files are written meanwhile)
  rep["encode_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - computeSeconds;
  out.addBytes(dir + "report.json", jsonText(rep));
  out.commit();
  std::fprintf(stderr, "age: %zu ages from %.1f%s -> %s\n", res.frames.size(), res.startAge,
               res.startAgeEstimated ? " (estimated)" : "", a.outDir.c_str());
  for (const auto& f : res.frames)
    std::fprintf(stderr, "  age %s: predicted %.2f, %zu wrinkles (expected %.1f), %.2f s\n", ageName(f.target).c_str(), f.predicted,
                 f.wrinkleIds.size(), f.expectedWrinkles, f.seconds);
}
#endif

#if MORPHAGE_HAVE_HDF5
/// `face-from-skull --set NAME=VALUE` (absolute) or NAME=+D / NAME=-D (change of the prediction).
void runFaceFromSkull(const std::string& modelDir, const std::string& skullPath, const std::vector<std::string>& sets,
                      double skullWeight, const std::string& outPath, const std::string& reportPath) {
  morphage::OutputSet::checkWritable(outPath);
  if (!reportPath.empty()) morphage::OutputSet::checkWritable(reportPath);
  std::map<std::string, morphage::FaceFromSkullTarget> targets;
  for (const std::string& item : sets) {
    const std::size_t e = item.find('=');
    if (e == std::string::npos || e == 0 || e + 1 == item.size())
      throw morphage_cli::OptionError("--set: expected NAME=VALUE or NAME=+DELTA, got '" + item + "'");
    const std::string name = item.substr(0, e), v = item.substr(e + 1);
    morphage::FaceFromSkullTarget t;
    t.relative = v[0] == '+' || v[0] == '-';
    t.value = parseNumbers(v, ',', "--set " + name, "a number, or +D / -D for a change")[0];
    if (!targets.emplace(name, t).second) throw morphage_cli::OptionError("--set: " + name + " given twice");
  }
  const morphage::AgingModel model = morphage::AgingModel::load(modelDir);
  const morphage::TriangleMesh<double> skull = morphage::readOBJ<double>(skullPath);
  const morphage::FaceFromSkullResult r = morphage::faceFromSkull(model, skull, targets, skullWeight);
  morphage::OutputSet out;
  out.addBytes(outPath, morphage::encodeOBJ(r.face));
  Json rep;
  rep["model"] = modelDir;
  rep["skull"] = skullPath;
  if (model.synthetic) rep["note"] = "SYNTHETIC model: " + model.note;
  rep["skull_residual"] = r.skullResidual;
  for (const auto& kv : r.before) rep["attributes"][kv.first]["from_skull"] = kv.second;
  for (const auto& kv : r.attributes) rep["attributes"][kv.first]["fitted"] = kv.second;
  for (const auto& kv : r.targets) rep["attributes"][kv.first]["target"] = kv.second;
  if (!reportPath.empty()) out.addBytes(reportPath, jsonText(rep));
  out.commit();
  std::fprintf(stderr, "face-from-skull: %s -> %s%s\n", skullPath.c_str(), outPath.c_str(), model.synthetic ? " (SYNTHETIC model)" : "");
  for (const auto& kv : r.attributes)
    std::fprintf(stderr, "  %s: %.2f from the skull -> %.2f\n", kv.first.c_str(), r.before.at(kv.first), kv.second);
}
#endif

void setupAge(CLI::App& app) {
  auto a = std::make_shared<AgeArgs>();
  auto* c = app.add_subcommand("age", "Age progression of a 3D face: shape aging by attribute fitting plus rendered wrinkles (thesis 6.1, 6.4)");
  c->add_option("--model", a->model, "aging model directory (morphage aging build-model)")->required();
  c->add_option("--face", a->face, "face mesh registered onto the model template (.obj), in any frame and units");
  c->add_option("--scan", a->scan, "instead of --face: a scan (.obj, .ply, .off) in any frame and units; the template is registered "
                                   "onto it and the aging carried onto the scan itself (scan_age_<a>.obj, _texture.png, _render.png)");
  c->add_option("--scan-texture", a->scanTexture, "the scan's texture in its own UVs (default: the OBJ's map_Kd)");
  c->add_option("--landmarks", a->landmarks, "with --scan: landmark lines 'template_vertex_index x y z' in the scan's frame (as nicp)");
  c->add_option("--registration", a->registration, "with --scan: the template already registered onto the scan (.obj), instead of "
                                                   "--landmarks");
  c->add_option("--texture", a->texture, "texture in the template's UV domain (default: the OBJ's map_Kd, else the model's mean)");
  c->add_option("--age", a->age, "start age (default: estimated by the age SVR)");
  c->add_option("--to", a->to, "target ages A1,A2,...")->required();
  c->add_option("--seed", a->seed, "random seed (wrinkles, skin detail)")->capture_default_str();
  c->add_option("--sigma", a->sigma, "randomness of the wrinkle strengths (with --appearance: of the segment coefficients, "
                                     "in standard deviations)")->capture_default_str();
  c->add_option("--appearance", a->appearance, "learned wrinkle appearance directory (wrinkles appearance) in the model's "
                                               "texture layout, instead of the parametric groove");
  c->add_flag("--linear", a->linear, "attribute vectors (linear regression) instead of the SVRs");
  c->add_flag("--no-wrinkles", a->noWrinkles, "shape and colour aging only");
  c->add_flag("--clamp-ages", a->clampAges, "clamp targets outside the model's age range (with a warning) instead of failing");
  c->add_flag("--force", a->force, "age a face that does not fit the model (aligned RMS above 5% of the diagonal, or Mahalanobis distance beyond the chi-square 0.9999 quantile) with a warning instead of refusing it");
  c->add_option("--size", a->size, "texture, displacement and normal maps are SIZE x SIZE")->capture_default_str();
  c->add_option("--render-size", a->renderSize, "renders are N x N pixels")->capture_default_str();
  c->add_option("--out-dir", a->outDir, "output folder")->required();
#if MORPHAGE_HAVE_HDF5
  c->callback([a] { runAge(*a); });
#else
  c->callback([] { throw morphage::InvalidArgument("age: this morphage was built without HDF5 (statismo models)"); });
#endif

  auto* fs = app.add_subcommand("face-from-skull", "Face from a skull with attribute targets (thesis 4.2.3, 6.2)");
  auto fsModel = std::make_shared<std::string>(), fsSkull = std::make_shared<std::string>(), fsOut = std::make_shared<std::string>(),
       fsReport = std::make_shared<std::string>();
  auto fsSet = std::make_shared<std::vector<std::string>>();
  auto fsWeight = std::make_shared<double>(1.0);
  fs->add_option("--model", *fsModel, "aging model directory with skull parts (morphage aging build-model)")->required();
  fs->add_option("--skull", *fsSkull, "skull mesh registered onto the model's skull template (.obj)")->required();
  fs->add_option("--set", *fsSet, "attribute target NAME=VALUE or a change NAME=+D / NAME=-D (others are held)");
  fs->add_option("--skull-weight", *fsWeight, "lambda_s of the skull term (eq. 4.27)")->capture_default_str();
  fs->add_option("--out", *fsOut, "face mesh (.obj)")->required();
  fs->add_option("--report", *fsReport, "JSON with the attributes from the skull, their targets and the fitted values");
#if MORPHAGE_HAVE_HDF5
  fs->callback([=] { runFaceFromSkull(*fsModel, *fsSkull, *fsSet, *fsWeight, *fsOut, *fsReport); });
#else
  fs->callback([] { throw morphage::InvalidArgument("face-from-skull: this morphage was built without HDF5 (statismo models)"); });
#endif

  auto* g = app.add_subcommand("aging", "Aging model directories");
  g->require_subcommand(1);
  auto* b = g->add_subcommand("build-model", "Train an aging model directory from a population folder (aging/aging_model_builder.hpp)");
  auto pop = std::make_shared<std::string>(), out = std::make_shared<std::string>();
  auto colorRes = std::make_shared<int>(128);
  b->add_option("--population", *pop, "population folder with population.json")->required();
  b->add_option("--out-dir", *out, "model directory to write")->required();
  b->add_option("--color-resolution", *colorRes, "side of the colour model's texture")->capture_default_str();
#if MORPHAGE_HAVE_HDF5
  b->callback([=] {
    if (std::filesystem::exists(*out) && !std::filesystem::is_directory(*out)) throw morphage::IOError(*out, "exists and is not a directory");
    ProgressBar bar("aging build-model");
    morphage::AgingModelBuildOptions o;
    o.colorResolution = *colorRes;
    o.progress = bar.callback();
    const auto r = morphage::buildAgingModel(*pop, *out, o);
    bar.finish();
    std::fprintf(stderr, "aging build-model: %zu faces of %zu vertices%s, shape %ld components, colour %ld, skull %ld, %zu wrinkle curves -> %s\n",
                 r.faces, r.vertices, r.synthetic ? " (SYNTHETIC)" : "", r.shapeComponents, r.colorComponents, r.skullComponents, r.curves,
                 out->c_str());
    for (const auto& kv : r.cvCorrelation) std::fprintf(stderr, "  %s SVR: cross-validated r^2 %.3f\n", kv.first.c_str(), kv.second);
  });
#else
  b->callback([] { throw morphage::InvalidArgument("aging build-model: this morphage was built without HDF5 (statismo models)"); });
#endif
}

}  // namespace

MORPHAGE_CLI_COMMAND(setupAge);

}  // namespace morphage_cli
