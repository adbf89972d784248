/// \file labeled_curves.hpp
/// Labeled wrinkle curves as plain structs (wrinkle/io/labeled_curves_json.hpp reads and writes
/// them as JSON), and the sample points drawn from them for the occurrence, distance and length
/// models (thesis 5.2.2-5.2.4).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/wrinkle/bezier_band.hpp"
#include "morphage/wrinkle/parzen_map3d.hpp"

namespace morphage {

/// The twelve anatomical wrinkle regions of thesis Figure 5.2 (Lemperle et al.): forehead
/// lines, glabellar frown lines, nose transverse lines, periorbital lines, preauricular lines,
/// cheek lines, nasolabial folds, upper and lower radial lip lines, corner of the mouth lines,
/// marionette lines, labiomental crease.
inline const std::vector<std::string>& wrinkleRegionCodes() {
  static const std::vector<std::string> codes = {"HF", "GF", "NT", "PO", "PA", "CL",
                                                 "NL", "UL", "LL", "CM", "ML", "LM"};
  return codes;
}

/// One labeled (or sampled) wrinkle: a cubic Bezier spline with 3k+1 control points in texture
/// pixels (u to the right, v down), its region code, and for sampled wrinkles the mean
/// occurrence probability (eq. 5.11; NaN when not set).
struct LabeledWrinkle {
  std::string id;  ///< optional identifier (sampled progressions: the same wrinkle at every age)
  std::string region;
  std::vector<Eigen::Vector2d> controlPoints;
  double probability = std::numeric_limits<double>::quiet_NaN();

  /// The spline (throws InvalidArgument unless 3k+1 >= 4 finite points).
  BezierBand<double> curve(double width = 1.0) const {
    BezierBand<double>::Points p(controlPoints.begin(), controlPoints.end());
    return BezierBand<double>(std::move(p), width);
  }
};

/// The wrinkles of one face, with the person's age in years and an optional identifier (used to
/// name per-face files, e.g. `<id>_displacement.npy`).
struct LabeledFace {
  std::string id;
  double age = 0;
  std::vector<LabeledWrinkle> wrinkles;
};

/// A set of faces labeled on one texture layout of W x H pixels.
struct LabeledCurveSet {
  int width = 0, height = 0;
  std::vector<LabeledFace> faces;

  /// Throws InvalidArgument naming the face and wrinkle of the first bad entry (size, age,
  /// control point count, non-finite coordinate).
  void validate(const std::string& what = "labeled curves") const {
    if (width < 1 || height < 1)
      throw InvalidArgument(what + ": texture_size must be positive, got " + std::to_string(width) + "x" +
                            std::to_string(height));
    for (std::size_t f = 0; f < faces.size(); ++f) {
      if (!std::isfinite(faces[f].age) || faces[f].age < 0 || faces[f].age > 150)
        throw InvalidArgument(what + ": face " + std::to_string(f) + " has age " + std::to_string(faces[f].age) +
                              ", expected years in [0, 150]");
      for (std::size_t w = 0; w < faces[f].wrinkles.size(); ++w) {
        const auto& cp = faces[f].wrinkles[w].controlPoints;
        if (cp.size() < 4 || (cp.size() - 1) % 3 != 0)
          throw InvalidArgument(what + ": face " + std::to_string(f) + " wrinkle " + std::to_string(w) + " has " +
                                std::to_string(cp.size()) + " control points, expected 3k+1 (k >= 1)");
        // Labels may stray a little past the texture border; a point far outside is a broken file
        // (one such point once inflated a length map to thousands of pixels).
        const double mu = 0.25 * width, mv = 0.25 * height;
        for (std::size_t i = 0; i < cp.size(); ++i) {
          if (!cp[i].allFinite())
            throw InvalidArgument(what + ": face " + std::to_string(f) + " wrinkle " + std::to_string(w) +
                                  " control point " + std::to_string(i) + " is not finite");
          if (cp[i].x() < -mu || cp[i].x() > width + mu || cp[i].y() < -mv || cp[i].y() > height + mv)
            throw InvalidArgument(what + ": face " + std::to_string(f) + " wrinkle " + std::to_string(w) +
                                  " control point " + std::to_string(i) + " (" + std::to_string(cp[i].x()) + ", " +
                                  std::to_string(cp[i].y()) + ") lies far outside the " + std::to_string(width) + "x" +
                                  std::to_string(height) + " texture");
        }
      }
    }
  }

  /// Total number of wrinkles.
  std::size_t numWrinkles() const {
    std::size_t n = 0;
    for (const auto& f : faces) n += f.wrinkles.size();
    return n;
  }
};

/// K equidistant points per curve with their tangent angles (the x_i of eq. 5.6), in the
/// order faces, wrinkles, points.
inline std::vector<ParzenMap3D<float>::Sample> occurrenceSamples(const LabeledCurveSet& set, int pointsPerCurve) {
  if (pointsPerCurve < 2)
    throw InvalidArgument("occurrenceSamples: points per curve must be >= 2, got " + std::to_string(pointsPerCurve));
  set.validate();
  std::vector<ParzenMap3D<float>::Sample> out;
  out.reserve(set.numWrinkles() * std::size_t(pointsPerCurve));
  for (const auto& f : set.faces)
    for (const auto& w : f.wrinkles) {
      const BezierBand<double> c = w.curve();
      for (double t : c.resampleParameters(pointsPerCurve)) {
        const Eigen::Vector2d p = c.point(t);
        out.push_back({p.x(), p.y(), c.angle(t)});
      }
    }
  return out;
}

}  // namespace morphage
