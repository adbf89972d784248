/// \file wrinkle_model.hpp
/// The learned geometric wrinkle model (thesis 5.2-5.3) in one place: occurrence map,
/// distance and length maps, count model, trained from labeled curves.
#pragma once

#include <string>
#include <vector>

#include "morphage/core/progress.hpp"
#include "morphage/wrinkle/count_model.hpp"
#include "morphage/wrinkle/labeled_curves.hpp"
#include "morphage/wrinkle/parzen_map3d.hpp"
#include "morphage/wrinkle/wrinkle_maps.hpp"

namespace morphage {

/// Occurrence map M_p (W x H x A), distance map M_d, length map M_l with its age trend, and
/// the count model, as Algorithm 3 consumes them.
struct WrinkleModel {
  /// Training settings (thesis: sigmaS = 10 pixels, sigmaPhi = 2 bins, A = 36).
  struct Options {
    int angles = 36;
    double sigmaS = 10, sigmaPhi = 2;
    int pointsPerCurve = 50;               ///< points per curve for the occurrence map
    WrinkleMaps::Options maps;             ///< distance/length map settings
    int countDegree = 2;                   ///< m(a), s2(a) polynomial degree
    bool countConstantTerm = false;        ///< the thesis fits l2 a^2 + l1 a (no constant)
  };

  ParzenMap3D<float> occurrence;
  WrinkleMaps maps;
  WrinkleCountModel count;

  /// Trains all parts from `set` (texture size from the set, occurrence map W x H x angles).
  static WrinkleModel train(const LabeledCurveSet& set) { return train(set, Options()); }
  static WrinkleModel train(const LabeledCurveSet& set, const Options& opt, const ProgressCallback& progress = {}) {
    set.validate();
    WrinkleModel m;
    reportProgress(progress, "occurrence map", 0, 3);
    m.occurrence = ParzenMap3D<float>::build(occurrenceSamples(set, opt.pointsPerCurve), set.width, set.height,
                                             opt.angles, opt.sigmaS, opt.sigmaPhi);
    reportProgress(progress, "distance and length maps", 1, 3);
    m.maps = WrinkleMaps::train(set, opt.maps);
    reportProgress(progress, "count model", 2, 3);
    std::vector<double> ages, counts;
    for (const auto& f : set.faces) {
      ages.push_back(f.age);
      counts.push_back(double(f.wrinkles.size()));
    }
    m.count = WrinkleCountModel::fit(ages, counts, opt.countDegree, opt.countConstantTerm);
    reportProgress(progress, "trained", 3, 3);
    return m;
  }
};

}  // namespace morphage
