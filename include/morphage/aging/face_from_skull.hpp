/// \file face_from_skull.hpp
/// Face from skull with attributes (thesis 4.2.3, 6.2) on an aging model directory with skull
/// parts: the skull's coefficients beta (skull PCA) give the face coefficients
/// alpha_0 = R_sf beta (ridge map skull -> face); with attribute targets, alpha minimises the
/// AttributeFitter energy with the skull term lambda_s ||beta - R_fs alpha||^2 (eq. 4.27,
/// R_fs the ridge map face -> skull), the identity term towards alpha_0, the set attributes at
/// their targets and the others held at their values for alpha_0. Residuals of the attributes
/// are counted in percent of their training range, as in AgeProgression; every attribute must
/// end within `tolerance` (a fraction of its range, default 0.5 %) of its target, or
/// NumericalError is thrown.
#pragma once

#include <Eigen/Core>

#include <map>
#include <string>

#include "morphage/aging/aging_model.hpp"
#include "morphage/registration/rigid_alignment.hpp"
#include "morphage/aging/detail/attribute_targets.hpp"
#include "morphage/core/error.hpp"
#include "morphage/fitting/attribute_fitter.hpp"
#include "morphage/geometry/mesh_arrays.hpp"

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
  int fitRounds = 0;                         ///< attribute-fit rounds (0: no targets, alpha = alpha_0)
};

/// Face of `skull` (a mesh in the model's skull correspondence) with attribute `targets`.
inline FaceFromSkullResult faceFromSkull(const AgingModel& m, const TriangleMesh<double>& skull,
                                         const std::map<std::string, FaceFromSkullTarget>& targets = {},
                                         double skullWeight = 1.0, double identityWeight = 0.1,
                                         double tolerance = 0.005) {
  if (!m.hasSkull) throw InvalidArgument("aging model " + m.directory + " has no skull parts (model.json \"skull\")");
  const Eigen::Index ns = m.skullTemplate.vertices.rows();
  if (skull.vertices.rows() != ns)
    throw InvalidArgument("skull has " + std::to_string(skull.vertices.rows()) + " vertices, the model's skull template has " +
                          std::to_string(ns) + ": register it onto the skull template first");
  requireFinite(skull.vertices, "skull vertices");
  if (!(skullWeight > 0 && std::isfinite(skullWeight))) throw InvalidArgument("faceFromSkull: skull weight must be > 0");
  if (!(tolerance > 0 && std::isfinite(tolerance))) throw InvalidArgument("faceFromSkull: tolerance must be > 0");
  for (const auto& kv : targets) {
    m.attribute(kv.first);  // names an unknown attribute
    if (!std::isfinite(kv.second.value)) throw InvalidArgument("faceFromSkull: target of " + kv.first + " is not finite");
  }
  // The skull enters the model's frame by the similarity onto the skull model's mean (the model
  // was trained on face and skull pairs moved together into that frame); the face leaves in the
  // skull's frame and units. Row-major vertices are the model's x0 y0 z0 x1 ... vector.
  const PointMatrix<double> skullMean = Eigen::Map<const PointMatrix<double>>(m.skull.mean().data(), ns, 3);
  const SimilarityTransform<double> toModel = umeyamaTransform<double>(skull.vertices, skullMean, true);
  const PointMatrix<double> aligned = toModel.apply(skull.vertices);
  const Eigen::VectorXd beta = m.skull.coefficients(Eigen::Map<const Eigen::VectorXd>(aligned.data(), aligned.size()));
  FaceFromSkullResult r;
  r.alpha0 = m.skullToFace * beta;
  for (const auto& a : m.attributes) r.before[a.name] = double(a.shapeSvr.predict(r.alpha0));
  r.alpha = r.alpha0;
  if (!targets.empty()) {
    std::vector<detail::AgingFitTerm> terms;
    for (const auto& a : m.attributes) {
      detail::AgingFitTerm t;
      t.name = a.name;
      t.svr = &a.shapeSvr;
      t.range = a.range();
      const auto it = targets.find(a.name);
      t.target = it == targets.end() ? r.before[a.name] : (it->second.relative ? r.before[a.name] + it->second.value : it->second.value);
      t.tolerance = tolerance * a.range();
      r.targets[a.name] = t.target;
      terms.push_back(t);
    }
    const auto skullTerm = [&](AttributeFitter& f) { f.setSkullTerm(m.faceToSkull, beta, skullWeight); };
    r.alpha = detail::agingFitAttributes(terms, r.alpha0, r.alpha0, identityWeight, skullTerm, "face-from-skull attribute fit",
                                         r.fitRounds);
  }
  for (const auto& a : m.attributes) r.attributes[a.name] = double(a.shapeSvr.predict(r.alpha));
  r.skullResidual = (beta - m.faceToSkull * r.alpha).norm();
  const Eigen::VectorXd x = m.shape.instance(r.alpha);
  r.face = m.templateMesh;
  const PointMatrix<double> inModel = Eigen::Map<const PointMatrix<double>>(x.data(), x.size() / 3, 3);
  const Eigen::Matrix3d Rt = toModel.rotation.transpose();
  r.face.vertices.resize(inModel.rows(), 3);
  for (Eigen::Index i = 0; i < inModel.rows(); ++i)
    r.face.vertices.row(i) = (Rt * (Eigen::Vector3d(inModel.row(i).transpose()) - toModel.translation) / toModel.scale).transpose();
  r.face.normals.resize(0, 3);
  r.face.colors.resize(0, 3);
  r.face.textureFile.clear();
  return r;
}

}  // namespace morphage
