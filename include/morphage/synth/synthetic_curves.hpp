/// \file synthetic_curves.hpp
/// SYNTHETIC labeled wrinkle curves. The thesis trains on 2,691 curves hand-labeled on ~520
/// real scans (5.2.2); no such data set is available, so this generator draws curves per
/// anatomical region (thesis Figure 5.2) on the texture layout of the MediaPipe canonical face
/// mesh (tests/data/canonical_face.obj), with age-dependent counts and lengths. It exists to
/// exercise and demonstrate the wrinkle models; nothing it produces is a measurement.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/random.hpp"
#include "morphage/wrinkle/bezier_band.hpp"
#include "morphage/wrinkle/labeled_curves.hpp"

namespace morphage {

/// Generator of synthetic labeled wrinkle curves on a W x H texture.
///
/// Layout: positions are fractions of the texture (u to the right, v down, image rows) placed
/// from landmark UVs of the MediaPipe canonical mesh (v flipped from the OBJ's v-up): forehead
/// centre (0.50, 0.19), glabella (0.50, 0.27), nose bridge (0.50, 0.35), outer eye corners
/// (0.28 / 0.72, 0.376), face sides by the ears (0.02 / 0.98, 0.40-0.48), nose wings
/// (0.40 / 0.60, 0.55), mouth corners (0.38 / 0.62, 0.695), lower lip (0.50, 0.74), chin
/// (0.50, 0.95). The layout is left-right symmetric about u = 0.5, as the occurrence model
/// assumes.
///
/// Each region has "slots" (template curves: start, direction, length, bend) a fixed distance
/// apart, per side for the bilateral regions; a face of age a gets
/// n ~ max(0, round(N(m(a), (0.15 m(a) + 1)^2))) wrinkles with m(a) = countScale a^2,
/// distributed over the regions by their shares, each in a free slot with jitter. Lengths grow
/// linearly with age: template * (0.7 + 0.0075 (a - 20)) * (1 +- 15%). Curves are traced as
/// slightly wavy polylines and fitted with 1-3 C1 cubic segments.
class SyntheticCurveGenerator {
public:
  /// Options; the defaults give about 520 faces and ~2,700 curves for ages 20-85 (as in the thesis).
  struct Options {
    int width = 512, height = 512;
    double countScale = 0.0025;  ///< m(a) = countScale * a^2 wrinkles per face
  };

  /// One region's slot: template curve in texture fractions.
  struct Slot {
    double u, v;         ///< centre
    double angle;        ///< tangent angle in radians (v down)
    double length;       ///< template length, fraction of the texture width
    double bend;         ///< sagitta as a fraction of the length (+: bends towards the normal)
  };
  struct Region {
    std::string code;
    double share;              ///< fraction of a face's wrinkles
    bool bilateral;            ///< slots are given for the right side (u < 0.5) and mirrored
    std::vector<Slot> slots;
  };

  SyntheticCurveGenerator() : SyntheticCurveGenerator(Options{}) {}
  explicit SyntheticCurveGenerator(const Options& opt) : opt_(opt) {
    if (opt.width < 16 || opt.height < 16)
      throw InvalidArgument("SyntheticCurveGenerator: texture must be at least 16x16, got " +
                            std::to_string(opt.width) + "x" + std::to_string(opt.height));
    if (!(opt.countScale >= 0)) throw InvalidArgument("SyntheticCurveGenerator: countScale must be >= 0");
    buildRegions();
  }

  const Options& options() const noexcept { return opt_; }
  const std::vector<Region>& regions() const noexcept { return regions_; }

  /// Expected wrinkle count m(a) at age a (before capacity limits).
  double expectedCount(double age) const { return opt_.countScale * age * age; }

  /// One face of the given age.
  LabeledFace face(double age, Random& rng) const {
    if (!std::isfinite(age) || age < 0) throw InvalidArgument("SyntheticCurveGenerator::face: bad age");
    LabeledFace f;
    f.age = age;
    const double m = expectedCount(age);
    const int n = int(std::max(0.0, std::round(rng.normal(m, 0.15 * m + 1.0))));
    // Free slots per region (side-expanded).
    std::vector<std::vector<std::pair<int, int>>> freeSlots(regions_.size());  // (slot, side)
    for (std::size_t r = 0; r < regions_.size(); ++r)
      for (int s = 0; s < int(regions_[r].slots.size()); ++s)
        for (int side = 0; side < (regions_[r].bilateral ? 2 : 1); ++side) freeSlots[r].push_back({s, side});
    for (int k = 0; k < n; ++k) {
      // Region by share among those with a free slot.
      double total = 0;
      for (std::size_t r = 0; r < regions_.size(); ++r)
        if (!freeSlots[r].empty()) total += regions_[r].share;
      if (total <= 0) break;
      double x = rng.uniform() * total;
      std::size_t r = 0;
      for (; r < regions_.size(); ++r) {
        if (freeSlots[r].empty()) continue;
        if (x < regions_[r].share) break;
        x -= regions_[r].share;
      }
      if (r == regions_.size()) r = regions_.size() - 1;
      while (freeSlots[r].empty()) r = (r + 1) % regions_.size();
      const std::size_t pick = std::size_t(rng.uniformInt(freeSlots[r].size()));
      const auto [slot, side] = freeSlots[r][pick];
      freeSlots[r].erase(freeSlots[r].begin() + std::ptrdiff_t(pick));
      f.wrinkles.push_back(makeWrinkle(regions_[r], regions_[r].slots[std::size_t(slot)], side == 1, age, rng));
    }
    return f;
  }

  /// `faces` faces with ages uniform in [minAge, maxAge], reproducible from `seed`.
  LabeledCurveSet population(int faces, double minAge, double maxAge, std::uint64_t seed) const {
    if (faces < 0) throw InvalidArgument("SyntheticCurveGenerator::population: faces must be >= 0");
    if (!(maxAge >= minAge) || minAge < 0) throw InvalidArgument("SyntheticCurveGenerator::population: bad age range");
    Random rng(seed);
    LabeledCurveSet set;
    set.width = opt_.width;
    set.height = opt_.height;
    for (int i = 0; i < faces; ++i) {
      const double age = std::round(rng.uniform(minAge, maxAge));
      set.faces.push_back(face(age, rng));
    }
    return set;
  }

private:
  LabeledWrinkle makeWrinkle(const Region& reg, const Slot& s, bool mirror, double age, Random& rng) const {
    const double W = opt_.width, H = opt_.height;
    const double pi = kPi;
    // Jitter: position +-0.004 of the texture, angle +-4 degrees, length +-15%.
    double cu = s.u + 0.004 * (2 * rng.uniform() - 1), cv = s.v + 0.004 * (2 * rng.uniform() - 1);
    double ang = s.angle + (4.0 * pi / 180) * (2 * rng.uniform() - 1);
    const double growth = std::max(0.4, 0.7 + 0.0075 * (age - 20));
    const double len = s.length * W * growth * (1 + 0.15 * (2 * rng.uniform() - 1));
    const double bend = s.bend * len * (1 + 0.3 * (2 * rng.uniform() - 1));
    if (mirror) {
      cu = 1 - cu;
      ang = pi - ang;
    }
    const Eigen::Vector2d c(cu * W, cv * H), d(std::cos(ang), std::sin(ang));
    Eigen::Vector2d nrm(-d.y(), d.x());
    if (mirror) nrm = -nrm;  // reflect the bend with the curve
    // Polyline: a parabolic arc with a gentle wave.
    const int m = 24;
    const double wavePhase = 2 * pi * rng.uniform(), waveAmp = 0.01 * len;
    BezierBand<double>::Points poly;
    for (int i = 0; i <= m; ++i) {
      const double x = double(i) / m - 0.5;  // -0.5..0.5
      const double off = bend * (1 - 4 * x * x) + waveAmp * std::sin(2 * pi * 1.5 * x + wavePhase);
      Eigen::Vector2d p = c + x * len * d + off * nrm;
      p.x() = std::clamp(p.x(), 0.0, W);
      p.y() = std::clamp(p.y(), 0.0, H);
      poly.push_back(p);
    }
    const int segs = len > 0.12 * W ? 3 : (len > 0.05 * W ? 2 : 1);
    const BezierBand<double> curve = BezierBand<double>::fitPolyline(poly, segs);
    LabeledWrinkle w;
    w.region = reg.code;
    for (const auto& p : curve.controlPoints())
      w.controlPoints.push_back(Eigen::Vector2d(std::clamp(p.x(), 0.0, W), std::clamp(p.y(), 0.0, H)));
    return w;
  }

  void buildRegions() {
    const double pi = kPi, deg = pi / 180;
    regions_.clear();
    // HF forehead lines: central, horizontal, arched (bend < 0 bends towards -normal = up).
    Region hf{"HF", 0.26, false, {}};
    for (int k = 0; k < 6; ++k) hf.slots.push_back({0.5, 0.135 + 0.024 * k, 0.0, 0.26 - 0.01 * k, -0.04});
    regions_.push_back(hf);
    Region gf{"GF", 0.08, true, {}};
    gf.slots.push_back({0.478, 0.292, 95 * deg, 0.045, 0.03});
    gf.slots.push_back({0.455, 0.288, 100 * deg, 0.040, 0.03});
    regions_.push_back(gf);
    Region nt{"NT", 0.04, false, {}};
    nt.slots.push_back({0.5, 0.332, 0.0, 0.05, 0.05});
    nt.slots.push_back({0.5, 0.356, 0.0, 0.045, 0.05});
    regions_.push_back(nt);
    Region po{"PO", 0.18, true, {}};  // crow's feet fanning out from the outer eye corner
    po.slots.push_back({0.225, 0.340, -25 * deg, 0.055, 0.05});
    po.slots.push_back({0.220, 0.366, -8 * deg, 0.060, 0.04});
    po.slots.push_back({0.222, 0.392, 8 * deg, 0.060, 0.04});
    po.slots.push_back({0.230, 0.418, 25 * deg, 0.055, 0.05});
    regions_.push_back(po);
    Region pa{"PA", 0.06, true, {}};
    pa.slots.push_back({0.050, 0.46, 88 * deg, 0.070, 0.04});
    pa.slots.push_back({0.078, 0.47, 84 * deg, 0.065, 0.04});
    regions_.push_back(pa);
    Region cl{"CL", 0.08, true, {}};
    cl.slots.push_back({0.175, 0.560, 62 * deg, 0.065, 0.05});
    cl.slots.push_back({0.205, 0.585, 62 * deg, 0.060, 0.05});
    cl.slots.push_back({0.235, 0.610, 62 * deg, 0.055, 0.05});
    regions_.push_back(cl);
    Region nl{"NL", 0.09, true, {}};  // nasolabial fold from the nose wing past the mouth corner
    nl.slots.push_back({0.372, 0.630, 108 * deg, 0.130, -0.06});
    regions_.push_back(nl);
    Region ul{"UL", 0.04, true, {}};
    ul.slots.push_back({0.468, 0.632, 97 * deg, 0.026, 0.0});
    ul.slots.push_back({0.438, 0.638, 104 * deg, 0.026, 0.0});
    regions_.push_back(ul);
    Region ll{"LL", 0.03, true, {}};
    ll.slots.push_back({0.472, 0.760, 93 * deg, 0.024, 0.0});
    ll.slots.push_back({0.445, 0.755, 80 * deg, 0.024, 0.0});
    regions_.push_back(ll);
    Region cm{"CM", 0.04, true, {}};
    cm.slots.push_back({0.365, 0.718, 118 * deg, 0.035, 0.03});
    regions_.push_back(cm);
    Region ml{"ML", 0.06, true, {}};
    ml.slots.push_back({0.352, 0.790, 98 * deg, 0.090, 0.04});
    regions_.push_back(ml);
    Region lm{"LM", 0.04, false, {}};
    lm.slots.push_back({0.5, 0.800, 0.0, 0.11, 0.12});
    regions_.push_back(lm);
  }

  Options opt_;
  std::vector<Region> regions_;
};

}  // namespace morphage
