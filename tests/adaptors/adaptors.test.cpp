// The ready mesh adaptors: EigenMeshView (libigl V/F), VectorMesh and TriangleMesh.
#include <morphage/adaptors/eigen_mesh.hpp>
#include <morphage/adaptors/vector_mesh.hpp>
#include <morphage/geometry/triangle_mesh.hpp>

#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;

namespace {

// Detects whether makeEigenMeshView accepts arguments of these value categories.
template <class V, class F, class = void>
struct can_make_view : std::false_type {};
template <class V, class F>
struct can_make_view<V, F, std::void_t<decltype(makeEigenMeshView(std::declval<V>(), std::declval<F>()))>>
    : std::true_type {};

// A triangle strip over a 3 x 2 grid: 6 vertices, 4 triangles.
void grid(Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  V.resize(6, 3);
  for (int i = 0; i < 6; ++i) V.row(i) << i % 3, i / 3, 0.1 * i;
  F.resize(4, 3);
  F << 0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4;
}

}  // namespace

TEST_CASE("EigenMeshView: reads and writes through the caller's matrices", "[adaptors][eigen]") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  grid(V, F);
  auto view = makeEigenMeshView(V, F);
  using tr = mesh_traits<decltype(view)>;
  STATIC_REQUIRE(std::is_same<tr::scalar, double>::value);
  STATIC_REQUIRE(std::is_same<tr::index, int>::value);
  CHECK(&view.V() == &V);  // a view, not a copy
  CHECK(&view.F() == &F);
  CHECK(tr::num_vertices(view) == 6);
  CHECK(tr::num_faces(view) == 4);
  CHECK(tr::vertex(view, 4) == Eigen::Vector3d(1, 1, 0.4));
  CHECK(tr::face(view, 3) == std::array<int, 3>{1, 5, 4});

  tr::set_vertex(view, 2, Eigen::Vector3d(-1, -2, -3));
  CHECK(V.row(2) == Eigen::RowVector3d(-1, -2, -3));
  V(5, 2) = 42;  // and the view sees later changes of V
  CHECK(tr::vertex(view, 5).z() == 42);
  CHECK(vertexMatrix(view) == V);
  CHECK(faceMatrix(view) == F);
}

TEST_CASE("EigenMeshView: row-major and fixed-width matrices", "[adaptors][eigen]") {
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> V(3, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Eigen::Matrix<std::uint32_t, Eigen::Dynamic, 3> F(1, 3);
  F << 0, 1, 2;
  auto view = makeEigenMeshView(V, F);
  using tr = mesh_traits<decltype(view)>;
  STATIC_REQUIRE(std::is_same<tr::scalar, float>::value);
  STATIC_REQUIRE(std::is_same<tr::index, std::uint32_t>::value);
  STATIC_REQUIRE(is_mutable_mesh_v<decltype(view)>);
  tr::set_vertex(view, 1, Eigen::Vector3f(2, 3, 4));
  CHECK(V(1, 0) == 2.0f);
  CHECK(V.data()[3] == 2.0f);  // row-major storage: row 1 starts at element 3
  CHECK(V.data()[5] == 4.0f);
  CHECK(tr::face(view, 0) == std::array<std::uint32_t, 3>{0, 1, 2});
}

TEST_CASE("EigenMeshView: const V is read-only", "[adaptors][eigen]") {
  Eigen::MatrixXd V0;
  Eigen::MatrixXi F;
  grid(V0, F);
  const Eigen::MatrixXd V = V0;
  auto view = makeEigenMeshView(V, F);
  STATIC_REQUIRE(is_mesh_v<decltype(view)>);
  STATIC_REQUIRE_FALSE(is_mutable_mesh_v<decltype(view)>);
  STATIC_REQUIRE(std::is_same<mesh_scalar_t<decltype(view)>, double>::value);
  CHECK(vertexMatrix(view) == V);
}

TEST_CASE("EigenMeshView: dynamic-width matrices must have 3 columns", "[adaptors][eigen]") {
  Eigen::MatrixXd V(4, 2);
  V.setZero();
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, 2;
  CHECK_THROWS_MATCHES(makeEigenMeshView(V, F), InvalidArgument,
                       Catch::Matchers::Message("EigenMeshView: V has 2 columns, expected 3"));
  Eigen::MatrixXd V3(4, 3);
  V3.setZero();
  Eigen::MatrixXi F4(1, 4);
  F4.setZero();
  CHECK_THROWS_MATCHES(makeEigenMeshView(V3, F4), InvalidArgument,
                       Catch::Matchers::Message("EigenMeshView: F has 4 columns, expected 3"));
}

TEST_CASE("EigenMeshView: temporaries are rejected at compile time", "[adaptors][eigen]") {
  // tests/compile_fail/eigen_view_temporary.cpp checks the diagnostic; these check the overload
  // set itself, so a later change cannot quietly re-admit dangling views.
  using View = EigenMeshView<Eigen::MatrixXd, Eigen::MatrixXi>;
  STATIC_REQUIRE(std::is_constructible<View, Eigen::MatrixXd&, const Eigen::MatrixXi&>::value);
  STATIC_REQUIRE_FALSE(std::is_constructible<View, Eigen::MatrixXd&&, const Eigen::MatrixXi&>::value);
  STATIC_REQUIRE_FALSE(std::is_constructible<View, Eigen::MatrixXd&, Eigen::MatrixXi&&>::value);
  STATIC_REQUIRE(can_make_view<Eigen::MatrixXd&, Eigen::MatrixXi&>::value);
  STATIC_REQUIRE(can_make_view<const Eigen::MatrixXd&, const Eigen::MatrixXi&>::value);
  STATIC_REQUIRE_FALSE(can_make_view<Eigen::MatrixXd, Eigen::MatrixXi&>::value);
}

// Regression: a temporary would dangle / a 2-D vertex would pass is_convertible.
TEST_CASE("EigenMeshView: makeEigenMeshView rejects a temporary F", "[adaptors][eigen]") {
  CHECK_FALSE(can_make_view<Eigen::MatrixXd&, Eigen::MatrixXi>::value);
}

TEST_CASE("VectorMesh: points and index triples", "[adaptors][vector]") {
  VectorMesh<double> m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  using tr = mesh_traits<VectorMesh<double>>;
  STATIC_REQUIRE(std::is_same<tr::index, std::uint32_t>::value);
  STATIC_REQUIRE(is_mutable_mesh_v<VectorMesh<double>>);
  CHECK(tr::num_vertices(m) == 4);
  CHECK(tr::num_faces(m) == 4);
  CHECK(tr::vertex(m, 3) == Eigen::Vector3d(0, 0, 1));
  CHECK(tr::face(m, 1) == std::array<std::uint32_t, 3>{0, 1, 3});
  tr::set_vertex(m, 3, Eigen::Vector3d(0.5, 0.25, 2));
  CHECK(m.points[3] == std::array<double, 3>{0.5, 0.25, 2});
  const auto V = vertexMatrix(m);
  CHECK(V.rows() == 4);
  CHECK(V(3, 2) == 2.0);
  const auto F = faceMatrix(m);
  CHECK(F(3, 0) == 1);
  CHECK(F(3, 2) == 3);

  VectorMesh<float, std::int16_t> small;
  small.points = {{1.5f, 2.5f, 3.5f}};
  STATIC_REQUIRE(std::is_same<mesh_scalar_t<decltype(small)>, float>::value);
  STATIC_REQUIRE(std::is_same<mesh_index_t<decltype(small)>, std::int16_t>::value);
  CHECK(vertexMatrix(small).row(0) == Eigen::RowVector3f(1.5f, 2.5f, 3.5f));
  CHECK(faceMatrix(small).rows() == 0);
}

TEMPLATE_TEST_CASE("TriangleMesh: traits, validation, cast", "[adaptors][triangle_mesh]", float, double) {
  TriangleMesh<TestType> m;
  m.vertices.resize(4, 3);
  m.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 0, 2, 3;
  using tr = mesh_traits<TriangleMesh<TestType>>;
  STATIC_REQUIRE(std::is_same<typename tr::scalar, TestType>::value);
  STATIC_REQUIRE(is_mutable_mesh_v<TriangleMesh<TestType>>);
  CHECK(tr::num_vertices(m) == 4);
  CHECK(tr::face(m, 1) == std::array<std::int32_t, 3>{0, 2, 3});
  CHECK_NOTHROW(m.validate());
  CHECK_FALSE(m.hasUVs());
  CHECK_FALSE(m.hasColors());

  m.uvs.resize(4, 2);
  m.uvs.setConstant(TestType(0.5));
  CHECK(m.hasPerVertexUVs());
  m.colors.resize(3, 3);  // one short
  m.colors.setZero();
  CHECK_FALSE(m.hasColors());
  CHECK_THROWS_MATCHES(m.validate("head"), InvalidArgument, Catch::Matchers::Message("head: 3 colors for 4 vertices"));
  m.colors.resize(0, 3);

  m.faces(1, 2) = 4;
  CHECK_THROWS_MATCHES(m.validate(), InvalidArgument,
                       Catch::Matchers::Message("TriangleMesh: face 1 corner 2 references vertex 4, expected 0..3 (4 vertices)"));
  m.faces(1, 2) = 3;
  m.vertices(2, 1) = std::numeric_limits<TestType>::infinity();
  CHECK_THROWS_AS(m.validate(), InvalidArgument);
  m.vertices(2, 1) = 1;

  // Per-corner UVs (a seam): uvFaces must match faces and index uvs.
  m.uvs.resize(5, 2);
  m.uvs.setZero();
  m.uvFaces.resize(2, 3);
  m.uvFaces << 0, 1, 2, 0, 2, 4;
  CHECK_NOTHROW(m.validate());
  CHECK_FALSE(m.hasPerVertexUVs());
  m.uvFaces(0, 0) = 5;
  CHECK_THROWS_MATCHES(m.validate(), InvalidArgument,
                       Catch::Matchers::Message("TriangleMesh: uv face 0 corner 0 references uv 5, expected 0..4 (5 uvs)"));
  m.uvFaces(0, 0) = 0;

  const auto other = m.template cast<std::conditional_t<std::is_same<TestType, float>::value, double, float>>();
  CHECK(other.vertices.template cast<TestType>() == m.vertices);
  CHECK(other.faces == m.faces);
  CHECK(other.uvFaces == m.uvFaces);
}
