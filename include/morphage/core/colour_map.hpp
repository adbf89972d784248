/// \file colour_map.hpp
/// The colour maps every picture of the library uses, defined once: viridis for scalar maps
/// (distances, densities, distortion) and HSV for angles (thesis Figure 5.5).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace morphage {

/// The viridis colour map (perceptually uniform, colour-blind safe) at t in [0, 1] (clamped; NaN
/// maps to 0), linear RGB in [0, 1], interpolated between 10 equally spaced reference colours.
inline Eigen::Vector3d viridis(double t) {
  static const double table[10][3] = {
      {0x44, 0x01, 0x54}, {0x48, 0x28, 0x78}, {0x3E, 0x4A, 0x89}, {0x31, 0x68, 0x8E}, {0x26, 0x82, 0x8E},
      {0x1F, 0x9E, 0x89}, {0x35, 0xB7, 0x79}, {0x6D, 0xCD, 0x59}, {0xB4, 0xDE, 0x2C}, {0xFD, 0xE7, 0x25}};
  if (!(t > 0.0)) t = 0.0;
  if (t > 1.0) t = 1.0;
  const double x = t * 9.0;
  const int i = std::min(8, int(x));
  const double a = x - i;
  Eigen::Vector3d c;
  for (int k = 0; k < 3; ++k) c(k) = ((1.0 - a) * table[i][k] + a * table[i + 1][k]) / 255.0;
  return c;
}

/// HSV to RGB, all in [0, 1]; the hue wraps (h and h + 1 are the same colour).
inline Eigen::Vector3d hsvToRgb(double h, double s, double v) {
  h = 6 * (h - std::floor(h));
  const int k = std::min(int(h), 5);
  const double f = h - k, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  const double table[6][3] = {{v, t, p}, {q, v, p}, {p, v, t}, {p, q, v}, {t, p, v}, {v, p, q}};
  return Eigen::Vector3d(table[k][0], table[k][1], table[k][2]);
}

}  // namespace morphage
