// Colour maps (core/colour_map.hpp): viridis reference colours and clamping, HSV primaries.
#include <morphage/core/colour_map.hpp>

#include <limits>

#include "support/test_support.hpp"

TEST_CASE("viridis and hsvToRgb", "[core][colour]") {
  CHECK((morphage::viridis(0.0) * 255 - Eigen::Vector3d(0x44, 0x01, 0x54)).norm() < 1e-9);
  CHECK((morphage::viridis(1.0) * 255 - Eigen::Vector3d(0xFD, 0xE7, 0x25)).norm() < 1e-9);
  CHECK(morphage::viridis(-3.0) == morphage::viridis(0.0));
  CHECK(morphage::viridis(7.0) == morphage::viridis(1.0));
  CHECK(morphage::viridis(std::numeric_limits<double>::quiet_NaN()) == morphage::viridis(0.0));
  CHECK((morphage::hsvToRgb(0.0, 1, 1) - Eigen::Vector3d(1, 0, 0)).norm() < 1e-12);
  CHECK((morphage::hsvToRgb(1.0 / 3, 1, 1) - Eigen::Vector3d(0, 1, 0)).norm() < 1e-12);
  CHECK((morphage::hsvToRgb(2.0 / 3, 1, 1) - Eigen::Vector3d(0, 0, 1)).norm() < 1e-12);
  CHECK((morphage::hsvToRgb(1.25, 1, 1) - morphage::hsvToRgb(0.25, 1, 1)).norm() < 1e-12);  // hue wraps
  CHECK((morphage::hsvToRgb(0.4, 0, 0.5) - Eigen::Vector3d::Constant(0.5)).norm() < 1e-12);  // grey
}
