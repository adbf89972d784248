/// \file wrinkle_appearance.hpp
/// Drawing wrinkle curves into displacement and shading maps (thesis 5.5-5.7, 6.4), with a
/// PARAMETRIC cross-section instead of the thesis's learned shape/shading PCA (5.5.3, planned):
/// a wrinkle of strength s at age a is a groove along its Bezier curve,
///
///   D_c(p) = -depth s f(a) taper(t) exp(-d^2 / (2 (width k_c)^2)) / k_c      (c = r, g, b)
///   G(p)   =        s f(a) taper(t) exp(-d^2 / (2 width^2))                   (shading, 0..1)
///
/// with d the distance of texel p to the curve, t the arc-length fraction of its nearest curve
/// point, taper a smoothstep over the first and last quarter, and f(a) the age intensity
/// clamp((a - onsetAge) / (referenceAge - onsetAge), 0, maxIntensity) ("the wrinkle depth
/// increases with the age", 6.4). The three displacement maps differ in width (k_r > k_g > k_b):
/// red light scatters further under the skin, so the red channel sees a wider, shallower groove
/// (the per-channel displacement maps of 5.7.1). Where grooves meet, the deeper one wins.
/// Fine skin structure (a zero-mean detail image, e.g. quilted from a skin patch) is added with
/// amplitude detailDepth (detailYoung + (1 - detailYoung) f(a)).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/image/image.hpp"
#include "morphage/io/json.hpp"
#include "morphage/wrinkle/bezier_band.hpp"

namespace morphage {

/// Maps of drawn wrinkles on an S x S texture (row 0 = v = 1).
struct WrinkleLayers {
  Image<float> displacement;  ///< 3 channels (r, g, b), model units along the normal, <= 0 in grooves
  Image<float> groove;        ///< 1 channel, 0..1: how much of a groove covers the texel (shading)
};

/// Parameters of the parametric wrinkle cross-section and of the fine structure.
struct WrinkleAppearance {
  double depth = 0.05;            ///< groove depth (model units) at intensity 1 and strength 1
  double widthFraction = 0.0045;  ///< groove sigma as a fraction of the texture width
  double channelWidth[3] = {1.25, 1.0, 0.9};  ///< k_r, k_g, k_b
  double onsetAge = 25, referenceAge = 70, maxIntensity = 1.4;
  double darkening = 0.12;        ///< fraction of the albedo a full groove takes away
  double detailDepth = 0.004;     ///< fine-structure amplitude (model units) at intensity 1
  double detailYoung = 0.35;      ///< fraction of it present at intensity 0
  /// Groove width growth per year after onsetAge (0: constant width); width * (1 + this (a - onset)).
  double widthPerYear = 0;
  /// Relative amplitude of a smooth depth variation along each curve (0: none): depth times
  /// 1 + this * sin(4 pi t + 2.4 i) at arc-length fraction t of curve i.
  double alongVariation = 0;

  double intensity(double age) const {
    return std::clamp((age - onsetAge) / (referenceAge - onsetAge), 0.0, maxIntensity);
  }

  void validate() const {
    const auto pos = [](double v, const char* name) {
      if (!(std::isfinite(v) && v > 0)) throw InvalidArgument(std::string("WrinkleAppearance: ") + name + " must be > 0, got " + std::to_string(v));
    };
    pos(depth, "depth");
    pos(widthFraction, "width_fraction");
    for (double k : channelWidth) pos(k, "channel_width");
    pos(maxIntensity, "max_intensity");
    if (!(referenceAge > onsetAge)) throw InvalidArgument("WrinkleAppearance: reference_age must be > onset_age");
    if (!(darkening >= 0 && darkening < 1)) throw InvalidArgument("WrinkleAppearance: darkening must be in [0, 1)");
    if (!(detailDepth >= 0 && detailYoung >= 0 && detailYoung <= 1))
      throw InvalidArgument("WrinkleAppearance: detail_depth must be >= 0 and detail_young in [0, 1]");
    if (!(widthPerYear >= 0 && widthPerYear < 1 && alongVariation >= 0 && alongVariation < 1))
      throw InvalidArgument("WrinkleAppearance: width_per_year and along_variation must be in [0, 1)");
  }

  static WrinkleAppearance fromJson(const JsonValue& j) {
    WrinkleAppearance a;
    a.depth = j.getDouble("depth", a.depth);
    a.widthFraction = j.getDouble("width_fraction", a.widthFraction);
    if (const JsonValue* k = j.find("channel_width")) {
      const std::vector<double> v = k->asDoubles(3);
      for (int c = 0; c < 3; ++c) a.channelWidth[c] = v[std::size_t(c)];
    }
    a.onsetAge = j.getDouble("onset_age", a.onsetAge);
    a.referenceAge = j.getDouble("reference_age", a.referenceAge);
    a.maxIntensity = j.getDouble("max_intensity", a.maxIntensity);
    a.darkening = j.getDouble("darkening", a.darkening);
    a.detailDepth = j.getDouble("detail_depth", a.detailDepth);
    a.detailYoung = j.getDouble("detail_young", a.detailYoung);
    a.widthPerYear = j.getDouble("width_per_year", a.widthPerYear);
    a.alongVariation = j.getDouble("along_variation", a.alongVariation);
    a.validate();
    return a;
  }

  JsonValue toJson() const {
    JsonValue j = JsonValue::object();
    j.set("depth", depth);
    j.set("width_fraction", widthFraction);
    JsonValue k = JsonValue::array();
    for (double v : channelWidth) k.push_back(v);
    j.set("channel_width", k);
    j.set("onset_age", onsetAge);
    j.set("reference_age", referenceAge);
    j.set("max_intensity", maxIntensity);
    j.set("darkening", darkening);
    j.set("detail_depth", detailDepth);
    j.set("detail_young", detailYoung);
    if (widthPerYear > 0) j.set("width_per_year", widthPerYear);
    if (alongVariation > 0) j.set("along_variation", alongVariation);
    return j;
  }

  /// Draws `curves` (texture pixels of an S x S map) with per-wrinkle `strengths` at `age`.
  WrinkleLayers draw(const std::vector<BezierBand<double>>& curves, const std::vector<double>& strengths, double age,
                     int S) const {
    validate();
    if (S < 1) throw InvalidArgument("WrinkleAppearance::draw: map size must be >= 1");
    if (strengths.size() != curves.size())
      throw InvalidArgument("WrinkleAppearance::draw: " + std::to_string(strengths.size()) + " strengths for " +
                            std::to_string(curves.size()) + " curves");
    WrinkleLayers out;
    out.displacement = Image<float>(std::size_t(S), std::size_t(S), 3);
    out.groove = Image<float>(std::size_t(S), std::size_t(S), 1);
    const double f = intensity(age);
    const double w = widthFraction * S * (1 + widthPerYear * std::max(0.0, age - onsetAge));
    const double kMax = std::max({channelWidth[0], channelWidth[1], channelWidth[2]});
    const double reach = 3.0 * w * kMax + 1.0;
    // Each curve into its own window (parallel), then composited by min / max (order-free).
    struct Window {
      int x0 = 0, y0 = 0, w = 0, h = 0;
      std::vector<float> d[3], g;
    };
    std::vector<Window> win(curves.size());
    parallel_for<std::size_t>(0, curves.size(), [&](std::size_t i) {
      const BezierBand<double>& c = curves[i];
      const double amp = strengths[i] * f;
      const double L = c.length();
      if (!(amp > 0) || !(L > 0)) return;
      const int n = std::max(8, int(std::ceil(L)));
      std::vector<Eigen::Vector2d> p;
      std::vector<double> s;
      for (double t : c.resampleParameters(n)) p.push_back(c.point(t));
      s.assign(p.size(), 0.0);
      for (std::size_t k = 1; k < p.size(); ++k) s[k] = s[k - 1] + (p[k] - p[k - 1]).norm();
      const double total = std::max(s.back(), 1e-12);
      Eigen::Vector2d lo = p[0], hi = p[0];
      for (const auto& q : p) {
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
      }
      Window& W = win[i];
      W.x0 = std::max(0, int(std::floor(lo.x() - reach)));
      W.y0 = std::max(0, int(std::floor(lo.y() - reach)));
      const int x1 = std::min(S - 1, int(std::ceil(hi.x() + reach))), y1 = std::min(S - 1, int(std::ceil(hi.y() + reach)));
      if (x1 < W.x0 || y1 < W.y0) return;
      W.w = x1 - W.x0 + 1;
      W.h = y1 - W.y0 + 1;
      const std::size_t N = std::size_t(W.w) * std::size_t(W.h);
      std::vector<double> dist2(N, reach * reach), frac(N, 0.0);
      // Nearest curve point per texel: every segment updates the texels within reach of it.
      for (std::size_t k = 0; k + 1 < p.size(); ++k) {
        const Eigen::Vector2d a = p[k], b = p[k + 1], ab = b - a;
        const double len2 = std::max(ab.squaredNorm(), 1e-18);
        const int sx0 = std::max(W.x0, int(std::floor(std::min(a.x(), b.x()) - reach)));
        const int sx1 = std::min(x1, int(std::ceil(std::max(a.x(), b.x()) + reach)));
        const int sy0 = std::max(W.y0, int(std::floor(std::min(a.y(), b.y()) - reach)));
        const int sy1 = std::min(y1, int(std::ceil(std::max(a.y(), b.y()) + reach)));
        for (int y = sy0; y <= sy1; ++y)
          for (int x = sx0; x <= sx1; ++x) {
            const Eigen::Vector2d q(x + 0.5, y + 0.5);
            const double t = std::clamp((q - a).dot(ab) / len2, 0.0, 1.0);
            const double d2 = (q - a - t * ab).squaredNorm();
            const std::size_t idx = std::size_t(y - W.y0) * std::size_t(W.w) + std::size_t(x - W.x0);
            if (d2 < dist2[idx]) {
              dist2[idx] = d2;
              frac[idx] = (s[k] + t * (s[k + 1] - s[k])) / total;
            }
          }
      }
      for (int ch = 0; ch < 3; ++ch) W.d[ch].assign(N, 0.0f);
      W.g.assign(N, 0.0f);
      const auto smooth = [](double e) { e = std::clamp(e, 0.0, 1.0); return e * e * (3 - 2 * e); };
      for (std::size_t idx = 0; idx < N; ++idx) {
        if (dist2[idx] >= reach * reach) continue;
        const double taper = smooth(frac[idx] / 0.25) * smooth((1 - frac[idx]) / 0.25);
        const double along = alongVariation > 0 ? 1 + alongVariation * std::sin(4 * kPi * frac[idx] + 2.4 * double(i)) : 1.0;
        const double a0 = amp * taper * along;
        for (int ch = 0; ch < 3; ++ch) {
          const double sw = w * channelWidth[ch];
          W.d[ch][idx] = float(-depth * a0 * std::exp(-dist2[idx] / (2 * sw * sw)) / channelWidth[ch]);
        }
        W.g[idx] = float(std::min(1.0, a0 * std::exp(-dist2[idx] / (2 * w * w))));
      }
    });
    parallel_for<int>(0, S, [&](int y) {
      float* D = out.displacement.data() + std::size_t(y) * std::size_t(S) * 3;
      float* G = out.groove.data() + std::size_t(y) * std::size_t(S);
      for (const Window& W : win) {
        if (W.w == 0 || y < W.y0 || y >= W.y0 + W.h) continue;
        const std::size_t row = std::size_t(y - W.y0) * std::size_t(W.w);
        for (int x = 0; x < W.w; ++x) {
          const std::size_t X = std::size_t(W.x0 + x);
          for (int ch = 0; ch < 3; ++ch) D[3 * X + std::size_t(ch)] = std::min(D[3 * X + std::size_t(ch)], W.d[ch][row + std::size_t(x)]);
          G[X] = std::max(G[X], W.g[row + std::size_t(x)]);
        }
      }
    });
    return out;
  }

  /// Adds fine structure: `detail` is 1 channel, S x S, zero mean, values about in [-1, 1].
  void addDetail(Image<float>& displacement, const Image<float>& detail, double age) const {
    if (detail.empty()) return;
    if (detail.width() != displacement.width() || detail.height() != displacement.height() || detail.channels() != 1 ||
        displacement.channels() != 3)
      throw InvalidArgument("WrinkleAppearance::addDetail: detail must be 1 channel of the displacement map's size");
    const float amp = float(detailDepth * (detailYoung + (1 - detailYoung) * std::min(1.0, intensity(age))));
    const std::size_t n = detail.width() * detail.height();
    float* D = displacement.data();
    const float* E = detail.data();
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) D[3 * i + std::size_t(c)] += amp * E[i];
  }
};

}  // namespace morphage
