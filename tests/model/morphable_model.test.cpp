// MorphableModel: meshes to a shape and colour model and back; the mean mesh; mismatched meshes
// are rejected.
#include <morphage/core/error.hpp>
#include <morphage/geometry/triangle_mesh.hpp>
#include <morphage/model/morphable_model.hpp>

#include <vector>

#include "model/model_support.hpp"
#include "support/test_support.hpp"

using modeltest::Random;

TEST_CASE("MorphableModel: meshes to model and back", "[model][morphable]") {
  Random rng(4);
  std::vector<morphage::TriangleMesh<double>> meshes(6);
  for (auto& mesh : meshes) {
    mesh.vertices.resize(5, 3);
    mesh.colors.resize(5, 3);
    for (int v = 0; v < 5; ++v)
      for (int c = 0; c < 3; ++c) {
        mesh.vertices(v, c) = v + c + 0.3 * rng.normal();
        mesh.colors(v, c) = 0.5 + 0.1 * rng.normal();
      }
    mesh.faces.resize(3, 3);
    mesh.faces << 0, 1, 2, 0, 2, 3, 0, 3, 4;
  }
  const auto mm = morphage::MorphableModel<double>::build(meshes);
  REQUIRE(mm.hasColor());
  REQUIRE(mm.numVertices() == 5);
  const auto alpha = mm.shapeCoefficients(meshes[2]);
  const auto beta = mm.colorCoefficients(meshes[2]);
  const auto back = mm.instance(alpha, beta);
  CHECK(back.vertices.isApprox(meshes[2].vertices, 1e-10));
  CHECK(back.colors.isApprox(meshes[2].colors, 1e-10));
  CHECK(back.faces == meshes[0].faces);
  Eigen::MatrixXd meanV = Eigen::MatrixXd::Zero(5, 3);
  for (const auto& m : meshes) meanV += m.vertices / 6.0;
  CHECK(mm.mean().vertices.isApprox(meanV, 1e-12));
  meshes[1].vertices.conservativeResize(4, 3);
  CHECK_THROWS_AS(morphage::MorphableModel<double>::build(meshes), morphage::InvalidArgument);
}
