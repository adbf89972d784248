/// \file light.hpp
/// Directional, point and spot lights of the thesis renderer with colour, intensity and a size
/// for soft shadows.
///
/// Conventions (issue 15): a directional light's `direction` points from the scene towards the
/// light; a spot light's `direction` is the axis it shines along (from `position` into the
/// scene) and `coneDegrees` the half-angle of its cone (hard edge). A light delivers intensity
/// E = intensity * color (per channel) to every point it reaches; point and spot lights fall
/// off as 1 / d^2 only when `falloff` is set (E = intensity * color / d^2, d in world units).
/// `size` is the angular diameter in degrees for a directional light and the diameter in world
/// units for point and spot lights; 0 gives hard shadows.
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Core>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"

namespace morphage {

/// What kind of emitter a Light is.
enum class LightType { Directional, Point, Spot };

/// The scene-file name of a light type: "directional", "point", "spot".
inline const char* lightTypeName(LightType t) noexcept {
  return t == LightType::Directional ? "directional" : t == LightType::Point ? "point" : "spot";
}

/// One light source.
struct Light {
  LightType type = LightType::Directional;
  Eigen::Vector3d direction = Eigen::Vector3d(0, 0, 1);  ///< see the file comment (need not be unit)
  Eigen::Vector3d position = Eigen::Vector3d(0, 0, 1);   ///< point and spot lights
  double coneDegrees = 30.0;                             ///< spot half-angle, in (0, 90]
  Eigen::Vector3f color = Eigen::Vector3f(1, 1, 1);      ///< linear RGB, >= 0
  float intensity = 1.0f;                                ///< >= 0
  double size = 0.0;                                     ///< soft-shadow size (degrees or world units), >= 0
  bool falloff = false;                                  ///< inverse-square falloff (point, spot)

  static Light directional(const Eigen::Vector3d& towardsLight, float intensity = 1.0f,
                           const Eigen::Vector3f& color = Eigen::Vector3f::Ones()) {
    Light l;
    l.type = LightType::Directional;
    l.direction = towardsLight;
    l.intensity = intensity;
    l.color = color;
    return l;
  }
  static Light point(const Eigen::Vector3d& position, float intensity = 1.0f,
                     const Eigen::Vector3f& color = Eigen::Vector3f::Ones()) {
    Light l;
    l.type = LightType::Point;
    l.position = position;
    l.intensity = intensity;
    l.color = color;
    return l;
  }
  static Light spot(const Eigen::Vector3d& position, const Eigen::Vector3d& axis, double coneDegrees,
                    float intensity = 1.0f, const Eigen::Vector3f& color = Eigen::Vector3f::Ones()) {
    Light l;
    l.type = LightType::Spot;
    l.position = position;
    l.direction = axis;
    l.coneDegrees = coneDegrees;
    l.intensity = intensity;
    l.color = color;
    return l;
  }

  /// Throws InvalidArgument naming the first unusable field (`what` prefixes the message).
  void validate(const std::string& what = "Light") const {
    if (!direction.allFinite() || !position.allFinite())
      throw InvalidArgument(what + ": direction and position must be finite");
    if (type != LightType::Point && !(direction.norm() > 0)) throw InvalidArgument(what + ": direction is zero");
    if (type == LightType::Spot && !(coneDegrees > 0 && coneDegrees <= 90))
      throw InvalidArgument(what + ": cone_degrees must be in (0, 90], got " + std::to_string(coneDegrees));
    if (!color.allFinite() || (color.array() < 0).any()) throw InvalidArgument(what + ": color must be finite and >= 0");
    if (!(intensity >= 0 && std::isfinite(intensity)))
      throw InvalidArgument(what + ": intensity must be finite and >= 0, got " + std::to_string(intensity));
    if (!(size >= 0 && std::isfinite(size))) throw InvalidArgument(what + ": size must be finite and >= 0");
    if (type == LightType::Directional && !(size < 90))
      throw InvalidArgument(what + ": a directional light's size (angular diameter) must be < 90 degrees");
  }

  /// Unit direction from world point p towards the light, and the distance (infinite for
  /// directional lights).
  void towards(const Eigen::Vector3d& p, Eigen::Vector3d& l, double& distance) const {
    if (type == LightType::Directional) {
      l = direction.normalized();
      distance = std::numeric_limits<double>::infinity();
      return;
    }
    const Eigen::Vector3d d = position - p;
    distance = d.norm();
    l = distance > 0 ? Eigen::Vector3d(d / distance) : Eigen::Vector3d(0, 0, 1);
  }

  /// Scalar factor on intensity * color at point p (spot cone, falloff), given towards().
  double attenuation(const Eigen::Vector3d& l, double distance) const {
    double a = 1.0;
    if (type == LightType::Spot) {
      const double c = -l.dot(direction.normalized());
      if (c < std::cos(coneDegrees * kPi / 180.0)) return 0.0;
    }
    if (falloff && type != LightType::Directional) a /= std::max(distance * distance, 1e-300);
    return a;
  }
};

}  // namespace morphage
