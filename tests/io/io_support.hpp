// Helpers shared by the io tests and the `morphage info|convert` CLI tests: python snippets,
// corrupt-file expectations (text and binary formats), image patterns, random meshes with every
// attribute and mesh comparison.
#pragma once

#include <morphage/core/random.hpp>
#include <morphage/geometry/triangle_mesh.hpp>
#include <morphage/image/image.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>

#include "support/parse_error_check.hpp"
#include "support/test_support.hpp"

namespace iotest {

/// Runs `code` with the test's python interpreter (written to the scratch folder as name.py).
inline int py(const std::string& code, const std::string& name) {
  const std::string script = morphage_test::tmpPath(name + ".py");
  morphage_test::writeTestFile(script, code);
  return morphage_test::run("\"" + morphage_test::python() + "\" " + script);
}

/// A corrupt text-format input and where its error must point (line and/or byte, -1: any).
using TextCorrupt = morphage_test::CorruptCase;

template <class Parse>
void expectTextCorrupt(const TextCorrupt& c, Parse parse) {
  morphage_test::expectParseError(c, parse);
}

/// A corrupt binary input and the byte offset its error must name (-1: any).
struct BinaryCorrupt {
  const char* what;
  std::string data;
  std::int64_t byte;
};

template <class Parse>
void expectBinaryCorrupt(const BinaryCorrupt& c, Parse parse) {
  morphage_test::expectParseError({c.what, c.data, -1, c.byte}, parse, true);
}

/// Deterministic 8- and 16-bit test images (w x h, c channels) with varied sample values.
inline morphage::Image<std::uint8_t> pattern8(std::size_t w, std::size_t h, std::size_t c) {
  morphage::Image<std::uint8_t> img(w, h, c);
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x)
      for (std::size_t k = 0; k < c; ++k) img(x, y, k) = std::uint8_t((x * 7 + y * 13 + k * 71 + (x * y) % 5) % 256);
  return img;
}
inline morphage::Image<std::uint16_t> pattern16(std::size_t w, std::size_t h, std::size_t c) {
  morphage::Image<std::uint16_t> img(w, h, c);
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x)
      for (std::size_t k = 0; k < c; ++k) img(x, y, k) = std::uint16_t((x * 1733 + y * 977 + k * 13111 + x * y * 31) % 65536);
  return img;
}

/// A random mesh with every attribute (fixed seed), double or float.
template <class S>
morphage::TriangleMesh<S> randomMesh(int nv, int nf, std::uint64_t seed, bool perCornerUV) {
  morphage::Random rng(seed);
  morphage::TriangleMesh<S> m;
  m.vertices.resize(nv, 3);
  m.normals.resize(nv, 3);
  m.colors.resize(nv, 3);
  for (int i = 0; i < nv; ++i) {
    for (int k = 0; k < 3; ++k) {
      m.vertices(i, k) = S(rng.normal(0, 10));
      m.colors(i, k) = S(double(rng.uniformInt(256)) / 255.0);
    }
    Eigen::Matrix<S, 1, 3> n(S(rng.normal()), S(rng.normal()), S(rng.normal()));
    m.normals.row(i) = n.normalized();
  }
  m.faces.resize(nf, 3);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) m.faces(f, k) = std::int32_t(rng.uniformInt(std::uint64_t(nv)));
  if (perCornerUV) {
    m.uvs.resize(3 * nf, 2);
    m.uvFaces.resize(nf, 3);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) m.uvFaces(f, k) = 3 * f + k;
  } else {
    m.uvs.resize(nv, 2);
  }
  for (Eigen::Index i = 0; i < m.uvs.rows(); ++i)
    for (int k = 0; k < 2; ++k) m.uvs(i, k) = S(rng.uniform());
  return m;
}

/// Same vertices, faces, UVs (as the faces see them), normals and colours (8-bit quantised when
/// `colorsQuantized`).
template <class S>
void requireSameMesh(const morphage::TriangleMesh<S>& a, const morphage::TriangleMesh<S>& b,
                     bool colorsQuantized = false) {
  REQUIRE(a.vertices.rows() == b.vertices.rows());
  REQUIRE(a.faces.rows() == b.faces.rows());
  CHECK(a.vertices == b.vertices);
  CHECK(a.faces == b.faces);
  REQUIRE(a.uvs.rows() == b.uvs.rows());
  CHECK(a.uvFaces.rows() == b.uvFaces.rows());
  if (a.uvFaces.rows() == 0) CHECK(a.uvs == b.uvs);
  else  // the per-corner coordinates the faces see must agree (the uv table may be reordered)
    for (Eigen::Index f = 0; f < a.faces.rows(); ++f)
      for (int k = 0; k < 3; ++k) CHECK(a.uvs.row(a.uvFaces(f, k)) == b.uvs.row(b.uvFaces(f, k)));
  CHECK(a.normals == b.normals);
  REQUIRE(a.colors.rows() == b.colors.rows());
  if (colorsQuantized) CHECK((a.colors - b.colors).cwiseAbs().maxCoeff() <= S(0.5 / 255 + 1e-6));
  else CHECK(a.colors == b.colors);
}

}  // namespace iotest
