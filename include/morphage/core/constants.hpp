/// \file constants.hpp
/// Mathematical constants, defined once (no M_PI: it is not standard C++).
#pragma once

namespace morphage {

/// pi to long double precision; use `Scalar(kPi)` in templates.
inline constexpr double kPi = 3.14159265358979323846264338327950288;

/// Degrees to radians and back.
inline constexpr double degreesToRadians(double degrees) noexcept { return degrees * (kPi / 180.0); }
inline constexpr double radiansToDegrees(double radians) noexcept { return radians * (180.0 / kPi); }

}  // namespace morphage
