/// \file segment_appearance_model.hpp
/// The learned wrinkle appearance of thesis 5.5.4-5.5.5: shape and shading PCA models of wrinkle
/// segments, coefficient maps over the face with an age-dependent intensity, and the synthesis of
/// novel wrinkles from them.
///
/// Training (`train`), for each example face (a displacement map, a shading-ratio map - see
/// `shadingRatio` in image/detail_transfer.hpp -, its age and its wrinkle curves):
///  1. every curve's band is warped into the straight band (`WrinkleSegmenter::bandWarp`) and cut
///     into overlapping segments; segments the face's maps do not fully cover are skipped;
///  2. two PCA models, shape (displacement) and shading (ratio), from all segments, each added
///     mirrored four ways (Table 5.1);
///  3. per segment its coefficients alpha (standardised: the Mahalanobis coordinates) and its
///     midpoint p (eq. 5.12, the mean of its curve points); beta are the coefficients of flat
///     skin (a constant segment: displacement 0, ratio 1), and alpha~ = alpha - beta;
///  4. a vector-valued B-spline map M(p) of alpha~ over the texture (BSplineScatteredApprox);
///  5. per segment the intensity lambda = <alpha~, M(p)> / |M(p)|^2 (eq. 5.13), and a linear
///     regression f(a) = intercept + slope a of the intensities on the ages.
/// Synthesis (`synthesize`): for every segment of a curve, alpha = f(a) M(p) + beta (eq. 5.14),
/// drawn as N(alpha, sigma) per coefficient (eq. 5.15, seeded), instanced by the PCA model,
/// concatenated with cross-fades and faded ends (WrinkleSegmenter), and unwarped into texture
/// space: displacements add up where wrinkles cross, shading ratios multiply.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/core/random.hpp"
#include "morphage/image/image.hpp"
#include "morphage/model/pca_model.hpp"
#include "morphage/model/randomized_pca.hpp"
#include "morphage/wrinkle/band_warp.hpp"
#include "morphage/wrinkle/bezier_band.hpp"
#include "morphage/wrinkle/bspline_scattered_approx.hpp"
#include "morphage/wrinkle/wrinkle_segments.hpp"

namespace morphage {

/// One example face for training: texture-space maps of the same size, the person's age, and
/// the labelled wrinkle curves (texture pixels, with their band widths).
struct WrinkleAppearanceExample {
  ImageView<const float> displacement;  ///< W x H x C (C >= 1), 0 = flat skin
  ImageView<const float> shading;       ///< W x H x C' (C' >= 1), shading ratio, 1 = flat skin
  double age = 0;
  std::vector<BezierBand<double>> curves;
};

/// Options of SegmentAppearanceModel::train.
struct SegmentAppearanceOptions {
  std::size_t segmentLength = 64, segmentWidth = 64, overlap = 16;  ///< thesis Table 5.1
  int components = 20;          ///< PCA components per model (at most; fewer with fewer samples)
  int powerIterations = 4;      ///< randomized PCA, used above `exactLimit` data values
  double exactLimit = 4e7;      ///< samples x dimension up to which the PCA is exact
  int mapLevels = 4;            ///< B-spline levels of the coefficient maps (2 x 2 spans at level 0)
  std::uint64_t seed = 0;       ///< randomized PCA
  ProgressCallback progress;    ///< stages "segments", "shape PCA", "shading PCA", "maps"
};

/// Learned shape and shading of wrinkle segments over the face; see the file comment.
class SegmentAppearanceModel {
public:
  /// One of the two models (shape or shading) with its flat-skin coefficients, coefficient map
  /// and intensity regression.
  struct Part {
    PCAModel<float> pca;                 ///< segment vectors: segmentLength x segmentWidth x C, row-major
    std::size_t channels = 0;
    float flat = 0;                      ///< flat-skin value (0 displacement, 1 ratio)
    Eigen::VectorXd beta;                ///< coefficients of flat skin
    BSplineScatteredApprox<2, Eigen::Dynamic, double> map;  ///< M(p): alpha~ over the texture
    double intercept = 0, slope = 0;     ///< f(a) = intercept + slope a
    std::vector<double> ages, intensities;  ///< per training segment (for plots and checks)
  };

  /// Both parts, for building a model from saved files (wrinkle/io/segment_appearance_io.hpp).
  struct Parts {
    Part shape, shading;
  };
  /// A model from its parts (as saved): checks that the PCA dimensions, flat-skin coefficients
  /// and maps agree with the segment size and each other.
  static SegmentAppearanceModel fromParts(const WrinkleSegmenter& segmenter, std::size_t textureWidth, std::size_t textureHeight,
                                          Parts parts) {
    if (textureWidth == 0 || textureHeight == 0) throw InvalidArgument("SegmentAppearanceModel::fromParts: empty texture size");
    for (const Part* p : {&parts.shape, &parts.shading}) {
      const Eigen::Index D = Eigen::Index(segmenter.segmentLength() * segmenter.segmentWidth() * p->channels);
      if (p->channels == 0 || p->pca.dimension() != D || p->beta.size() != p->pca.numComponents() ||
          p->map.channels() != int(p->pca.numComponents()) || p->map.lattice().empty())
        throw InvalidArgument("SegmentAppearanceModel::fromParts: a part's PCA (dimension " + std::to_string(p->pca.dimension()) +
                              ", " + std::to_string(p->pca.numComponents()) + " components), flat-skin coefficients (" +
                              std::to_string(p->beta.size()) + ") or map (" + std::to_string(p->map.channels()) +
                              " channels) do not match a " + std::to_string(segmenter.segmentLength()) + " x " +
                              std::to_string(segmenter.segmentWidth()) + " x " + std::to_string(p->channels) + " segment");
    }
    SegmentAppearanceModel m;
    m.seg_ = segmenter;
    m.texW_ = textureWidth;
    m.texH_ = textureHeight;
    m.shape_ = std::move(parts.shape);
    m.shading_ = std::move(parts.shading);
    return m;
  }

  const Part& shape() const noexcept { return shape_; }
  const Part& shading() const noexcept { return shading_; }
  const WrinkleSegmenter& segmenter() const noexcept { return seg_; }
  std::size_t textureWidth() const noexcept { return texW_; }
  std::size_t textureHeight() const noexcept { return texH_; }
  std::size_t trainingSegments() const noexcept { return shape_.ages.size(); }  ///< 0 for a loaded model
  /// Segments train skipped because the maps did not cover them (curves near or off the border).
  std::size_t skippedSegments() const noexcept { return skipped_; }

  /// Trains both models from example faces (see the file comment). Throws InvalidArgument for
  /// maps of different sizes or channel counts, curves leaving every map, no usable segment or
  /// fewer than 2 distinct ages, NumericalError when a fit fails.
  static SegmentAppearanceModel train(const std::vector<WrinkleAppearanceExample>& faces, const SegmentAppearanceOptions& opt = {}) {
    if (faces.empty()) throw InvalidArgument("SegmentAppearanceModel::train: no example faces");
    SegmentAppearanceModel m;
    m.seg_ = WrinkleSegmenter(opt.segmentLength, opt.segmentWidth, opt.overlap);
    if (opt.components < 1) throw InvalidArgument("SegmentAppearanceModel::train: components must be >= 1");
    const auto& f0 = faces.front();
    m.texW_ = f0.displacement.width();
    m.texH_ = f0.displacement.height();
    m.shape_.channels = f0.displacement.channels();
    m.shading_.channels = f0.shading.channels();
    m.shape_.flat = 0.f;
    m.shading_.flat = 1.f;
    for (std::size_t i = 0; i < faces.size(); ++i) {
      const auto& f = faces[i];
      const std::string who = "SegmentAppearanceModel::train: face " + std::to_string(i);
      if (f.displacement.width() != m.texW_ || f.displacement.height() != m.texH_ || f.shading.width() != m.texW_ ||
          f.shading.height() != m.texH_)
        throw InvalidArgument(who + ": its maps are not all " + std::to_string(m.texW_) + " x " + std::to_string(m.texH_));
      if (f.displacement.channels() != m.shape_.channels || f.shading.channels() != m.shading_.channels)
        throw InvalidArgument(who + ": channel counts differ from face 0's");
      if (!std::isfinite(f.age)) throw InvalidArgument(who + ": the age is not finite");
      if (m.texW_ == 0 || m.texH_ == 0) throw InvalidArgument(who + ": empty maps");
    }
    // 1. segments
    const std::size_t S = m.seg_.segmentLength(), Wd = m.seg_.segmentWidth();
    const std::size_t dimD = S * Wd * m.shape_.channels, dimS = S * Wd * m.shading_.channels;
    std::vector<std::vector<float>> segD, segS;  // unmirrored segments
    std::vector<Eigen::Vector2d> mids;
    std::vector<double> ages;
    std::size_t skipped = 0;
    for (std::size_t i = 0; i < faces.size(); ++i) {
      reportProgress(opt.progress, "segments", i, faces.size());
      for (const auto& curve : faces[i].curves) {
        const BandWarp warp = m.seg_.bandWarp(curve);
        const auto bd = warp.toBand(faces[i].displacement), bs = warp.toBand(faces[i].shading);
        const auto cd = m.seg_.cut(ImageView<const float>(bd.values.view())), cs = m.seg_.cut(ImageView<const float>(bs.values.view()));
        for (std::size_t k = 0; k < cd.size(); ++k) {
          bool covered = true;
          for (std::size_t y = 0; y < Wd && covered; ++y)
            for (std::size_t x = 0; x < S && covered; ++x)
              covered = bd.mask(k * m.seg_.stride() + x, y) && bs.mask(k * m.seg_.stride() + x, y);
          if (!covered) {
            ++skipped;
            continue;
          }
          segD.emplace_back(cd[k].data(), cd[k].data() + dimD);
          segS.emplace_back(cs[k].data(), cs[k].data() + dimS);
          mids.push_back(m.segmentMidpoint(curve, warp.length(), k));
          ages.push_back(faces[i].age);
        }
      }
    }
    reportProgress(opt.progress, "segments", faces.size(), faces.size());
    if (segD.size() < 2)
      throw InvalidArgument("SegmentAppearanceModel::train: " + std::to_string(segD.size()) + " usable segments (" +
                            std::to_string(skipped) + " skipped where a curve's band leaves the maps); need at least 2");
    if (*std::max_element(ages.begin(), ages.end()) == *std::min_element(ages.begin(), ages.end()))
      throw InvalidArgument("SegmentAppearanceModel::train: all examples have the same age; the intensity regression needs two");
    m.skipped_ = skipped;
    m.trainPart(m.shape_, segD, mids, ages, opt, "shape PCA");
    m.trainPart(m.shading_, segS, mids, ages, opt, "shading PCA");
    return m;
  }

  /// The age-dependent coefficients at texture point p (pixels): f(a) M(p) + beta (eq. 5.14).
  Eigen::VectorXd coefficients(const Part& part, const Eigen::Vector2d& p, double age) const {
    const Eigen::Vector2d q = p.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(Eigen::Vector2d(double(texW_), double(texH_)));
    const Eigen::VectorXd M = part.map.evaluate(q);
    return (part.intercept + part.slope * age) * M + part.beta;
  }

  /// Synthesised wrinkle maps on a `textureWidth x textureHeight` texture.
  struct Maps {
    Image<float> displacement;  ///< additive, 0 = unchanged
    Image<float> shading;       ///< multiplicative ratio, 1 = unchanged
  };

  /// Draws `curves` at `age`: every segment's coefficients from eq. 5.14, varied by N(0, sigma)
  /// per coefficient (eq. 5.15; sigma in standard deviations of the model), from `seed`.
  Maps synthesize(const std::vector<BezierBand<double>>& curves, double age, double sigma, std::uint64_t seed) const {
    return synthesize(curves, age, sigma, seed, texW_, texH_);
  }

  /// As above on a `width x height` texture of the same aspect ratio as the model's (the curves
  /// and their band widths in its pixels): each wrinkle is synthesised in the model's resolution
  /// (segment count, band pixels and coefficient-map points from the curve scaled to the model's
  /// texture) and warped straight into the output texture, so a larger texture gets the same
  /// wrinkles, bilinearly magnified, not a resampled picture of the whole map.
  Maps synthesize(const std::vector<BezierBand<double>>& curves, double age, double sigma, std::uint64_t seed, std::size_t width,
                  std::size_t height) const {
    if (shape_.channels == 0) throw InvalidArgument("SegmentAppearanceModel::synthesize: the model is not trained");
    if (!std::isfinite(age)) throw InvalidArgument("SegmentAppearanceModel::synthesize: the age is not finite");
    if (!(sigma >= 0) || !std::isfinite(sigma))
      throw InvalidArgument("SegmentAppearanceModel::synthesize: sigma must be finite and >= 0, got " + std::to_string(sigma));
    if (width == 0 || height == 0 || width > 65536 || height > 65536)
      throw InvalidArgument("SegmentAppearanceModel::synthesize: texture size " + std::to_string(width) + " x " +
                            std::to_string(height) + " outside 1..65536");
    const double sx = double(texW_) / double(width), sy = double(texH_) / double(height);
    if (std::abs(sx / sy - 1) > 1e-3)
      throw InvalidArgument("SegmentAppearanceModel::synthesize: a " + std::to_string(width) + " x " + std::to_string(height) +
                            " texture has another aspect ratio than the model's " + std::to_string(texW_) + " x " +
                            std::to_string(texH_));
    Maps out{Image<float>(width, height, shape_.channels, 0.f), Image<float>(width, height, shading_.channels, 1.f)};
    for (std::size_t c = 0; c < curves.size(); ++c) {
      Random rng(Random::deriveSeed(seed, c));
      const BezierBand<double>& curve = curves[c];
      BezierBand<double> inModel = curve;  // the same curve in the model's texture pixels
      if (sx != 1.0) {
        BezierBand<double>::Points cp = curve.controlPoints();
        for (auto& q : cp) q = Eigen::Vector2d(q.x() * sx, q.y() * sy);
        inModel = BezierBand<double>(cp, curve.width() * sx);
      }
      const std::size_t n = seg_.segmentCount(inModel.length());
      const BandWarp warp(curve, seg_.bandLength(n), seg_.segmentWidth());
      for (const Part* part : {&shape_, &shading_}) {
        std::vector<Image<float>> segs;
        for (std::size_t k = 0; k < n; ++k) {
          Eigen::VectorXd a = coefficients(*part, segmentMidpoint(inModel, warp.length(), k), age);
          for (Eigen::Index j = 0; j < a.size(); ++j) a(j) += sigma * rng.normal();
          const Eigen::VectorXf v = part->pca.instance(a.cast<float>());
          Image<float> s(seg_.segmentLength(), seg_.segmentWidth(), part->channels);
          std::copy(v.data(), v.data() + v.size(), s.data());
          segs.push_back(std::move(s));
        }
        const Image<float> band = seg_.concatenate(segs, {part->flat});
        const auto tex = warp.toTexture(ImageView<const float>(band.view()), width, height);
        Image<float>& dst = part == &shape_ ? out.displacement : out.shading;
        for (std::size_t y = 0; y < height; ++y)
          for (std::size_t x = 0; x < width; ++x) {
            if (!tex.mask(x, y)) continue;
            for (std::size_t ch = 0; ch < part->channels; ++ch)
              dst(x, y, ch) = part == &shape_ ? dst(x, y, ch) + tex.values(x, y, ch) : dst(x, y, ch) * tex.values(x, y, ch);
          }
      }
    }
    return out;
  }

private:
  /// Mean of the curve points under segment k's columns (eq. 5.12), in texture pixels.
  Eigen::Vector2d segmentMidpoint(const BezierBand<double>& curve, std::size_t bandLength, std::size_t k) const {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    const std::size_t x0 = k * seg_.stride();
    for (std::size_t x = x0; x < x0 + seg_.segmentLength(); ++x) sum += curve.bandPoint((double(x) + 0.5) / double(bandLength), 0.5);
    return sum / double(seg_.segmentLength());
  }

  void trainPart(Part& part, const std::vector<std::vector<float>>& segs, const std::vector<Eigen::Vector2d>& mids,
                 const std::vector<double>& ages, const SegmentAppearanceOptions& opt, const char* stage) {
    const std::size_t S = seg_.segmentLength(), Wd = seg_.segmentWidth(), C = part.channels, dim = S * Wd * C;
    const Eigen::Index rows = Eigen::Index(4 * segs.size());
    // 2. the data matrix: every segment mirrored four ways
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X(rows, Eigen::Index(dim));
    for (std::size_t i = 0; i < segs.size(); ++i) {
      Image<float> img(S, Wd, C);
      std::copy(segs[i].begin(), segs[i].end(), img.data());
      const auto mir = WrinkleSegmenter::mirrored(img);
      for (std::size_t q = 0; q < 4; ++q)
        X.row(Eigen::Index(4 * i + q)) = Eigen::Map<const Eigen::RowVectorXf>(mir[q].data(), Eigen::Index(dim));
    }
    reportProgress(opt.progress, stage, 0, 1);
    const long k = std::min<long>(opt.components, long(std::min<Eigen::Index>(rows - 1, Eigen::Index(dim))));
    if (double(rows) * double(dim) <= opt.exactLimit) {
      PCABuildOptions po;
      po.maxComponents = k;
      part.pca = PCAModel<float>::build(X, po);
    } else {
      RandomizedPCAOptions ro;
      ro.components = k;
      ro.powerIterations = opt.powerIterations;
      ro.seed = opt.seed;
      part.pca = randomizedPCA<float>(X, ro);
    }
    reportProgress(opt.progress, stage, 1, 1);
    // 3. coefficients of the unmirrored segments and of flat skin
    const Eigen::Index K = part.pca.numComponents();
    const Eigen::VectorXf flatSeg = Eigen::VectorXf::Constant(Eigen::Index(dim), part.flat);
    part.beta = part.pca.coefficients(flatSeg).cast<double>();
    Eigen::MatrixXd pts(Eigen::Index(segs.size()), 2), at(Eigen::Index(segs.size()), K);
    for (std::size_t i = 0; i < segs.size(); ++i) {
      // midpoints of segments at the border may lie just outside the texture
      pts.row(Eigen::Index(i)) << std::clamp(mids[i].x(), 0.0, double(texW_)), std::clamp(mids[i].y(), 0.0, double(texH_));
      at.row(Eigen::Index(i)) = (part.pca.coefficients(X.row(Eigen::Index(4 * i)).transpose()).cast<double>() - part.beta).transpose();
    }
    // 4. the coefficient map over the texture
    reportProgress(opt.progress, "maps", 0, 1);
    part.map = BSplineScatteredApprox<2, Eigen::Dynamic, double>({0.0, 0.0}, {double(texW_), double(texH_)}, {2, 2},
                                                                 std::max(1, opt.mapLevels));
    part.map.fit(pts, at);
    // 5. intensities and their linear regression on age
    part.ages = ages;
    part.intensities.assign(segs.size(), 0.0);
    for (std::size_t i = 0; i < segs.size(); ++i) {
      const Eigen::VectorXd M = part.map.evaluate(Eigen::Vector2d(pts.row(Eigen::Index(i)).transpose()));
      const double mm = M.squaredNorm();
      part.intensities[i] = mm > 0 ? at.row(Eigen::Index(i)).dot(M) / mm : 0.0;
    }
    double ma = 0, ml = 0;
    for (std::size_t i = 0; i < segs.size(); ++i) ma += ages[i], ml += part.intensities[i];
    ma /= double(segs.size());
    ml /= double(segs.size());
    double saa = 0, sal = 0;
    for (std::size_t i = 0; i < segs.size(); ++i) saa += (ages[i] - ma) * (ages[i] - ma), sal += (ages[i] - ma) * (part.intensities[i] - ml);
    part.slope = saa > 0 ? sal / saa : 0.0;
    part.intercept = ml - part.slope * ma;
    reportProgress(opt.progress, "maps", 1, 1);
  }

  WrinkleSegmenter seg_;
  std::size_t texW_ = 0, texH_ = 0, skipped_ = 0;
  Part shape_, shading_;
};

}  // namespace morphage
