// The generic adaptor conformance test (mesh_conformance.hpp, image_conformance.hpp) run on the
// library's ready adaptors, and proof that it catches broken adaptors.
#include "conformance/image_conformance.hpp"
#include "conformance/mesh_conformance.hpp"

#include <morphage/adaptors/eigen_mesh.hpp>
#include <morphage/adaptors/vector_mesh.hpp>
#include <morphage/geometry/triangle_mesh.hpp>
#include <morphage/image/image.hpp>

#include <cstdint>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;
using morphage::conformance::checkImageAdaptor;
using morphage::conformance::checkMeshAdaptor;
using morphage::conformance::checkMutableImageAdaptor;
using morphage::conformance::checkMutableMeshAdaptor;
using morphage::conformance::imageAdaptorProblems;
using morphage::conformance::meshAdaptorProblems;
using morphage::conformance::mutableImageAdaptorProblems;
using morphage::conformance::mutableMeshAdaptorProblems;

namespace {

// A unit octahedron: 6 vertices, 8 outward counter-clockwise triangles.
const double kOctaV[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
const int kOctaF[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};

template <class MatV, class MatF>
void fillOctahedron(MatV& V, MatF& F) {
  V.resize(6, 3);
  F.resize(8, 3);
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < 3; ++k) V(i, k) = typename MatV::Scalar(kOctaV[i][k] * (1 + 0.25 * i));
  for (int f = 0; f < 8; ++f)
    for (int k = 0; k < 3; ++k) F(f, k) = typename MatF::Scalar(kOctaF[f][k]);
}

template <class S>
TriangleMesh<S> octahedron() {
  TriangleMesh<S> m;
  fillOctahedron(m.vertices, m.faces);
  return m;
}

template <class S, class I>
VectorMesh<S, I> vectorOctahedron() {
  VectorMesh<S, I> m;
  for (const auto& p : kOctaV) m.points.push_back({S(p[0]), S(p[1]), S(p[2])});
  for (const auto& t : kOctaF) m.triangles.push_back({I(t[0]), I(t[1]), I(t[2])});
  return m;
}

}  // namespace

TEMPLATE_TEST_CASE("conformance: TriangleMesh", "[conformance][mesh]", float, double) {
  auto m = octahedron<TestType>();
  checkMeshAdaptor(m, 6, 8);
  checkMutableMeshAdaptor(m, 6, 8);
  CHECK(m.vertices == octahedron<TestType>().vertices);  // the round trip restored the mesh

  TriangleMesh<TestType> empty;
  checkMeshAdaptor(empty, 0, 0);
}

TEST_CASE("conformance: EigenMeshView over column- and row-major V", "[conformance][mesh]") {
  SECTION("column-major MatrixXd, MatrixXi") {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    fillOctahedron(V, F);
    auto view = makeEigenMeshView(V, F);
    checkMutableMeshAdaptor(view, 6, 8);
  }
  SECTION("row-major float V, 64-bit row-major F") {
    Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> V;
    Eigen::Matrix<std::int64_t, Eigen::Dynamic, 3, Eigen::RowMajor> F;
    fillOctahedron(V, F);
    auto view = makeEigenMeshView(V, F);
    checkMutableMeshAdaptor(view, 6, 8);
  }
  SECTION("const V is a read-only mesh") {
    Eigen::MatrixXd V0;
    Eigen::MatrixXi F;
    fillOctahedron(V0, F);
    const Eigen::MatrixXd V = V0;
    auto view = makeEigenMeshView(V, F);
    STATIC_REQUIRE(is_mesh_v<decltype(view)>);
    STATIC_REQUIRE_FALSE(is_mutable_mesh_v<decltype(view)>);
    checkMeshAdaptor(view, 6, 8);
  }
  SECTION("Eigen::Map over a caller's buffer (zero copy, writes land in the buffer)") {
    std::vector<double> xyz;
    for (const auto& p : kOctaV) xyz.insert(xyz.end(), p, p + 3);
    std::vector<int> tri;
    for (const auto& t : kOctaF) tri.insert(tri.end(), t, t + 3);
    using MapV = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>;
    using MapF = Eigen::Map<const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>>;
    MapV V(xyz.data(), 6, 3);
    MapF F(tri.data(), 8, 3);
    auto view = makeEigenMeshView(V, F);
    checkMutableMeshAdaptor(view, 6, 8);
    mesh_traits<decltype(view)>::set_vertex(view, 2, Eigen::Vector3d(7, 8, 9));
    CHECK(xyz[6] == 7.0);
    CHECK(xyz[8] == 9.0);
  }
}

TEMPLATE_TEST_CASE("conformance: VectorMesh", "[conformance][mesh]", float, double) {
  auto m32 = vectorOctahedron<TestType, std::uint32_t>();
  checkMutableMeshAdaptor(m32, 6, 8);
  auto mi = vectorOctahedron<TestType, int>();
  checkMutableMeshAdaptor(mi, 6, 8);
  auto m16 = vectorOctahedron<TestType, std::uint16_t>();
  checkMeshAdaptor(m16, 6, 8);
}

TEST_CASE("conformance: a large mesh is sampled, not skipped", "[conformance][mesh]") {
  // 20000 vertices: the vertex checks sample 4096 of them; faces are all checked, so a single
  // bad index in the middle is still found.
  VectorMesh<double, std::uint32_t> m;
  for (std::uint32_t i = 0; i < 20000; ++i) m.points.push_back({double(i), double(i % 7), 0.5});
  for (std::uint32_t i = 0; i + 2 < 20000; ++i) m.triangles.push_back({i, i + 1, i + 2});
  CHECK(meshAdaptorProblems(m, 20000, 19998).empty());
  m.triangles[12345][1] = 20000;
  const auto p = meshAdaptorProblems(m, 20000, 19998);
  REQUIRE(p.size() == 1);
  CHECK_THAT(p[0], Catch::Contains("face(12345) corner 1 = 20000 is outside [0, 20000)"));
}

// --- broken adaptors: the conformance test must reject them -----------------------------------
namespace {
struct OffByOneMesh {  // num_faces lies, and face indices are 1-based
  std::vector<Eigen::Vector3d> p;
  std::vector<std::array<int, 3>> t;
};
struct NoOpWriteMesh {  // set_vertex silently ignores the write
  std::vector<Eigen::Vector3f> p;
  std::vector<std::array<unsigned, 3>> t;
};
struct SwappedRowImage {  // stride in bytes instead of elements for a float image
  std::vector<float> px;
  std::size_t w, h;
};
struct ShiftedImage {  // data() skips the first element, mutable_data() does not
  std::vector<std::uint8_t> px;
  std::size_t w, h;
};
}  // namespace

namespace morphage {
template <>
struct mesh_traits<OffByOneMesh> {
  using scalar = double;
  using index = int;
  static std::size_t num_vertices(const OffByOneMesh& m) { return m.p.size(); }
  static std::size_t num_faces(const OffByOneMesh& m) { return m.t.size() + 1; }  // bug
  static Eigen::Vector3d vertex(const OffByOneMesh& m, std::size_t i) { return m.p[i]; }
  static std::array<int, 3> face(const OffByOneMesh& m, std::size_t f) {
    const auto& t = m.t[f % m.t.size()];
    return {t[0] + 1, t[1] + 1, t[2] + 1};  // bug: 1-based like OBJ
  }
};
template <>
struct mesh_traits<NoOpWriteMesh> {
  using scalar = float;
  using index = unsigned;
  static std::size_t num_vertices(const NoOpWriteMesh& m) { return m.p.size(); }
  static std::size_t num_faces(const NoOpWriteMesh& m) { return m.t.size(); }
  static Eigen::Vector3f vertex(const NoOpWriteMesh& m, std::size_t i) { return m.p[i]; }
  static std::array<unsigned, 3> face(const NoOpWriteMesh& m, std::size_t f) { return m.t[f]; }
  static void set_vertex(NoOpWriteMesh&, std::size_t, const Eigen::Vector3f&) {}  // bug
};
template <>
struct image_traits<SwappedRowImage> {
  using pixel = float;
  static std::size_t width(const SwappedRowImage& i) { return i.w; }
  static std::size_t height(const SwappedRowImage& i) { return i.h; }
  static std::size_t channels(const SwappedRowImage&) { return 1; }
  static std::size_t row_stride(const SwappedRowImage& i) { return i.w * sizeof(float); }  // bug
  static const float* data(const SwappedRowImage& i) { return i.px.data(); }
};
template <>
struct image_traits<ShiftedImage> {
  using pixel = std::uint8_t;
  static std::size_t width(const ShiftedImage& i) { return i.w; }
  static std::size_t height(const ShiftedImage& i) { return i.h; }
  static std::size_t channels(const ShiftedImage&) { return 1; }
  static std::size_t row_stride(const ShiftedImage& i) { return i.w; }
  static const std::uint8_t* data(const ShiftedImage& i) { return i.px.data() + 1; }  // bug
  static std::uint8_t* mutable_data(ShiftedImage& i) { return i.px.data(); }
};
}  // namespace morphage

TEST_CASE("conformance: broken mesh adaptors are reported", "[conformance][mesh]") {
  SECTION("wrong count and 1-based indices") {
    OffByOneMesh m;
    for (const auto& p : kOctaV) m.p.emplace_back(p[0], p[1], p[2]);
    for (const auto& t : kOctaF) m.t.push_back({t[0], t[1], t[2]});
    const auto problems = meshAdaptorProblems(m, 6, 8);
    REQUIRE(problems.size() >= 2);
    CHECK_THAT(problems[0], Catch::Contains("num_faces() = 9, expected 8"));
    bool indexProblem = false;
    for (const auto& s : problems) indexProblem |= s.find("is outside [0, 6)") != std::string::npos;
    CHECK(indexProblem);
  }
  SECTION("expected counts are checked") {
    auto m = octahedron<double>();
    const auto problems = meshAdaptorProblems(m, 7, 8);
    REQUIRE(problems.size() == 1);
    CHECK_THAT(problems[0], Catch::Contains("num_vertices() = 6, expected 7"));
  }
  SECTION("set_vertex that does not write") {
    NoOpWriteMesh m;
    for (const auto& p : kOctaV) m.p.emplace_back(float(p[0]), float(p[1]), float(p[2]));
    for (const auto& t : kOctaF) m.t.push_back({unsigned(t[0]), unsigned(t[1]), unsigned(t[2])});
    CHECK(meshAdaptorProblems(m, 6, 8).empty());  // reads are fine
    const auto problems = mutableMeshAdaptorProblems(m, 6, 8);
    REQUIRE_FALSE(problems.empty());
    CHECK_THAT(problems[0], Catch::Contains("set_vertex(0, (0.25, -0.5, 0.125)) reads back (1, 0, 0)"));
  }
  SECTION("non-finite vertices") {
    auto m = octahedron<float>();
    m.vertices(3, 1) = std::numeric_limits<float>::quiet_NaN();
    const auto problems = meshAdaptorProblems(m, 6, 8);
    REQUIRE(problems.size() == 1);
    CHECK_THAT(problems[0], Catch::Contains("vertex(3)") && Catch::Contains("not finite"));
  }
}

TEST_CASE("conformance: broken image adaptors are reported", "[conformance][image]") {
  SECTION("stride in bytes") {
    // The stride is plausible (>= width), so only the pixel comparison exposes it. (The buffer
    // is made big enough for the bad stride so that the test itself stays in bounds.)
    SwappedRowImage big{std::vector<float>(4 * 4 * 3, 0.0f), 4, 3};
    for (std::size_t i = 0; i < big.px.size(); ++i) big.px[i] = float(i);
    const auto problems = imageAdaptorProblems(big, 4, 3, 1, [&](std::size_t x, std::size_t y, std::size_t) {
      return big.px[y * 4 + x];  // the type's own (tightly packed) addressing
    });
    REQUIRE_FALSE(problems.empty());
    CHECK_THAT(problems[0], Catch::Contains("pixel (0, 1) channel 0 = 16 through image_traits, 4 through the type's accessor"));
  }
  SECTION("data() and mutable_data() disagree") {
    ShiftedImage img{std::vector<std::uint8_t>(3 * 2 + 1, 9), 3, 2};
    CHECK(imageAdaptorProblems(img, 3, 2, 1).empty());
    const auto problems = mutableImageAdaptorProblems(img, 3, 2, 1);
    REQUIRE(problems.size() == 1);
    CHECK_THAT(problems[0], Catch::Contains("different buffers"));
  }
  SECTION("wrong sizes") {
    Image<float> img(5, 4, 2);
    const auto problems = imageAdaptorProblems(img, 4, 5, 2);
    REQUIRE(problems.size() == 2);
    CHECK_THAT(problems[0], Catch::Contains("width() = 5, expected 4"));
    CHECK_THAT(problems[1], Catch::Contains("height() = 4, expected 5"));
  }
}

TEMPLATE_TEST_CASE("conformance: Image", "[conformance][image]", std::uint8_t, std::uint16_t, float, double) {
  Image<TestType> img(7, 5, 3);
  for (std::size_t y = 0; y < 5; ++y)
    for (std::size_t x = 0; x < 7; ++x)
      for (std::size_t c = 0; c < 3; ++c) img(x, y, c) = TestType(x + 10 * y + 3 * c);
  auto ref = [&](std::size_t x, std::size_t y, std::size_t c) { return img.at(x, y, c); };
  checkImageAdaptor(img, 7, 5, 3, ref);
  checkMutableImageAdaptor(img, 7, 5, 3, ref);
  CHECK(img(0, 0, 0) == TestType(0));  // restored
  CHECK(img(6, 4, 2) == TestType(6 + 40 + 6));

  Image<TestType> gray(1, 1, 1, TestType(1));
  checkMutableImageAdaptor(gray, 1, 1, 1);
  Image<TestType> empty;
  checkImageAdaptor(empty, 0, 0, 1);
}

TEMPLATE_TEST_CASE("conformance: ImageView sub-rectangle with padding", "[conformance][image]", std::uint8_t, float) {
  // A 4x3 RGBA window at (2, 1) of a 9x6 RGBA buffer whose rows are padded to 40 elements.
  const std::size_t stride = 40;
  std::vector<TestType> buf(stride * 6, TestType(0));
  for (std::size_t i = 0; i < buf.size(); ++i) buf[i] = TestType(i % 251);
  ImageView<TestType> sub(buf.data() + 1 * stride + 2 * 4, 4, 3, 4, stride);
  auto ref = [&](std::size_t x, std::size_t y, std::size_t c) { return buf[(y + 1) * stride + (x + 2) * 4 + c]; };
  checkImageAdaptor(sub, 4, 3, 4, ref);
  checkMutableImageAdaptor(sub, 4, 3, 4, ref);

  const ImageView<const TestType> csub = sub;
  STATIC_REQUIRE(is_image_v<ImageView<const TestType>>);
  STATIC_REQUIRE_FALSE(is_mutable_image_v<ImageView<const TestType>>);
  checkImageAdaptor(csub, 4, 3, 4, ref);
}
