/// \file brdf.hpp
/// Local illumination models of the thesis renderer (thesis 5.7): Lambert, Blinn-Phong and
/// Torrance-Sparrow (microfacet: Beckmann distribution, Schlick Fresnel, Cook-Torrance geometric
/// attenuation), and the Material that parameterises them.
///
/// Radiometric convention (issue 15), per colour channel: a light of intensity E arriving from
/// unit direction l at a point with unit normal n, seen from unit direction v (towards the
/// viewer), half vector h = (l + v) / |l + v|, contributes
///   E * (albedo * max(0, n.l) + S),  S = 0 where n.l <= 0, else
///   Lambert:          S = 0
///   Blinn-Phong:      S = ks * max(0, n.h)^shininess
///   Torrance-Sparrow: S = ks * D F G / (4 n.v),
///     D = exp(-tan^2(a) / m^2) / (pi m^2 cos^4(a)), cos(a) = n.h (Beckmann, roughness m),
///     F = F0 + (1 - F0) (1 - v.h)^5, F0 = ((ior - 1) / (ior + 1))^2 (Schlick),
///     G = min(1, 2 (n.h)(n.v) / (v.h), 2 (n.h)(n.l) / (v.h)) (Cook-Torrance).
/// Torrance-Sparrow gives S = 0 where n.v <= 0 (a normal-mapped normal facing away from the viewer).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Core>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"

namespace morphage {

/// Which specular model a Material uses.
enum class BRDF {
  Lambert,         ///< diffuse only
  Phong,           ///< Blinn-Phong: ks (n.h)^shininess
  TorranceSparrow  ///< microfacet: ks D F G / (4 n.v)
};

/// The scene-file and command-line name of a model: "lambert", "phong", "torrance-sparrow".
inline const char* brdfName(BRDF b) noexcept {
  switch (b) {
    case BRDF::Lambert: return "lambert";
    case BRDF::Phong: return "phong";
    case BRDF::TorranceSparrow: return "torrance-sparrow";
  }
  return "?";
}

/// Parses a model name (as brdfName spells it; "blinn-phong" and "torrance_sparrow" are accepted
/// too). Throws InvalidArgument naming the valid choices.
inline BRDF parseBRDF(const std::string& name) {
  if (name == "lambert") return BRDF::Lambert;
  if (name == "phong" || name == "blinn-phong") return BRDF::Phong;
  if (name == "torrance-sparrow" || name == "torrance_sparrow") return BRDF::TorranceSparrow;
  throw InvalidArgument("unknown BRDF '" + name + "': expected lambert, phong or torrance-sparrow");
}

/// Surface reflectance parameters (linear colour values).
struct Material {
  Eigen::Vector3f albedo = Eigen::Vector3f(0.8f, 0.8f, 0.8f);  ///< diffuse albedo where the mesh has no texture or colours
  BRDF brdf = BRDF::TorranceSparrow;
  float specular = 0.25f;   ///< ks, the specular albedo (all channels)
  float shininess = 40.0f;  ///< Blinn-Phong exponent
  float roughness = 0.35f;  ///< Beckmann m (RMS microfacet slope), > 0
  float ior = 1.4f;         ///< index of refraction for Schlick's F0 (skin about 1.4)

  /// Throws InvalidArgument naming the first unusable parameter.
  void validate() const {
    if (!albedo.allFinite() || (albedo.array() < 0).any())
      throw InvalidArgument("Material: albedo must be finite and non-negative");
    if (!(specular >= 0 && std::isfinite(specular)))
      throw InvalidArgument("Material: specular must be finite and >= 0, got " + std::to_string(specular));
    if (!(shininess >= 0 && std::isfinite(shininess)))
      throw InvalidArgument("Material: shininess must be finite and >= 0, got " + std::to_string(shininess));
    if (!(roughness > 0 && std::isfinite(roughness)))
      throw InvalidArgument("Material: roughness must be finite and > 0, got " + std::to_string(roughness));
    if (!(ior >= 1 && std::isfinite(ior)))
      throw InvalidArgument("Material: ior must be finite and >= 1, got " + std::to_string(ior));
  }

  /// Schlick's normal-incidence reflectance ((ior - 1) / (ior + 1))^2.
  float f0() const noexcept {
    const float r = (ior - 1.0f) / (ior + 1.0f);
    return r * r;
  }
};

namespace detail {

/// Beckmann distribution for cos(a) = nh > 0 and roughness m.
template <class T>
inline T beckmannD(T nh, T m) {
  const T c2 = nh * nh;
  const T tan2 = (T(1) - c2) / c2;
  return std::exp(-tan2 / (m * m)) / (T(kPi) * m * m * c2 * c2);
}

/// Schlick's Fresnel approximation.
template <class T>
inline T schlickF(T vh, T f0) {
  const T a = T(1) - std::max(T(0), vh);
  const T a2 = a * a;
  return f0 + (T(1) - f0) * a2 * a2 * a;
}

/// Cook-Torrance geometric attenuation.
template <class T>
inline T cookTorranceG(T nh, T nv, T nl, T vh) {
  if (!(vh > T(0))) return T(0);
  return std::min({T(1), T(2) * nh * nv / vh, T(2) * nh * nl / vh});
}

}  // namespace detail

/// The specular term S of the radiometric convention above, for unit vectors n, l, v (no
/// light intensity). Zero where n.l <= 0. Works in float or double.
template <class T>
T specularTerm(const Material& mat, const Eigen::Matrix<T, 3, 1>& n, const Eigen::Matrix<T, 3, 1>& l,
               const Eigen::Matrix<T, 3, 1>& v) {
  const T nl = n.dot(l);
  if (!(nl > T(0)) || mat.brdf == BRDF::Lambert || mat.specular == 0.0f) return T(0);
  Eigen::Matrix<T, 3, 1> h = l + v;
  const T hn = h.norm();
  if (!(hn > T(0))) return T(0);
  h /= hn;
  const T nh = n.dot(h);
  if (!(nh > T(0))) return T(0);
  if (mat.brdf == BRDF::Phong) return T(mat.specular) * std::pow(nh, T(mat.shininess));
  const T nv = n.dot(v);
  if (!(nv > T(0))) return T(0);
  const T vh = v.dot(h);
  const T D = detail::beckmannD(nh, T(mat.roughness));
  const T F = detail::schlickF(vh, T(mat.f0()));
  const T G = detail::cookTorranceG(nh, nv, nl, vh);
  return T(mat.specular) * D * F * G / (T(4) * nv);
}

/// albedo * max(0, n.l) + S for one channel's albedo: the per-channel factor that multiplies E.
template <class T>
T reflectedFactor(const Material& mat, T albedo, const Eigen::Matrix<T, 3, 1>& n, const Eigen::Matrix<T, 3, 1>& l,
                  const Eigen::Matrix<T, 3, 1>& v) {
  const T nl = n.dot(l);
  if (!(nl > T(0))) return T(0);
  return albedo * nl + specularTerm(mat, n, l, v);
}

/// Blinn-Phong exponent with about the same lobe width as Beckmann roughness m (2 / m^2 - 2),
/// and back; used to pick prefiltered environment levels for either model.
inline float phongExponentOfRoughness(float m) { return std::max(0.0f, 2.0f / (m * m) - 2.0f); }
inline float roughnessOfPhongExponent(float s) { return std::sqrt(2.0f / (std::max(0.0f, s) + 2.0f)); }

}  // namespace morphage
