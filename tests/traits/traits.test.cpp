// mesh_traits / image_traits: one detector per requirement, each false exactly when its piece
// is missing or has the wrong type; the C++20 concepts agree; the documentation anchors the
// static_assert messages cite exist in docs/adaptors.md.
#include <morphage/adaptors/eigen_mesh.hpp>
#include <morphage/adaptors/vector_mesh.hpp>
#include <morphage/geometry/triangle_mesh.hpp>
#include <morphage/image/image.hpp>
#include <morphage/traits/image_traits.hpp>
#include <morphage/traits/mesh_traits.hpp>

#include <array>
#include <cctype>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;

namespace {
struct Pts {
  std::vector<Eigen::Vector3d> p;
  std::vector<std::array<int, 3>> t;
};
// One type per requirement that is wrong; everything else is right.
struct Good : Pts {};
struct IntScalar : Pts {};
struct FloatIndex : Pts {};
struct NoNumVertices : Pts {};
struct NoNumFaces : Pts {};
struct Vertex2D : Pts {};
struct QuadFace : Pts {};
struct ReadOnly : Pts {};
struct Unadapted {};

struct Raster {
  std::vector<float> px;
  std::size_t w = 0, h = 0;
};
struct RGood : Raster {};
struct RNoPixel : Raster {};
struct RPointerPixel : Raster {};
struct RNoSize : Raster {};
struct RNoChannels : Raster {};
struct RNoStride : Raster {};
struct RWrongData : Raster {};
struct RReadOnly : Raster {};
}  // namespace

namespace morphage {
// Shared members of the mesh test specialisations.
#define TRAITS_TEST_COMMON(T)                                                                  \
  static std::size_t num_vertices(const T& m) { return m.p.size(); }                           \
  static std::size_t num_faces(const T& m) { return m.t.size(); }
template <>
struct mesh_traits<Good> {
  using scalar = double;
  using index = int;
  TRAITS_TEST_COMMON(Good)
  static Eigen::Vector3d vertex(const Good& m, std::size_t i) { return m.p[i]; }
  static std::array<int, 3> face(const Good& m, std::size_t f) { return m.t[f]; }
  static void set_vertex(Good& m, std::size_t i, const Eigen::Vector3d& q) { m.p[i] = q; }
};
template <>
struct mesh_traits<IntScalar> {
  using scalar = int;
  using index = int;
  TRAITS_TEST_COMMON(IntScalar)
  static std::array<int, 3> face(const IntScalar& m, std::size_t f) { return m.t[f]; }
};
template <>
struct mesh_traits<FloatIndex> {
  using scalar = double;
  using index = float;
  TRAITS_TEST_COMMON(FloatIndex)
  static Eigen::Vector3d vertex(const FloatIndex& m, std::size_t i) { return m.p[i]; }
};
template <>
struct mesh_traits<NoNumVertices> {
  using scalar = double;
  using index = int;
  static std::size_t num_faces(const NoNumVertices& m) { return m.t.size(); }
  static Eigen::Vector3d vertex(const NoNumVertices& m, std::size_t i) { return m.p[i]; }
  static std::array<int, 3> face(const NoNumVertices& m, std::size_t f) { return m.t[f]; }
};
template <>
struct mesh_traits<NoNumFaces> {
  using scalar = double;
  using index = int;
  static std::size_t num_vertices(const NoNumFaces& m) { return m.p.size(); }
  static Eigen::Vector3d vertex(const NoNumFaces& m, std::size_t i) { return m.p[i]; }
  static std::array<int, 3> face(const NoNumFaces& m, std::size_t f) { return m.t[f]; }
};
template <>
struct mesh_traits<Vertex2D> {
  using scalar = double;
  using index = int;
  TRAITS_TEST_COMMON(Vertex2D)
  static Eigen::Vector2d vertex(const Vertex2D& m, std::size_t i) { return m.p[i].head<2>(); }
  static std::array<int, 3> face(const Vertex2D& m, std::size_t f) { return m.t[f]; }
};
template <>
struct mesh_traits<QuadFace> {
  using scalar = double;
  using index = int;
  TRAITS_TEST_COMMON(QuadFace)
  static Eigen::Vector3d vertex(const QuadFace& m, std::size_t i) { return m.p[i]; }
  static std::array<int, 4> face(const QuadFace&, std::size_t) { return {0, 1, 2, 3}; }
};
template <>
struct mesh_traits<ReadOnly> {
  using scalar = double;
  using index = int;
  TRAITS_TEST_COMMON(ReadOnly)
  static Eigen::Vector3d vertex(const ReadOnly& m, std::size_t i) { return m.p[i]; }
  static std::array<int, 3> face(const ReadOnly& m, std::size_t f) { return m.t[f]; }
};
#undef TRAITS_TEST_COMMON

#define TRAITS_TEST_SIZES(T)                                              \
  static std::size_t width(const T& i) { return i.w; }                    \
  static std::size_t height(const T& i) { return i.h; }
template <>
struct image_traits<RGood> {
  using pixel = float;
  TRAITS_TEST_SIZES(RGood)
  static std::size_t channels(const RGood&) { return 1; }
  static std::size_t row_stride(const RGood& i) { return i.w; }
  static const float* data(const RGood& i) { return i.px.data(); }
  static float* mutable_data(RGood& i) { return i.px.data(); }
};
template <>
struct image_traits<RNoPixel> {
  TRAITS_TEST_SIZES(RNoPixel)
  static std::size_t channels(const RNoPixel&) { return 1; }
  static std::size_t row_stride(const RNoPixel& i) { return i.w; }
};
template <>
struct image_traits<RPointerPixel> {
  using pixel = float*;
  TRAITS_TEST_SIZES(RPointerPixel)
  static std::size_t channels(const RPointerPixel&) { return 1; }
  static std::size_t row_stride(const RPointerPixel& i) { return i.w; }
};
template <>
struct image_traits<RNoSize> {
  using pixel = float;
  static std::size_t width(const RNoSize& i) { return i.w; }
  static std::size_t channels(const RNoSize&) { return 1; }
  static std::size_t row_stride(const RNoSize& i) { return i.w; }
  static const float* data(const RNoSize& i) { return i.px.data(); }
};
template <>
struct image_traits<RNoChannels> {
  using pixel = float;
  TRAITS_TEST_SIZES(RNoChannels)
  static std::size_t row_stride(const RNoChannels& i) { return i.w; }
  static const float* data(const RNoChannels& i) { return i.px.data(); }
};
template <>
struct image_traits<RNoStride> {
  using pixel = float;
  TRAITS_TEST_SIZES(RNoStride)
  static std::size_t channels(const RNoStride&) { return 1; }
  static const float* data(const RNoStride& i) { return i.px.data(); }
};
template <>
struct image_traits<RWrongData> {
  using pixel = float;
  TRAITS_TEST_SIZES(RWrongData)
  static std::size_t channels(const RWrongData&) { return 1; }
  static std::size_t row_stride(const RWrongData& i) { return i.w; }
  static const double* data(const RWrongData&) { return nullptr; }  // wrong pixel type
};
template <>
struct image_traits<RReadOnly> {
  using pixel = float;
  TRAITS_TEST_SIZES(RReadOnly)
  static std::size_t channels(const RReadOnly&) { return 1; }
  static std::size_t row_stride(const RReadOnly& i) { return i.w; }
  static const float* data(const RReadOnly& i) { return i.px.data(); }
};
#undef TRAITS_TEST_SIZES
}  // namespace morphage

TEST_CASE("mesh_traits: each detector fails exactly for its own requirement", "[traits][mesh]") {
  STATIC_REQUIRE(is_mesh_v<Good>);
  STATIC_REQUIRE(is_mutable_mesh_v<Good>);

  STATIC_REQUIRE_FALSE(has_mesh_scalar<IntScalar>::value);
  STATIC_REQUIRE(has_mesh_index<IntScalar>::value);
  STATIC_REQUIRE_FALSE(has_vertex_access<IntScalar>::value);  // no vertex() at all
  STATIC_REQUIRE_FALSE(is_mesh_v<IntScalar>);

  STATIC_REQUIRE_FALSE(has_mesh_index<FloatIndex>::value);
  STATIC_REQUIRE(has_mesh_scalar<FloatIndex>::value);
  STATIC_REQUIRE(has_vertex_access<FloatIndex>::value);
  STATIC_REQUIRE_FALSE(has_face_access<FloatIndex>::value);

  STATIC_REQUIRE_FALSE(has_num_vertices<NoNumVertices>::value);
  STATIC_REQUIRE(has_num_faces<NoNumVertices>::value);
  STATIC_REQUIRE_FALSE(is_mesh_v<NoNumVertices>);
  STATIC_REQUIRE_FALSE(has_num_faces<NoNumFaces>::value);
  STATIC_REQUIRE(has_num_vertices<NoNumFaces>::value);
  STATIC_REQUIRE_FALSE(is_mesh_v<NoNumFaces>);

  STATIC_REQUIRE(has_face_access<Vertex2D>::value);
  STATIC_REQUIRE_FALSE(has_face_access<QuadFace>::value);
  STATIC_REQUIRE(has_vertex_access<QuadFace>::value);

  STATIC_REQUIRE(is_mesh_v<ReadOnly>);
  STATIC_REQUIRE_FALSE(has_set_vertex<ReadOnly>::value);
  STATIC_REQUIRE_FALSE(is_mutable_mesh_v<ReadOnly>);

  STATIC_REQUIRE_FALSE(detail::is_specialised<Unadapted>::value);
  STATIC_REQUIRE_FALSE(is_mesh_v<Unadapted>);
  STATIC_REQUIRE_FALSE(is_mesh_v<int>);
}

// Eigen's converting constructor is not size-checked, so the detector demands 3 entries.
TEST_CASE("mesh_traits: vertex() returning a 2D point is rejected", "[traits][mesh]") {
  CHECK_FALSE(has_vertex_access<Vertex2D>::value);
  CHECK_FALSE(is_mesh_v<Vertex2D>);
}

TEST_CASE("mesh_traits: the ready adaptors satisfy them", "[traits][mesh]") {
  STATIC_REQUIRE(is_mutable_mesh_v<TriangleMesh<float>>);
  STATIC_REQUIRE(is_mutable_mesh_v<TriangleMesh<double>>);
  STATIC_REQUIRE(is_mutable_mesh_v<VectorMesh<float>>);
  STATIC_REQUIRE(is_mutable_mesh_v<VectorMesh<double, std::uint64_t>>);
  STATIC_REQUIRE(is_mutable_mesh_v<EigenMeshView<Eigen::MatrixXd, Eigen::MatrixXi>>);
  STATIC_REQUIRE(is_mesh_v<EigenMeshView<const Eigen::MatrixXf, Eigen::MatrixXi>>);
  STATIC_REQUIRE_FALSE(is_mutable_mesh_v<EigenMeshView<const Eigen::MatrixXf, Eigen::MatrixXi>>);
  STATIC_REQUIRE(std::is_same<mesh_scalar_t<TriangleMesh<float>>, float>::value);
  STATIC_REQUIRE(std::is_same<mesh_index_t<TriangleMesh<float>>, std::int32_t>::value);
#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
  STATIC_REQUIRE(Mesh<TriangleMesh<double>>);
  STATIC_REQUIRE(MutableMesh<VectorMesh<float>>);
  STATIC_REQUIRE_FALSE(MutableMesh<ReadOnly>);
  STATIC_REQUIRE_FALSE(Mesh<Unadapted>);
  STATIC_REQUIRE(Mesh<ReadOnly>);
  STATIC_REQUIRE_FALSE(Mesh<QuadFace>);
#endif
}

TEST_CASE("mesh_traits: vertexMatrix and faceMatrix copy through the traits", "[traits][mesh]") {
  Good m;
  m.p = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  m.t = {{0, 1, 2}, {2, 1, 0}};
  const auto V = vertexMatrix(m);
  STATIC_REQUIRE(std::is_same<decltype(V)::Scalar, double>::value);
  STATIC_REQUIRE(int(decltype(V)::IsRowMajor) == 1);
  REQUIRE(V.rows() == 3);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) CHECK(V(i, k) == 3 * i + k);
  const auto F = faceMatrix(m);
  REQUIRE(F.rows() == 2);
  CHECK(F.row(1) == Eigen::RowVector3i(2, 1, 0));
  Good empty;
  CHECK(vertexMatrix(empty).rows() == 0);
  CHECK(faceMatrix(empty).rows() == 0);
}

TEST_CASE("image_traits: each detector fails exactly for its own requirement", "[traits][image]") {
  STATIC_REQUIRE(is_image_v<RGood>);
  STATIC_REQUIRE(is_mutable_image_v<RGood>);
  STATIC_REQUIRE_FALSE(has_image_pixel<RNoPixel>::value);
  STATIC_REQUIRE(has_image_width<RNoPixel>::value);
  STATIC_REQUIRE_FALSE(has_image_pixel<RPointerPixel>::value);  // must be arithmetic
  STATIC_REQUIRE(has_image_width<RNoSize>::value);
  STATIC_REQUIRE_FALSE(has_image_height<RNoSize>::value);
  STATIC_REQUIRE_FALSE(is_image_v<RNoSize>);
  STATIC_REQUIRE_FALSE(has_image_channels<RNoChannels>::value);
  STATIC_REQUIRE(has_image_row_stride<RNoChannels>::value);
  STATIC_REQUIRE_FALSE(has_image_row_stride<RNoStride>::value);
  STATIC_REQUIRE(has_image_channels<RNoStride>::value);
  STATIC_REQUIRE_FALSE(has_image_data<RWrongData>::value);
  STATIC_REQUIRE(has_image_row_stride<RWrongData>::value);
  STATIC_REQUIRE(is_image_v<RReadOnly>);
  STATIC_REQUIRE_FALSE(has_image_mutable_data<RReadOnly>::value);
  STATIC_REQUIRE_FALSE(is_mutable_image_v<RReadOnly>);
  STATIC_REQUIRE_FALSE(is_image_v<Unadapted>);
  STATIC_REQUIRE_FALSE(is_image_v<std::vector<float>>);
#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
  STATIC_REQUIRE(ImageLike<RGood>);
  STATIC_REQUIRE(MutableImageLike<Image<std::uint8_t>>);
  STATIC_REQUIRE_FALSE(MutableImageLike<RReadOnly>);
  STATIC_REQUIRE_FALSE(ImageLike<RNoStride>);
#endif

  RGood img;
  img.w = 3;
  img.h = 2;
  img.px = {1, 2, 3, 4, 5, 6};
  const auto v = makeView(img);
  CHECK(v.data() == img.px.data());
  CHECK(v(2, 1) == 6.0f);
}

TEST_CASE("every docs/adaptors.md anchor a diagnostic cites exists", "[traits][docs]") {
  // Collect "docs/adaptors.md#anchor" from the public headers that emit diagnostics.
  const std::string src = MORPHAGE_SOURCE_DIR;
  std::set<std::string> cited;
  const std::string ref = "docs/adaptors.md#";
  for (const char* h : {"include/morphage/traits/mesh_traits.hpp", "include/morphage/traits/image_traits.hpp",
                        "include/morphage/adaptors/eigen_mesh.hpp", "include/morphage/adaptors/vector_mesh.hpp",
                        "include/morphage/image/image.hpp"}) {
    std::ifstream in(src + "/" + h);
    REQUIRE(in.good());
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    for (auto at = text.find(ref); at != std::string::npos; at = text.find(ref, at + 1)) {
      auto end = at + ref.size();
      while (end < text.size() && (std::islower(static_cast<unsigned char>(text[end])) || text[end] == '-')) ++end;
      cited.insert(text.substr(at + ref.size(), end - at - ref.size()));
    }
  }
  // The static_asserts of check_mesh/check_image cite at least these.
  for (const char* a : {"mesh-traits", "mesh-scalar", "mesh-index", "mesh-num-vertices", "mesh-num-faces", "mesh-vertex",
                        "mesh-face", "mesh-set-vertex", "eigen-views", "image-traits", "image-pixel", "image-size",
                        "image-channels", "image-stride", "image-data", "image-mutable-data"})
    CHECK(cited.count(a) == 1);

  std::ifstream doc(src + "/docs/adaptors.md");
  REQUIRE(doc.good());
  std::stringstream ds;
  ds << doc.rdbuf();
  const std::string text = ds.str();
  for (const auto& a : cited) {
    INFO("anchor " << a);
    CHECK(text.find("<a id=\"" + a + "\"></a>") != std::string::npos);
  }
}
