// faceFromSkull on the synthetic population: the skull (bone proxy with the identity) plus the
// person's true age and weight give back the person's face far better than the template does;
// attribute changes are reached with the skull held; bad input is refused by name.
#include <morphage/aging/aging_model_builder.hpp>
#include <morphage/aging/face_from_skull.hpp>

#include "support/aging_population.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using namespace morphage_test;

TEST_CASE("faceFromSkull reconstructs a face from its skull and attributes", "[aging][skull]") {
  const std::string pop = writeAgingPopulation(dataPath("canonical_face.obj"), tmpPath("ffs_pop"), 30);
  AgingModelBuildOptions o;
  o.colorResolution = 8;
  buildAgingModel(pop, tmpPath("ffs_model"), o);
  const AgingModel m = AgingModel::load(tmpPath("ffs_model"));
  REQUIRE(m.hasSkull);
  CHECK(m.skullTemplate.vertices.rows() == 468);
  const TriangleMesh<double> face = readOBJ<double>(pop + "/meshes/p007.obj"), skull = readOBJ<double>(pop + "/skulls/p007.obj");
  const TriangleMesh<double> tmpl = readOBJ<double>(pop + "/template.obj");
  // The true attributes of p007 (attributes.npy row 7).
  const Eigen::MatrixXd Y = readNpyMatrix<double>(tmpPath("ffs_model/attributes.npy"));
  std::map<std::string, FaceFromSkullTarget> truth;
  truth["age"].value = Y(7, 0);
  truth["weight"].value = Y(7, 1);
  const FaceFromSkullResult r = faceFromSkull(m, skull, truth, 1.0);
  const double err = (r.face.vertices - face.vertices).rowwise().norm().mean();
  const double base = (tmpl.vertices - face.vertices).rowwise().norm().mean();
  INFO("error " << err << " cm, template " << base << " cm");
  CHECK(err < 0.3 * base);
  CHECK(std::abs(r.attributes.at("age") - Y(7, 0)) < 0.02 * m.attribute("age").range());
  CHECK(r.face.uvs.rows() == 468);
  // Skull only: no fit, alpha = alpha_0; a relative change moves that attribute and holds the other.
  const FaceFromSkullResult s0 = faceFromSkull(m, skull);
  CHECK(s0.alpha == s0.alpha0);
  std::map<std::string, FaceFromSkullTarget> heavier;
  heavier["weight"] = {10.0, true};
  const FaceFromSkullResult h = faceFromSkull(m, skull, heavier);
  CHECK(h.targets.at("weight") == Approx(h.before.at("weight") + 10));
  CHECK(std::abs(h.attributes.at("weight") - h.targets.at("weight")) <= 0.005 * m.attribute("weight").range());
  CHECK(std::abs(h.attributes.at("age") - h.before.at("age")) <= 0.005 * m.attribute("age").range());
  // Bad input.
  TriangleMesh<double> small = skull;
  small.vertices.conservativeResize(10, 3);
  CHECK_THROWS_WITH(faceFromSkull(m, small), Catch::Contains("10 vertices") && Catch::Contains("skull template"));
  std::map<std::string, FaceFromSkullTarget> unknown;
  unknown["height"].value = 170;
  CHECK_THROWS_WITH(faceFromSkull(m, skull, unknown), Catch::Contains("height"));
  CHECK_THROWS_AS(faceFromSkull(m, skull, {}, 0.0), InvalidArgument);
  // An unreachable target (identity held rigidly) throws rather than returning a wrong face.
  CHECK_THROWS_WITH(faceFromSkull(m, skull, heavier, 1.0, 1e12), Catch::Contains("did not converge"));
  // Reached targets meet the documented 0.5 % tolerance, at a tighter one too.
  const FaceFromSkullResult tight = faceFromSkull(m, skull, heavier, 1.0, 0.1, 0.001);
  CHECK(std::abs(tight.attributes.at("weight") - tight.targets.at("weight")) <= 0.001 * m.attribute("weight").range());
}
