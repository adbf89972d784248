// Face and vertex normals: outward on a sphere, angle weighting independent of the
// tessellation, and never NaN (degenerate faces skipped, isolated vertices reported).
#include <morphage/adaptors/vector_mesh.hpp>
#include <morphage/geometry/normals.hpp>

#include <Eigen/Geometry>  // normals.hpp uses cross() without including it

#include <algorithm>
#include <vector>

#include "geometry/geometry_support.hpp"
#include "geometry/shapes.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using morphage_test::cube;
using morphage_test::V3;

TEST_CASE("faceNormals and vertexNormals on a sphere point outwards", "[geometry][normals]") {
  const auto m = morphage_test::uvSphere<double>(24, 48);
  const auto FN = faceNormals(m);
  REQUIRE(FN.rows() == Eigen::Index(m.numFaces()));
  for (Eigen::Index f = 0; f < FN.rows(); ++f) {
    const Eigen::Vector3d c =
        (m.vertices.row(m.faces(f, 0)) + m.vertices.row(m.faces(f, 1)) + m.vertices.row(m.faces(f, 2))).transpose() / 3;
    REQUIRE(FN.row(f).norm() == Approx(1.0));
    REQUIRE(FN.row(f).dot(c.normalized()) > 0.99);
  }
  for (auto w : {NormalWeighting::Uniform, NormalWeighting::Area, NormalWeighting::Angle}) {
    std::vector<std::int32_t> none;
    const auto N = vertexNormals(m, w, &none);
    CHECK(none.empty());
    double worst = 1;
    for (Eigen::Index i = 0; i < N.rows(); ++i) worst = std::min(worst, N.row(i).dot(m.vertices.row(i).normalized()));
    CHECK(worst > 0.999);
  }
}

TEST_CASE("Angle weighting is tessellation-independent at a cube corner, area weighting is not",
          "[geometry][normals]") {
  const auto m = cube();
  const Eigen::Vector3d diag = Eigen::Vector3d::Ones().normalized();
  const auto NA = vertexNormals(m, NormalWeighting::Angle);
  const auto NR = vertexNormals(m, NormalWeighting::Area);
  // Vertex 7 = (1,1,1): each incident square meets it with a total angle of 90 degrees, but
  // the number of triangles (and their area) per square differs with the diagonal.
  CHECK((NA.row(7).transpose() - diag).norm() < 1e-12);
  CHECK((NA.row(0).transpose() + diag).norm() < 1e-12);
  int biased = 0;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d expect = (m.vertices.row(i).transpose() - Eigen::Vector3d::Constant(0.5)).normalized();
    CHECK((NA.row(i).transpose() - expect).norm() < 1e-12);
    biased += (NR.row(i).transpose() - expect).norm() > 1e-3 ? 1 : 0;
  }
  CHECK(biased > 0);
}

TEMPLATE_TEST_CASE("Normals never produce NaN: degenerate faces skipped, isolated vertices reported",
                   "[geometry][normals]", float, double) {
  using S = TestType;
  VectorMesh<S> m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}, {1e-30f, 0, 0}};
  m.triangles = {{0, 1, 2}, {4, 5, 6}, {0, 1, 1}, {0, 7, 2}};  // a good face, collinear, repeated, tiny
  const auto FN = faceNormals(m);
  REQUIRE(FN.allFinite());
  CHECK((FN.row(0).transpose() - V3<S>(0, 0, 1)).norm() < 1e-6);
  CHECK(FN.row(1).isZero());
  CHECK(FN.row(2).isZero());
  for (auto w : {NormalWeighting::Uniform, NormalWeighting::Area, NormalWeighting::Angle}) {
    std::vector<std::int32_t> isolated;
    const auto N = vertexNormals(m, w, &isolated);
    REQUIRE(N.allFinite());
    // 3 is unreferenced; 4, 5, 6 only touch a collinear face.
    std::vector<std::int32_t> expect = {3, 4, 5, 6};
    if (FN.row(3).isZero()) expect.push_back(7);  // in float the tiny face underflows
    CHECK(isolated == expect);
    for (int i : {0, 1, 2}) CHECK((N.row(i).transpose() - V3<S>(0, 0, 1)).norm() < 1e-5);
    for (int i : isolated) CHECK(N.row(i).isZero());
  }
}
