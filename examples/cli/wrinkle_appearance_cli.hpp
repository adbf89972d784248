// `morphage wrinkles appearance|render|synth-data|detect`: train the learned segment appearance
// (thesis 5.5.4-5.5.5) from a population folder, draw curves with it into shading and
// displacement maps, write a synthetic population, and detect wrinkles in a texture (5.8). The
// model directory is wrinkle/io/segment_appearance_io.hpp's; the population folder holds, per
// face of the curves JSON, `<id>_displacement.npy` (S x S x C float) and `<id>_texture.png` (the
// face's `id`, or its zero-based index where it has none), S x S = the curves' texture_size.
#pragma once

#include <morphage/core/atomic_file.hpp>
#include <morphage/image/detail_transfer.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/json.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/io/png_encoder.hpp>
#include <morphage/render/texture_sampler.hpp>
#include <morphage/synth/synthetic_wrinkle_population.hpp>
#include <morphage/wrinkle/io/labeled_curves_json.hpp>
#include <morphage/wrinkle/io/segment_appearance_io.hpp>
#include <morphage/wrinkle/io/wrinkle_model_io.hpp>
#include <morphage/wrinkle/segment_appearance_model.hpp>
#include <morphage/wrinkle/wrinkle_detector.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common.hpp"
#include "float_image_file.hpp"
#include "learned_appearance.hpp"
#include "progress_bar.hpp"

namespace morphage_cli {
namespace wrinkle_appearance {

struct AppearanceArgs {
  std::string curves, dataDir, outDir;
  int segment = 64, segmentWidth = 64, overlap = 16, components = 20, mapLevels = 3;
  double bandWidth = 0, shadingSigma = 0;
  std::uint64_t seed = 0;
};

inline std::string faceId(const morphage::LabeledFace& f, std::size_t i) { return f.id.empty() ? std::to_string(i) : f.id; }

/// modes.png: per model (rows: shape, shading) the mean segment and the first two modes at +-1
/// sigma (thesis Figure 5.16), each tile twice the segment size; shape as grey (the middle
/// channel, dark = deep), shading as its ratio image.
inline std::string modesPicture(const morphage::SegmentAppearanceModel& m) {
  const std::size_t L = m.segmenter().segmentLength(), Wd = m.segmenter().segmentWidth(), z = 2, gap = 4;
  const std::size_t cols = 5, tw = L * z, th = Wd * z;
  morphage::Image<std::uint8_t> pic(cols * (tw + gap) + gap, 2 * (th + gap) + gap, 3, 255);
  for (int row = 0; row < 2; ++row) {
    const auto& part = row == 0 ? m.shape() : m.shading();
    const Eigen::Index K = part.pca.numComponents();
    std::vector<Eigen::VectorXf> tiles;
    for (int t = 0; t < int(cols); ++t) {
      Eigen::VectorXf a = Eigen::VectorXf::Zero(K);
      const int mode = (t + 1) / 2;  // 0: mean; 1, 1, 2, 2
      if (t > 0 && mode - 1 < K) a(mode - 1) = (t % 2 == 1) ? 1.f : -1.f;
      tiles.push_back(part.pca.instance(a));
    }
    const std::size_t C = part.channels, g = C > 1 ? 1 : 0;
    float lo = 1e30f, hi = -1e30f;
    for (const auto& v : tiles)
      for (std::size_t i = g; i < std::size_t(v.size()); i += C) lo = std::min(lo, v(Eigen::Index(i))), hi = std::max(hi, v(Eigen::Index(i)));
    for (std::size_t t = 0; t < cols; ++t)
      for (std::size_t y = 0; y < th; ++y)
        for (std::size_t x = 0; x < tw; ++x) {
          const std::size_t idx = ((y / z) * L + x / z) * C;
          const std::size_t px = gap + t * (tw + gap) + x, py = gap + std::size_t(row) * (th + gap) + y;
          for (std::size_t c = 0; c < 3; ++c) {
            double v;
            if (row == 0) v = hi > lo ? (tiles[t](Eigen::Index(idx + g)) - lo) / (hi - lo) : 0.5;
            else v = morphage::linearToSrgb(std::clamp(0.6f * tiles[t](Eigen::Index(idx + std::min(c, C - 1))), 0.f, 1.f));
            pic(px, py, c) = std::uint8_t(std::lround(255 * std::clamp(v, 0.0, 1.0)));
          }
        }
  }
  return morphage::encodePNG(morphage::ImageView<const std::uint8_t>(pic.view()));
}

inline void appearance(const AppearanceArgs& a) {
  const morphage::JsonValue curvesJson = morphage::readJsonFile(a.curves);
  const morphage::LabeledCurveSet set = morphage::labeledCurvesFromJson(curvesJson);
  if (set.numWrinkles() == 0) throw morphage::InvalidArgument(a.curves + ": no wrinkle curves to train on");
  if (!std::filesystem::is_directory(a.dataDir)) throw morphage::IOError(a.dataDir, "not a directory (--data-dir)");
  if (a.segment < 2 || a.segment > 4096 || a.segmentWidth < 1 || a.segmentWidth > 4096 || a.overlap < 0 || a.overlap >= a.segment)
    throw morphage_cli::OptionError("--segment must be 2..4096, --segment-width 1..4096 and --overlap 0..segment-1");
  if (a.components < 1 || a.components > 1000) throw morphage_cli::OptionError("--components must be in 1..1000");
  if (a.mapLevels < 1 || a.mapLevels > 10) throw morphage_cli::OptionError("--map-levels must be in 1..10");
  if (!(a.bandWidth >= 0) || !(a.shadingSigma >= 0) || !std::isfinite(a.bandWidth) || !std::isfinite(a.shadingSigma))
    throw morphage_cli::OptionError("--band-width and --shading-sigma must be finite numbers >= 0");
  if (std::filesystem::exists(a.outDir) && !std::filesystem::is_directory(a.outDir))
    throw morphage::IOError(a.outDir, "exists and is not a directory");
  const double band = bandWidthFor(a.bandWidth, set.width), sigma = a.shadingSigma > 0 ? a.shadingSigma : band;
  // Every input is checked (present, readable, the right size) before any training.
  const std::size_t S0 = std::size_t(set.width), S1 = std::size_t(set.height);
  for (std::size_t i = 0; i < set.faces.size(); ++i) {
    const std::string id = faceId(set.faces[i], i), d = a.dataDir + "/" + id + "_displacement.npy",
                      t = a.dataDir + "/" + id + "_texture.png";
    const morphage::NpyHeader h = morphage::readNpyHeader(d);
    if (h.shape.size() != 3 || h.shape[0] != S1 || h.shape[1] != S0)
    {
      std::string shape;
      for (auto v : h.shape) shape += (shape.empty() ? "" : " x ") + std::to_string(v);
      throw morphage::InvalidArgument(d + ": expected " + std::to_string(S1) + " x " + std::to_string(S0) +
                                      " x C (the curves' texture_size), got shape " + shape);
    }
    const morphage::ImageInfo info = morphage::readImageInfo(t);
    if (std::size_t(info.width) != S0 || std::size_t(info.height) != S1)
      throw morphage::InvalidArgument(t + ": " + std::to_string(info.width) + " x " + std::to_string(info.height) + ", expected " +
                                      std::to_string(S0) + " x " + std::to_string(S1));
  }
  requireMemory(double(set.faces.size()) * double(S0) * double(S1) * 4.0 * 8.0, "wrinkles appearance");
  ProgressBar bar("wrinkles appearance");
  std::vector<morphage::Image<float>> disp(set.faces.size()), shade(set.faces.size());
  std::vector<morphage::WrinkleAppearanceExample> ex;
  for (std::size_t i = 0; i < set.faces.size(); ++i) {
    const std::string id = faceId(set.faces[i], i);
    disp[i] = readFloatImageFile(a.dataDir + "/" + id + "_displacement.npy").image;
    const std::string t = a.dataDir + "/" + id + "_texture.png";
    morphage::Image<float> tex = readFloatImageFile(t).image;
    for (float& v : tex.pixels()) v = morphage::srgbToLinear(v);  // the ratio of radiances, not of sRGB codes
    for (std::size_t k = 0; k < disp[i].size(); ++k)
      if (!std::isfinite(disp[i].data()[k]))
        throw morphage::InvalidArgument(a.dataDir + "/" + id + "_displacement.npy: non-finite value at element " + std::to_string(k));
    shade[i] = morphage::shadingRatio(tex, sigma);
    morphage::WrinkleAppearanceExample e;
    e.displacement = morphage::ImageView<const float>(disp[i].view());
    e.shading = morphage::ImageView<const float>(shade[i].view());
    e.age = set.faces[i].age;
    for (const auto& w : set.faces[i].wrinkles) e.curves.push_back(w.curve(band));
    ex.push_back(std::move(e));
  }
  morphage::SegmentAppearanceOptions o;
  o.segmentLength = std::size_t(a.segment);
  o.segmentWidth = std::size_t(a.segmentWidth);
  o.overlap = std::size_t(a.overlap);
  o.components = a.components;
  o.mapLevels = a.mapLevels;
  o.seed = a.seed;
  o.progress = bar.callback();
  const auto model = morphage::SegmentAppearanceModel::train(ex, o);
  bar.finish();
  morphage::JsonValue extra = morphage::JsonValue::object();
  extra.set("band_width", band);
  extra.set("shading_sigma", sigma);
  extra.set("faces", double(set.faces.size()));
  extra.set("curves", double(set.numWrinkles()));
  extra.set("skipped_segments", double(model.skippedSegments()));
  // synthetic data stays labelled synthetic (the curves file of `wrinkles synth-curves` says so)
  const morphage::JsonValue* syn = curvesJson.find("synthetic");
  extra.set("synthetic", syn && syn->isBool() && syn->asBool());
  extra.set("trained_on", a.curves);
  morphage::saveSegmentAppearanceModel(a.outDir, model, extra, {{"modes.png", modesPicture(model)}});
  std::fprintf(stderr,
               "wrinkles appearance: %zu faces, %zu curves, %zu segments (%zu skipped: the band leaves the maps) -> %s\n"
               "  shape: %ld components, intensity %.4f + %.5f age; shading: %ld components, intensity %.4f + %.5f age\n",
               set.faces.size(), set.numWrinkles(), model.trainingSegments(), model.skippedSegments(), a.outDir.c_str(),
               long(model.shape().pca.numComponents()),
               model.shape().intercept, model.shape().slope, long(model.shading().pca.numComponents()), model.shading().intercept,
               model.shading().slope);
}

struct RenderArgs {
  std::string model, curves, outDir, face;
  double age = 0, sigma = 0.01;
  int size = 0, grid = 0;
  std::uint64_t seed = 0;
};

/// An n x n grid of equal straight horizontal wrinkles over a T x T texture (thesis Figure 5.19:
/// the same curve looks different where the coefficient maps differ).
inline morphage::LabeledCurveSet gridCurves(int n, int T) {
  morphage::LabeledCurveSet set;
  set.width = set.height = T;
  morphage::LabeledFace f;
  f.id = "grid";
  const double spacing = double(T) / (n + 1), half = 0.35 * spacing;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      morphage::LabeledWrinkle w;
      const double y = (r + 1) * spacing, x = (c + 1) * spacing;
      w.controlPoints = {{x - half, y}, {x - half / 3, y}, {x + half / 3, y}, {x + half, y}};
      f.wrinkles.push_back(w);
    }
  set.faces.push_back(f);
  return set;
}

inline void render(const RenderArgs& a) {
  if (!std::isfinite(a.age) || a.age < 0 || a.age > 150) throw morphage_cli::OptionError("--age must be in 0..150");
  if (!(a.sigma >= 0) || a.sigma > 10) throw morphage_cli::OptionError("--sigma must be in 0..10 (standard deviations)");
  if (a.size < 16 || a.size > 16384) throw morphage_cli::OptionError("--size must be in 16..16384, got " + std::to_string(a.size));
  if (a.grid < 0 || a.grid > 32) throw morphage_cli::OptionError("--grid must be in 1..32, got " + std::to_string(a.grid));
  if ((a.grid > 0) == !a.curves.empty()) throw morphage_cli::OptionError("give either --curves or --grid N");
  // From the size alone, before anything is read: the float displacement and shading maps, two
  // 8-bit pictures and the encoded files.
  requireMemory(double(a.size) * double(a.size) * 64.0, "wrinkles render --size " + std::to_string(a.size));
  const LearnedAppearance learned = loadLearnedAppearance(a.model);
  const morphage::SegmentAppearanceModel& model = learned.model;
  if (model.textureWidth() != model.textureHeight())
    throw morphage::InvalidArgument(a.model + ": the model was trained on " + std::to_string(model.textureWidth()) + "x" +
                                    std::to_string(model.textureHeight()) + " textures; --size S draws square ones");
  const std::string source = a.grid > 0 ? std::string("--grid") : a.curves;
  const morphage::LabeledCurveSet set = a.grid > 0 ? gridCurves(a.grid, int(model.textureWidth())) : morphage::readLabeledCurves(a.curves);
  if (set.faces.empty()) throw morphage::InvalidArgument(a.curves + ": no faces");
  std::size_t fi = 0;
  if (!a.face.empty()) {
    fi = set.faces.size();
    for (std::size_t i = 0; i < set.faces.size(); ++i)
      if (faceId(set.faces[i], i) == a.face) fi = i;
    if (fi == set.faces.size()) throw morphage::InvalidArgument(a.curves + ": no face with id '" + a.face + "'");
  }
  if (set.faces[fi].wrinkles.empty()) throw morphage::InvalidArgument(a.curves + ": face " + faceId(set.faces[fi], fi) + " has no curves");
  if (set.width != set.height)
    throw morphage::InvalidArgument(a.curves + ": texture_size " + std::to_string(set.width) + "x" + std::to_string(set.height) +
                                    " is not square; --size S draws an S x S texture");
  // curves and band width in output pixels: resampled from the curves' and the model's texture size
  const double toOut = double(a.size) / double(set.width);
  const double band = learned.bandWidth * double(a.size) / double(model.textureWidth());
  std::vector<morphage::BezierBand<double>> curves;
  for (const auto& w : set.faces[fi].wrinkles) {
    morphage::BezierBand<double>::Points cp(w.controlPoints.begin(), w.controlPoints.end());
    for (auto& p : cp) p *= toOut;
    curves.emplace_back(cp, band);
  }
  for (std::size_t k = 0; k < curves.size(); ++k)
    for (const auto& p : curves[k].controlPoints())
      if (p.x() < -band || p.y() < -band || p.x() > a.size + band || p.y() > a.size + band)
        throw morphage::InvalidArgument(source + ": curve " + std::to_string(k) + " leaves the " + std::to_string(set.width) + "x" +
                                        std::to_string(set.height) + " texture");
  if (std::filesystem::exists(a.outDir) && !std::filesystem::is_directory(a.outDir))
    throw morphage::IOError(a.outDir, "exists and is not a directory");
  const auto maps = model.synthesize(curves, a.age, a.sigma, a.seed, std::size_t(a.size), std::size_t(a.size));
  const std::size_t S = std::size_t(a.size);
  // picture: a grey skin under a light from the upper left, relief from the green displacement
  morphage::Image<std::uint8_t> pic(S, S, 3), shadePng(S, S, 3);
  float scale = 1e-12f;
  for (float v : maps.displacement.pixels()) scale = std::max(scale, std::abs(v));
  for (std::size_t y = 0; y < S; ++y)
    for (std::size_t x = 0; x < S; ++x) {
      const std::size_t xl = x ? x - 1 : x, xr = x + 1 < S ? x + 1 : x, yu = y ? y - 1 : y, yd = y + 1 < S ? y + 1 : y;
      const std::size_t g = maps.displacement.channels() > 1 ? 1 : 0;
      const double dx = (maps.displacement(xr, y, g) - maps.displacement(xl, y, g)) / scale * 2.0;
      const double dy = (maps.displacement(x, yd, g) - maps.displacement(x, yu, g)) / scale * 2.0;
      const double lam = std::clamp((-0.5 * dx - 0.5 * dy + 1.0) / std::sqrt(dx * dx + dy * dy + 1.0) / 1.2247, 0.0, 1.0);
      for (std::size_t c = 0; c < 3; ++c) {
        const float r = maps.shading(x, y, std::min(c, maps.shading.channels() - 1));
        shadePng(x, y, c) = std::uint8_t(std::lround(255.0 * std::clamp(double(r), 0.0, 1.0)));
        const double lin = 0.55 * std::clamp(double(r), 0.0, 1.5) * (0.35 + 0.65 * lam);
        pic(x, y, c) = std::uint8_t(std::lround(255.0 * morphage::linearToSrgb(float(std::clamp(lin, 0.0, 1.0)))));
      }
    }
  morphage::OutputSet files;
  files.addBytes(a.outDir + "/shading.npy", morphage::encodeNpy(maps.shading.data(), {S, S, maps.shading.channels()}));
  files.addBytes(a.outDir + "/displacement.npy", morphage::encodeNpy(maps.displacement.data(), {S, S, maps.displacement.channels()}));
  files.addBytes(a.outDir + "/shading.png", morphage::encodePNG(morphage::ImageView<const std::uint8_t>(shadePng.view())));
  files.addBytes(a.outDir + "/picture.png", morphage::encodePNG(morphage::ImageView<const std::uint8_t>(pic.view())));
  std::filesystem::create_directories(a.outDir);
  files.commit();
  float dmin = 0, smin = 1;
  for (float v : maps.displacement.pixels()) dmin = std::min(dmin, v);
  for (float v : maps.shading.pixels()) smin = std::min(smin, v);
  std::fprintf(stderr, "wrinkles render: %zu curves at age %.1f -> %s (deepest %.4g, darkest ratio %.3f)\n", curves.size(), a.age,
               a.outDir.c_str(), double(dmin), double(smin));
}

struct SynthDataArgs {
  int faces = 0, size = 512;
  std::uint64_t seed = 0;
  double minAge = 20, maxAge = 85;
  std::string outDir, skin;
};

inline void synthData(const SynthDataArgs& a) {
  if (a.faces < 1 || a.faces > 100000) throw morphage_cli::OptionError("--faces must be in 1..100000, got " + std::to_string(a.faces));
  if (a.size < 16 || a.size > 8192) throw morphage_cli::OptionError("--size must be in 16..8192, got " + std::to_string(a.size));
  // One face at a time: float displacement and texture, the 8-bit picture and the encoded files.
  requireMemory(double(a.size) * double(a.size) * 56.0, "wrinkles synth-data --size " + std::to_string(a.size));
  if (std::filesystem::exists(a.outDir) && !std::filesystem::is_directory(a.outDir))
    throw morphage::IOError(a.outDir, "exists and is not a directory");
  morphage::SyntheticWrinklePopulation::Options o;
  o.size = a.size;
  o.minAge = a.minAge;
  o.maxAge = a.maxAge;
  const morphage::SyntheticWrinklePopulation gen(o);
  morphage::Image<float> patch;
  if (!a.skin.empty()) {
    patch = readFloatImageFile(a.skin).image;
    if (patch.channels() != 3) throw morphage::InvalidArgument(a.skin + ": the skin patch must be RGB");
    for (float& v : patch.pixels()) v = morphage::srgbToLinear(v);
  }
  const morphage::LabeledCurveSet set = gen.curves(a.faces, a.seed);
  ProgressBar bar("wrinkles synth-data");
  const auto progress = bar.callback();
  morphage::JsonValue extra = morphage::JsonValue::object();
  extra.set("synthetic", true);
  extra.set("generator", "morphage SyntheticWrinklePopulation (synth/synthetic_wrinkle_population.hpp): not measured data");
  extra.set("seed", double(a.seed));
  extra.set("valley", o.appearance.toJson());
  extra.set("depth_model", "depth = valley.depth * strength * (age - valley.onset_age) / (valley.reference_age - valley.onset_age)");
  extra.set("skin", a.skin.empty() ? std::string("procedural") : a.skin);
  morphage::writeDirectoryFiles(a.outDir, [&](const std::string& d) {
    const std::size_t S = std::size_t(a.size);
    for (std::size_t i = 0; i < set.faces.size(); ++i) {
      if (progress) morphage::reportProgress(progress, "faces", i, set.faces.size());
      const auto f = gen.face(set.faces[i], i, a.seed, patch);
      morphage::writeNpy(d + "/" + set.faces[i].id + "_displacement.npy", f.displacement.data(), {S, S, 3});
      morphage::Image<std::uint8_t> png(S, S, 3);
      for (std::size_t k = 0; k < png.size(); ++k)
        png.data()[k] = std::uint8_t(std::lround(255.0f * morphage::linearToSrgb(std::clamp(f.texture.data()[k], 0.f, 1.f))));
      morphage::writePNG(d + "/" + set.faces[i].id + "_texture.png", morphage::ImageView<const std::uint8_t>(png.view()));
    }
    morphage::writeLabeledCurves(d + "/curves.json", set, extra);
  });
  bar.finish();
  std::fprintf(stderr, "wrinkles synth-data: %zu SYNTHETIC faces, %zu curves, %dx%d -> %s\n", set.faces.size(), set.numWrinkles(),
               a.size, a.size, a.outDir.c_str());
}

struct DetectArgs {
  std::string image, model, out, overlay;
  double threshold = 0.2, sigma = 1.5, age = 0;
  int scales = 4;
  bool noPrior = false;
};

inline void detect(const DetectArgs& a) {
  if (lowerExtension(a.out) != ".json") throw morphage_cli::OptionError("--out must be a .json file, got " + a.out);
  morphage::OutputSet::checkWritable(a.out);
  if (!a.overlay.empty()) {
    if (lowerExtension(a.overlay) != ".png") throw morphage_cli::OptionError("--overlay must be a .png file, got " + a.overlay);
    morphage::OutputSet::checkWritable(a.overlay);
  }
  if (!(a.age >= 0 && a.age <= 150)) throw morphage_cli::OptionError("--age must be in 0..150");
  if (a.model.empty() && !a.noPrior) throw morphage_cli::OptionError("--model is required unless --no-prior is given");
  morphage::WrinkleDetectorOptions o;
  o.threshold = a.threshold;
  o.sigma = a.sigma;
  o.scales = a.scales;
  const morphage::WrinkleDetector det(o);  // checks the options before any reading
  // From the header, before decoding: the image, its luminance, and per scale the response, angle
  // and suppression buffers (measured: about 40 bytes a pixel at 4 scales).
  const FloatImageFileSize in = floatImageFileSize(a.image);
  requireMemory(in.readBytes + in.samples / 3.0 * (24.0 + 6.0 * double(a.scales)), "wrinkles detect " + a.image);
  const morphage::Image<float> rgb = readFloatImageFile(a.image).image;
  // linear luminance (Rec. 709) of the sRGB texture
  morphage::Image<float> lum(rgb.width(), rgb.height(), 1);
  for (std::size_t k = 0; k < lum.size(); ++k) {
    const float* p = rgb.data() + k * rgb.channels();
    lum.data()[k] = rgb.channels() >= 3 ? 0.2126f * morphage::srgbToLinear(p[0]) + 0.7152f * morphage::srgbToLinear(p[1]) +
                                              0.0722f * morphage::srgbToLinear(p[2])
                                        : morphage::srgbToLinear(p[0]);
  }
  // without a model (only with --no-prior) the curves lie in the image's own pixels
  const morphage::WrinkleModel model = a.model.empty() ? morphage::WrinkleModel{} : morphage::loadWrinkleModel(a.model);
  const morphage::ParzenMap3D<float>& prior = model.occurrence;
  if (!a.model.empty() && (std::size_t(prior.width()) != lum.width() || std::size_t(prior.height()) != lum.height()))
    throw morphage::InvalidArgument(a.image + " is " + std::to_string(lum.width()) + "x" + std::to_string(lum.height()) + ", the model " +
                                    a.model + " is " + std::to_string(prior.width()) + "x" + std::to_string(prior.height()));
  const auto R = det.response(morphage::ImageView<const float>(lum.view()), a.noPrior ? nullptr : &prior);
  const auto found = det.detect(R);
  morphage::LabeledCurveSet set;
  set.width = int(lum.width());
  set.height = int(lum.height());
  morphage::LabeledFace face;
  face.age = a.age;
  for (std::size_t i = 0; i < found.size(); ++i) {
    morphage::LabeledWrinkle w;
    w.id = "d" + std::to_string(i);
    const auto& cp = found[i].curve.controlPoints();
    w.controlPoints.assign(cp.begin(), cp.end());
    w.probability = std::min(1.0, found[i].strength);
    // the region of the model's labelled point nearest the curve's middle
    const Eigen::Vector2d mid = found[i].curve.bandPoint(0.5, 0.5);
    const int mx = std::clamp(int(mid.x()), 0, set.width - 1), my = std::clamp(int(mid.y()), 0, set.height - 1);
    const auto& maps = model.maps;
    if (!maps.region.empty()) {
      const std::uint8_t r = maps.region[std::size_t(mx) * std::size_t(set.height) + std::size_t(my)];
      if (r < maps.regionNames.size()) w.region = maps.regionNames[r];
    }
    face.wrinkles.push_back(std::move(w));
  }
  set.faces.push_back(std::move(face));
  morphage::JsonValue extra = morphage::JsonValue::object();
  extra.set("detected_from", a.image);
  extra.set("prior", !a.noPrior);
  extra.set("threshold", a.threshold);
  extra.set("sigma", a.sigma);
  morphage::JsonValue scales = morphage::JsonValue::array();
  for (double sc : det.scales()) scales.push_back(sc);
  extra.set("scales", scales);
  extra.set("response_maximum", double(R.maximum));
  morphage::JsonValue noise = morphage::JsonValue::array();
  for (double n : R.noise) noise.push_back(n);
  extra.set("noise_per_scale", noise);
  extra.set("ridge_threshold", double(det.ridgeThreshold(R)));
  morphage::OutputSet files;
  files.addBytes(a.out, morphage::toJson(morphage::labeledCurvesToJson(set, extra), 1));
  if (!a.overlay.empty()) {
    // grey texture, the thresholded response in blue, the detected curves in green
    const std::size_t W = lum.width(), H = lum.height();
    morphage::Image<std::uint8_t> pic(W, H, 3);
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x) {
        const float g = morphage::linearToSrgb(std::clamp(lum(x, y), 0.f, 1.f));
        const float r = R.maximum > 0 ? R.value(x, y) / R.maximum : 0.f;
        const float b = r >= float(a.threshold) ? std::min(1.f, 0.4f + r) : 0.f;
        pic(x, y, 0) = std::uint8_t(std::lround(255 * g * (1 - 0.6f * b)));
        pic(x, y, 1) = std::uint8_t(std::lround(255 * g * (1 - 0.6f * b)));
        pic(x, y, 2) = std::uint8_t(std::lround(255 * std::max(g, b)));
      }
    for (const auto& w : found)
      for (const auto& p : w.curve.resample(std::max(2, int(2 * w.curve.length())))) {
        const int x = int(p.x()), y = int(p.y());
        if (x < 0 || y < 0 || x >= int(W) || y >= int(H)) continue;
        pic(std::size_t(x), std::size_t(y), 0) = 40;
        pic(std::size_t(x), std::size_t(y), 1) = 230;
        pic(std::size_t(x), std::size_t(y), 2) = 60;
      }
    files.addBytes(a.overlay, morphage::encodePNG(morphage::ImageView<const std::uint8_t>(pic.view())));
  }
  files.commit();
  std::fprintf(stderr, "wrinkles detect: %zu wrinkles in %s (%s the occurrence prior) -> %s\n", found.size(), a.image.c_str(),
               a.noPrior ? "without" : "with", a.out.c_str());
}

inline void setup(CLI::App* w) {
  auto* ap = w->add_subcommand("appearance", "Learned shape and shading PCA of wrinkle segments with coefficient maps (thesis 5.5.4-5.5.5)");
  auto a = std::make_shared<AppearanceArgs>();
  ap->add_option("--curves", a->curves, "labeled curves JSON of the population (ages, curves)")->required();
  ap->add_option("--data-dir", a->dataDir, "folder with <id>_displacement.npy and <id>_texture.png per face")->required();
  ap->add_option("--segment", a->segment, "segment length in band pixels")->capture_default_str();
  ap->add_option("--segment-width", a->segmentWidth, "segment width (rows across the band)")->capture_default_str();
  ap->add_option("--overlap", a->overlap, "overlap of neighbouring segments in band pixels")->capture_default_str();
  ap->add_option("--components", a->components, "PCA components per model")->capture_default_str();
  ap->add_option("--band-width", a->bandWidth, "wrinkle band width in texture pixels (default: texture width / 32)");
  ap->add_option("--shading-sigma", a->shadingSigma, "Gaussian of the shading ratio I / blur(I), texture pixels (default: band width)");
  ap->add_option("--map-levels", a->mapLevels, "B-spline levels of the coefficient maps")->capture_default_str();
  ap->add_option("--seed", a->seed, "seed of the randomized PCA (large populations)")->capture_default_str();
  ap->add_option("--out-dir", a->outDir, "model directory")->required();
  ap->callback([a] { appearance(*a); });

  auto* r = w->add_subcommand("render", "Draw wrinkle curves at an age into shading and displacement maps with a learned appearance model");
  auto ra = std::make_shared<RenderArgs>();
  r->add_option("--model", ra->model, "model directory from `wrinkles appearance`")->required();
  r->add_option("--curves", ra->curves, "curves JSON (its first face, or --face)");
  r->add_option("--grid", ra->grid, "instead of --curves: an N x N grid of equal straight wrinkles (Figure 5.19)");
  r->add_option("--face", ra->face, "id (or index) of the face whose curves are drawn");
  r->add_option("--age", ra->age, "age in years")->required();
  r->add_option("--sigma", ra->sigma, "randomness of the segment coefficients, in standard deviations (eq. 5.15)")->capture_default_str();
  r->add_option("--size", ra->size, "output texture size S x S (the curves and the model are resampled to it)")->required();
  r->add_option("--seed", ra->seed, "random seed")->required();
  r->add_option("--out-dir", ra->outDir, "output folder: shading.npy, shading.png, displacement.npy, picture.png")->required();
  r->callback([ra] { render(*ra); });

  auto* sd = w->add_subcommand("synth-data", "SYNTHETIC population for `wrinkles appearance`: curves.json, <id>_displacement.npy, <id>_texture.png");
  auto da = std::make_shared<SynthDataArgs>();
  sd->add_option("--faces", da->faces, "number of faces")->required();
  sd->add_option("--size", da->size, "texture size S (S x S)")->capture_default_str();
  sd->add_option("--seed", da->seed, "random seed")->required();
  sd->add_option("--min-age", da->minAge, "youngest age")->capture_default_str();
  sd->add_option("--max-age", da->maxAge, "oldest age")->capture_default_str();
  sd->add_option("--skin", da->skin, "RGB skin patch (.png/.jpg, >= 64 x 64) quilted into every face's base (default: procedural)");
  sd->add_option("--out-dir", da->outDir, "population folder (written as a unit)")->required();
  sd->callback([da] { synthData(*da); });

  auto* dt = w->add_subcommand("detect", "Detect wrinkle curves in a texture: steerable filters times the occurrence prior (thesis 5.8)");
  auto ta = std::make_shared<DetectArgs>();
  dt->add_option("--image", ta->image, "texture (.png/.jpg, sRGB; or .npy) in the model's texture space")->required();
  dt->add_option("--model", ta->model, "wrinkle model directory from `wrinkles train` (its occurrence map is the prior; optional with --no-prior)");
  dt->add_option("--out", ta->out, "detected curves (labeled-curves JSON, one face)")->required();
  dt->add_option("--threshold", ta->threshold, "ridge threshold, relative to the strongest response")->capture_default_str();
  dt->add_option("--sigma", ta->sigma, "smallest scale of the Gaussian derivative filters, pixels")->capture_default_str();
  dt->add_option("--scales", ta->scales, "filter scales sigma x sqrt(2)^i, i < N: grooves of about 0.7 sigma to 0.7 sigma sqrt(2)^(N-1)")
      ->capture_default_str();
  dt->add_option("--age", ta->age, "age written into the curves file")->capture_default_str();
  dt->add_flag("--no-prior", ta->noPrior, "the filter response alone (no occurrence prior)");
  dt->add_option("--overlay", ta->overlay, "PNG: the texture, the response above the threshold in blue, the curves in green");
  dt->callback([ta] { detect(*ta); });
}

}  // namespace wrinkle_appearance
}  // namespace morphage_cli
