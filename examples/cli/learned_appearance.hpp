// A `wrinkles appearance` directory as the commands use it: the model, plus what the command
// stored beside it in appearance.json (band width, whether it was learned from synthetic data).
#pragma once

#include <morphage/io/json.hpp>
#include <morphage/wrinkle/io/segment_appearance_io.hpp>

#include <algorithm>
#include <string>

namespace morphage_cli {

/// Band width in texture pixels: given, or 1/32 of the texture width (at least 4).
inline double bandWidthFor(double given, int textureWidth) { return given > 0 ? given : std::max(4.0, textureWidth / 32.0); }

struct LearnedAppearance {
  morphage::SegmentAppearanceModel model;
  double bandWidth = 0;  ///< in the model's texture pixels
  bool synthetic = false;
};

inline LearnedAppearance loadLearnedAppearance(const std::string& dir) {
  LearnedAppearance l{morphage::loadSegmentAppearanceModel(dir), 0, false};
  const morphage::JsonValue meta = morphage::readJsonFile(dir + "/appearance.json");
  l.bandWidth = meta.getDouble("band_width", bandWidthFor(0, int(l.model.textureWidth())));
  l.synthetic = meta.getBool("synthetic", false);
  return l;
}

}  // namespace morphage_cli
