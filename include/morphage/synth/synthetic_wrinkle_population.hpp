/// \file synthetic_wrinkle_population.hpp
/// A documented generator of a SYNTHETIC wrinkle population in texture space (a data generator,
/// not measured data), to train and test the learned wrinkle appearance (thesis 5.5) where no
/// labelled scans ship. Per face:
///  - an age and a curve set from `SyntheticCurveGenerator` (the regions and distributions the
///    occurrence model is trained on), face ids "face0000", "face0001", ...;
///  - a displacement map: every wrinkle a Gaussian valley drawn by `WrinkleAppearance`, whose
///    depth grows linearly with age, depth * strength * (a - onsetAge) / (referenceAge - onsetAge),
///    with a per-person and a per-wrinkle strength (normal, 10 % each), whose width grows with age
///    (`widthPerYear`) and whose depth varies smoothly along the curve (`alongVariation`), red
///    widest and shallowest (per-channel widths);
///  - a texture: a skin-like base (a skin patch quilted to the texture size when one is given,
///    else smooth procedural noise around a skin colour) darkened in the grooves by `darkening`.
/// Everything is reproducible from the seed, face by face.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/random.hpp"
#include "morphage/image/gaussian_blur.hpp"
#include "morphage/image/image.hpp"
#include "morphage/image/image_quilting.hpp"
#include "morphage/synth/synthetic_curves.hpp"
#include "morphage/wrinkle/labeled_curves.hpp"
#include "morphage/wrinkle/wrinkle_appearance.hpp"

namespace morphage {

/// The valley profile of the generator: linear in age from 20 (no wrinkle) on, 0.05 deep at 70,
/// 0.5 % wider per year, 25 % along-curve variation, darkening half the albedo at full depth.
inline WrinkleAppearance syntheticValleyAppearance() {
  WrinkleAppearance a;
  a.depth = 0.05;
  a.onsetAge = 20;
  a.referenceAge = 70;
  a.maxIntensity = 10;  // linear over every age the generator draws
  a.widthPerYear = 0.005;
  a.alongVariation = 0.25;
  a.darkening = 0.5;
  return a;
}

/// Options of SyntheticWrinklePopulation.
struct SyntheticWrinklePopulationOptions {
  int size = 512;                 ///< textures are size x size
  double minAge = 20, maxAge = 85;
  WrinkleAppearance appearance = syntheticValleyAppearance();
  double personSd = 0.1, wrinkleSd = 0.1;  ///< relative spread of the strengths
  Eigen::Vector3f skin{0.56f, 0.38f, 0.30f};  ///< linear base colour of the procedural skin
  double skinNoise = 0.06;        ///< relative amplitude of its noise
};

/// Generates the synthetic population; see the file comment.
class SyntheticWrinklePopulation {
public:
  using Options = SyntheticWrinklePopulationOptions;

  explicit SyntheticWrinklePopulation(const Options& opt = {}) : opt_(opt) {
    if (opt_.size < 16 || opt_.size > 16384)
      throw InvalidArgument("SyntheticWrinklePopulation: size must be in 16..16384, got " + std::to_string(opt_.size));
    if (!(opt_.minAge >= 0 && opt_.maxAge <= 150 && opt_.minAge <= opt_.maxAge))
      throw InvalidArgument("SyntheticWrinklePopulation: ages must satisfy 0 <= min <= max <= 150");
    if (!(opt_.personSd >= 0 && opt_.personSd < 1 && opt_.wrinkleSd >= 0 && opt_.wrinkleSd < 1 && opt_.skinNoise >= 0 &&
          opt_.skinNoise < 1))
      throw InvalidArgument("SyntheticWrinklePopulation: spreads and skin noise must be in [0, 1)");
    opt_.appearance.validate();
  }

  const Options& options() const noexcept { return opt_; }

  /// Ages and curves of `faces` faces (the population's curves file), ids "face0000", ...
  LabeledCurveSet curves(int faces, std::uint64_t seed) const {
    if (faces < 1 || faces > 1000000) throw InvalidArgument("SyntheticWrinklePopulation: faces must be in 1..1000000");
    SyntheticCurveGenerator::Options co;
    co.width = co.height = opt_.size;
    LabeledCurveSet set = SyntheticCurveGenerator(co).population(faces, opt_.minAge, opt_.maxAge, Random::deriveSeed(seed, 0));
    for (std::size_t i = 0; i < set.faces.size(); ++i) {
      char id[32];
      std::snprintf(id, sizeof id, "face%04zu", i);
      set.faces[i].id = id;
    }
    return set;
  }

  /// A face's maps.
  struct Face {
    Image<float> displacement;  ///< size x size x 3, <= 0 in the valleys
    Image<float> texture;       ///< size x size x 3, linear
    std::vector<double> strengths;  ///< per wrinkle (person x wrinkle factor)
  };

  /// The maps of face `index` of `curves(…, seed)`. `skinPatch` (linear RGB, at least 64 x 64):
  /// quilted into the base; empty: procedural skin.
  Face face(const LabeledFace& f, std::size_t index, std::uint64_t seed, const Image<float>& skinPatch = {}) const {
    const int S = opt_.size;
    Random rng(Random::deriveSeed(seed, index + 1));
    Face out;
    const double person = std::max(0.2, 1 + opt_.personSd * rng.normal());
    std::vector<BezierBand<double>> bands;
    for (const auto& w : f.wrinkles) {
      bands.push_back(w.curve());
      out.strengths.push_back(person * std::max(0.2, 1 + opt_.wrinkleSd * rng.normal()));
    }
    const WrinkleLayers layers = opt_.appearance.draw(bands, out.strengths, f.age, S);
    out.displacement = layers.displacement;
    out.texture = base(rng, skinPatch);
    const float dark = float(opt_.appearance.darkening);
    for (std::size_t k = 0; k < std::size_t(S) * std::size_t(S); ++k)
      for (std::size_t c = 0; c < 3; ++c)
        out.texture.data()[3 * k + c] *= 1.0f - dark * layers.groove.data()[k] * (c == 0 ? 0.85f : 1.0f);
    return out;
  }

private:
  Image<float> base(Random& rng, const Image<float>& patch) const {
    const std::size_t S = std::size_t(opt_.size);
    if (!patch.empty()) {
      if (patch.channels() != 3 || patch.width() < 64 || patch.height() < 64)
        throw InvalidArgument("SyntheticWrinklePopulation: the skin patch must be RGB and at least 64 x 64, got " +
                              std::to_string(patch.width()) + " x " + std::to_string(patch.height()) + " x " +
                              std::to_string(patch.channels()));
      ImageQuiltingOptions q;
      q.patchSize = 32;
      q.overlap = 8;
      q.searchLevels = 2;
      q.seed = rng.bits();
      return imageQuilting(patch, S, S, q);
    }
    // two octaves of blurred white noise, normalised to unit spread
    Image<float> n(S, S, 1, 0.f);
    for (const double sigma : {double(S) / 64.0, double(S) / 16.0}) {
      Image<float> w(S, S, 1);
      for (float& v : w.pixels()) v = float(rng.normal());
      const Image<float> b = gaussianBlur(w, sigma);
      double sq = 0;
      for (float v : b.pixels()) sq += double(v) * v;
      const float inv = float(1.0 / std::sqrt(std::max(sq / double(b.size()), 1e-30)));
      for (std::size_t k = 0; k < n.size(); ++k) n.data()[k] += 0.7f * b.data()[k] * inv;
    }
    Image<float> t(S, S, 3);
    for (std::size_t k = 0; k < S * S; ++k)
      for (std::size_t c = 0; c < 3; ++c)
        t.data()[3 * k + c] = std::clamp(opt_.skin[Eigen::Index(c)] * float(1 + opt_.skinNoise * n.data()[k]), 0.f, 1.f);
    return t;
  }

  Options opt_;
};

}  // namespace morphage
