/// \file face_from_skull.hpp
/// Face from skull with attributes (thesis 4.2.3, 6.2) on an aging model directory with skull
/// parts: the skull's coefficients beta (skull PCA) give the face coefficients
/// alpha_0 = R_sf beta (ridge map skull -> face); with attribute targets, alpha minimises the
/// AttributeFitter energy with the skull term lambda_s ||beta - R_fs alpha||^2 (eq. 4.27,
/// R_fs the ridge map face -> skull), the identity term towards alpha_0, the set attributes at
/// their targets and the others held at their values for alpha_0. Residuals of the attributes
/// are counted in percent of their training range, as in AgeProgression.
#pragma once

#include <Eigen/Core>

#include <map>
#include <string>

#include "morphage/aging/aging_model.hpp"
#include "morphage/core/error.hpp"
#include "morphage/fitting/attribute_fitter.hpp"

namespace morphage {

/// An attribute target: an absolute value or a change of the skull-predicted value.
struct FaceFromSkullTarget {
  double value = 0;
  bool relative = false;  ///< value is added to the prediction for alpha_0
};

/// The reconstructed face.
struct FaceFromSkullResult {
  TriangleMesh<double> face;                 ///< template triangles and UVs
  Eigen::VectorXd alpha, alpha0;             ///< fitted and skull-only coefficients
  std::map<std::string, double> before;      ///< attribute SVRs on alpha_0
  std::map<std::string, double> attributes;  ///< attribute SVRs on alpha
  std::map<std::string, double> targets;     ///< the target used per attribute
  double skullResidual = 0;                  ///< ||beta - R_fs alpha|| (standardised skull units)
};

/// Face of `skull` (a mesh in the model's skull correspondence) with attribute `targets`.
inline FaceFromSkullResult faceFromSkull(const AgingModel& m, const TriangleMesh<double>& skull,
                                         const std::map<std::string, FaceFromSkullTarget>& targets = {},
                                         double skullWeight = 1.0, double identityWeight = 0.1) {
  if (!m.hasSkull) throw InvalidArgument("aging model " + m.directory + " has no skull parts (model.json \"skull\")");
  const Eigen::Index ns = m.skullTemplate.vertices.rows();
  if (skull.vertices.rows() != ns)
    throw InvalidArgument("skull has " + std::to_string(skull.vertices.rows()) + " vertices, the model's skull template has " +
                          std::to_string(ns) + ": register it onto the skull template first");
  requireFinite(skull.vertices, "skull vertices");
  if (!(skullWeight > 0 && std::isfinite(skullWeight))) throw InvalidArgument("faceFromSkull: skull weight must be > 0");
  for (const auto& kv : targets) {
    m.attribute(kv.first);  // names an unknown attribute
    if (!std::isfinite(kv.second.value)) throw InvalidArgument("faceFromSkull: target of " + kv.first + " is not finite");
  }
  Eigen::VectorXd s(3 * ns);
  for (Eigen::Index v = 0; v < ns; ++v)
    for (int c = 0; c < 3; ++c) s(3 * v + c) = skull.vertices(v, c);
  const Eigen::VectorXd beta = m.skull.coefficients(s);
  FaceFromSkullResult r;
  r.alpha0 = m.skullToFace * beta;
  for (const auto& a : m.attributes) r.before[a.name] = double(a.shapeSvr.predict(r.alpha0));
  r.alpha = r.alpha0;
  if (!targets.empty()) {
    AttributeFitter f(r.alpha0.size());
    f.setIdentityWeight(identityWeight);
    f.setSkullTerm(m.faceToSkull, beta, skullWeight);
    for (const auto& a : m.attributes) {
      f.addAttribute(a.name, a.shapeSvr);
      const auto it = targets.find(a.name);
      const double t = it == targets.end() ? r.before[a.name] : (it->second.relative ? r.before[a.name] + it->second.value : it->second.value);
      const double unit = 0.01 * a.range();
      f.setTarget(a.name, t, 1.0 / (unit * unit));
      r.targets[a.name] = t;
    }
    r.alpha = f.fit(r.alpha0).alpha;
  }
  for (const auto& a : m.attributes) r.attributes[a.name] = double(a.shapeSvr.predict(r.alpha));
  r.skullResidual = (beta - m.faceToSkull * r.alpha).norm();
  const Eigen::VectorXd x = m.shape.instance(r.alpha);
  r.face = m.templateMesh;
  r.face.vertices.resize(m.templateMesh.vertices.rows(), 3);
  for (Eigen::Index v = 0; v < r.face.vertices.rows(); ++v)
    for (int c = 0; c < 3; ++c) r.face.vertices(v, c) = x(3 * v + c);
  r.face.normals.resize(0, 3);
  r.face.colors.resize(0, 3);
  r.face.textureFile.clear();
  return r;
}

}  // namespace morphage
