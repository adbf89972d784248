// The worked example of docs/adaptors.md, compiled and run: a user's own mesh and image types
// adapted with mesh_traits / image_traits and checked with the conformance test. Keep this file
// and the documentation in step.
#include "conformance/image_conformance.hpp"
#include "conformance/mesh_conformance.hpp"

#include <morphage/image/image.hpp>
#include <morphage/traits/image_traits.hpp>
#include <morphage/traits/mesh_traits.hpp>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

#include "support/test_support.hpp"

// --- the user's types (untouched by morphage) --------------------------------------------------
namespace app {
/// Flat arrays, as a C API or a GPU buffer hands them over.
struct MyMesh {
  std::vector<float> xyz;           // 3 floats per vertex
  std::vector<unsigned> triangles;  // 3 indices per triangle
};
/// An RGBA8 framebuffer whose rows are `pitch` bytes apart (pitch >= 4 * width).
struct Framebuffer {
  std::size_t width = 0, height = 0, pitch = 0;
  std::vector<std::uint8_t> bytes;
  std::uint8_t get(std::size_t x, std::size_t y, std::size_t c) const { return bytes[y * pitch + 4 * x + c]; }
};
}  // namespace app

// --- the adaptation: specialisations in namespace morphage ---------------------------------------
namespace morphage {
template <>
struct mesh_traits<app::MyMesh> {
  using scalar = float;
  using index = unsigned;
  static std::size_t num_vertices(const app::MyMesh& m) { return m.xyz.size() / 3; }
  static std::size_t num_faces(const app::MyMesh& m) { return m.triangles.size() / 3; }
  static Eigen::Vector3f vertex(const app::MyMesh& m, std::size_t i) {
    return {m.xyz[3 * i], m.xyz[3 * i + 1], m.xyz[3 * i + 2]};
  }
  static std::array<unsigned, 3> face(const app::MyMesh& m, std::size_t f) {
    return {m.triangles[3 * f], m.triangles[3 * f + 1], m.triangles[3 * f + 2]};
  }
  // Optional: lets algorithms move vertices (registration, smoothing).
  static void set_vertex(app::MyMesh& m, std::size_t i, const Eigen::Vector3f& p) {
    m.xyz[3 * i] = p.x();
    m.xyz[3 * i + 1] = p.y();
    m.xyz[3 * i + 2] = p.z();
  }
  // Optional: a zero-copy #V by 3 view of the positions.
  static Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>> vertex_matrix(const app::MyMesh& m) {
    return {m.xyz.data(), Eigen::Index(m.xyz.size() / 3), 3};
  }
};

template <>
struct image_traits<app::Framebuffer> {
  using pixel = std::uint8_t;
  static std::size_t width(const app::Framebuffer& f) { return f.width; }
  static std::size_t height(const app::Framebuffer& f) { return f.height; }
  static std::size_t channels(const app::Framebuffer&) { return 4; }
  static std::size_t row_stride(const app::Framebuffer& f) { return f.pitch; }  // in pixel elements (bytes)
  static const std::uint8_t* data(const app::Framebuffer& f) { return f.bytes.data(); }
  static std::uint8_t* mutable_data(app::Framebuffer& f) { return f.bytes.data(); }
};
}  // namespace morphage

// --- the conformance test run on them ------------------------------------------------------------
TEST_CASE("user types: MyMesh conforms", "[conformance][user]") {
  app::MyMesh m;
  m.xyz = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};  // a unit square ...
  m.triangles = {0, 1, 2, 0, 2, 3};              // ... as two triangles
  STATIC_REQUIRE(morphage::is_mutable_mesh_v<app::MyMesh>);
  STATIC_REQUIRE(morphage::conformance::has_vertex_matrix<app::MyMesh>::value);
  morphage::conformance::checkMeshAdaptor(m, 4, 2);
  morphage::conformance::checkMutableMeshAdaptor(m, 4, 2);

  // What the library's generic code sees.
  const auto V = morphage::vertexMatrix(m);
  CHECK(V.row(2) == Eigen::RowVector3f(1, 1, 0));
  CHECK(morphage::faceMatrix(m).row(1) == Eigen::RowVector3i(0, 2, 3));
}

TEST_CASE("user types: the conformance test catches an out-of-range triangle", "[conformance][user]") {
  app::MyMesh m;
  m.xyz = {0, 0, 0, 1, 0, 0, 1, 1, 0};
  m.triangles = {0, 1, 2, 0, 1, 5};  // the second triangle points past the 3 vertices
  const auto problems = morphage::conformance::meshAdaptorProblems(m, 3, 2);
  REQUIRE(problems.size() == 1);
  CHECK_THAT(problems[0], Catch::Contains("face(1) corner 2 = 5 is outside [0, 3)"));
}

TEST_CASE("user types: Framebuffer conforms", "[conformance][user]") {
  app::Framebuffer fb;
  fb.width = 5;
  fb.height = 3;
  fb.pitch = 24;  // 20 bytes of pixels + 4 bytes of row padding
  fb.bytes.resize(fb.pitch * fb.height);
  for (std::size_t i = 0; i < fb.bytes.size(); ++i) fb.bytes[i] = std::uint8_t(i * 7);
  auto own = [&](std::size_t x, std::size_t y, std::size_t c) { return fb.get(x, y, c); };
  morphage::conformance::checkImageAdaptor(fb, 5, 3, 4, own);
  morphage::conformance::checkMutableImageAdaptor(fb, 5, 3, 4, own);

  // Generic code borrows it without copying.
  const auto view = morphage::makeView(fb);
  CHECK(view.data() == fb.bytes.data());
  CHECK(view(4, 2, 3) == fb.get(4, 2, 3));

  // A pitch that forgets the 4 bytes per pixel is caught.
  fb.pitch = 5;
  const auto problems = morphage::conformance::imageAdaptorProblems(fb, 5, 3, 4);
  REQUIRE(problems.size() == 1);
  CHECK_THAT(problems[0], Catch::Contains("row_stride() = 5 is less than width*channels = 20"));
}
