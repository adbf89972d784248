// Rigid alignment: Umeyama's closed-form similarity (proper rotations for mirrored data) and
// rigid ICP from a small perturbation, on the canonical face.
#include <morphage/geometry/closest_point.hpp>
#include <morphage/registration/rigid_alignment.hpp>

#include <Eigen/Geometry>

#include <cmath>

#include "registration/registration_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using regtest::loadFace;
using regtest::Mesh;

TEST_CASE("Umeyama recovers a similarity; rigid ICP recovers a rigid motion", "[registration][rigid]") {
  const Mesh face = loadFace();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(1.5, -2, 0.7);
  SimilarityTransform<double> T;
  T.rotation = R;
  T.translation = t;
  T.scale = 1.3;
  const PointMatrix<double> moved = T.apply(face.vertices);
  const auto est = umeyamaTransform<double>(face.vertices, moved, true);
  CHECK((est.rotation - R).norm() < 1e-10);
  CHECK(est.scale == Approx(1.3).epsilon(1e-12));
  CHECK((est.translation - t).norm() < 1e-9);
  // mirrored data still yields a proper rotation
  PointMatrix<double> mirrored = face.vertices;
  mirrored.col(0) *= -1;
  CHECK(umeyamaTransform<double>(face.vertices, mirrored, false).rotation.determinant() == Approx(1.0));
  CHECK_THROWS_AS(umeyamaTransform<double>(face.vertices.topRows(2), moved.topRows(2), false), InvalidArgument);

  // rigid ICP from a small perturbation: target = moved face (mesh), source = original vertices
  T.scale = 1.0;
  T.rotation = Eigen::AngleAxisd(0.12, Eigen::Vector3d(0, 1, 0)).toRotationMatrix();
  T.translation = Eigen::Vector3d(0.4, 0.2, -0.3);
  const Mesh target = [&] { Mesh m = face; m.vertices = T.apply(face.vertices); return m; }();
  ClosestPointQuery<double> q(target.vertices, target.faces);
  RigidICPOptions o;
  o.trimFraction = 1.0;
  o.maxIterations = 200;
  const auto rep = rigidICP<double>(face.vertices, q, {}, o);
  const double err = std::sqrt((rep.transform.apply(face.vertices) - target.vertices).rowwise().squaredNorm().mean());
  CHECK(err < 1e-3);  // cm
}
