// eos model files (model/io/eos_model.hpp): files written byte by byte here from the layout in the
// header (independently of encodeEosModel) for MorphableModel versions 1-4 read back value by
// value; encodeEosModel reproduces them byte for byte and round-trips; truncated files, absurd
// sizes and bad values give ParseErrors at the right byte, never a crash or a huge allocation.
#include <morphage/model/io/eos_model.hpp>

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace {

using Tri = std::array<int, 3>;

/// Appends little-endian values one byte at a time; remembers named offsets.
struct Bytes {
  std::string s;
  std::map<std::string, std::size_t> at;

  Bytes& mark(const std::string& name) {
    at[name] = s.size();
    return *this;
  }
  Bytes& le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
    return *this;
  }
  Bytes& u8(unsigned v) { return le(v, 1); }
  Bytes& u32(std::uint32_t v) { return le(v, 4); }
  Bytes& i32(std::int32_t v) { return le(static_cast<std::uint32_t>(v), 4); }
  Bytes& u64(std::uint64_t v) { return le(v, 8); }
  Bytes& f32(float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    return u32(u);
  }
  Bytes& f64(double d) {
    std::uint64_t u;
    std::memcpy(&u, &d, 8);
    return u64(u);
  }
  Bytes& str(const std::string& t) {
    u64(t.size());
    s += t;
    return *this;
  }
  /// Eigen matrix as eos cerealises it: int32 rows, int32 cols, floats column by column.
  Bytes& mat(int rows, int cols, const std::vector<float>& colMajor) {
    REQUIRE(colMajor.size() == std::size_t(rows) * std::size_t(cols));
    i32(rows).i32(cols);
    for (float f : colMajor) f32(f);
    return *this;
  }
  /// std::vector<std::array<int, 3>>: u64 count, then 3 int32 per triangle.
  Bytes& tris(const std::vector<Tri>& t) {
    u64(t.size());
    for (const Tri& x : t)
      for (int v : x) i32(v);
    return *this;
  }
  /// PcaModel, current layout: mean (n x 1), orthonormal basis (n x k), eigenvalues (k x 1), triangles.
  Bytes& pca(const std::string& tag, int n, int k, const std::vector<float>& mean, const std::vector<float>& basis,
             const std::vector<float>& eig, const std::vector<Tri>& t) {
    mark(tag + ".mean").mat(n, 1, mean);
    mark(tag + ".basis").mat(n, k, basis);
    mark(tag + ".eig").mat(k, 1, eig);
    mark(tag + ".tris");
    return tris(t);
  }
  /// A default-constructed eos PcaModel (no colour model).
  Bytes& emptyPca() { return i32(0).i32(1).i32(0).i32(0).i32(0).i32(1).u64(0); }
};

// A 3-vertex model: n = 9, two shape components.
const std::vector<float> kMean = {0.5f, -1.f, 2.f, 1.5f, 0.f, -2.25f, 3.f, 0.125f, -0.75f};
float basisValue(int r, int c) { return 0.25f * float(r + 1) + 10.f * float(c); }
std::vector<float> kBasis() {
  std::vector<float> b;
  for (int c = 0; c < 2; ++c)
    for (int r = 0; r < 9; ++r) b.push_back(basisValue(r, c));  // column-major
  return b;
}
const std::vector<float> kEig = {4.f, 0.25f};  // variances: stddev 2, 0.5
const std::vector<Tri> kTris = {{0, 1, 2}};
const std::vector<float> kColorMean = {0.5f, 0.25f, 0.75f, 1.f, 0.f, 0.5f, 0.125f, 0.375f, 0.625f};
const std::vector<float> kColorBasis = {0.5f, 0.5f, 0.5f, 0.5f, 0.f, 0.f, 0.f, 0.f, 0.f};
const std::vector<float> kColorEig = {0.0625f};  // stddev 0.25

/// Version 1, shape only: the layout of sfm_shape_3448.bin.
Bytes fileV1ShapeOnly() {
  Bytes b;
  b.mark("version").u32(1);
  b.pca("shape", 9, 2, kMean, kBasis(), kEig, kTris);
  b.mark("color").emptyPca();
  b.mark("uv").u64(0);
  return b;
}

/// Version 3: colour model, no expression model, landmarks, per-vertex texture coordinates.
Bytes fileV3Color() {
  Bytes b;
  b.mark("version").u32(3);
  b.pca("shape", 9, 2, kMean, kBasis(), kEig, kTris);
  b.pca("color", 9, 1, kColorMean, kColorBasis, kColorEig, kTris);
  b.mark("expression").u8(1);  // nullopt
  b.mark("landmarks").u8(0).u64(2);
  b.mark("lm0").str("eye.right.outer_corner").mark("lm0.value").i32(2);
  b.mark("lm1").str("nose_tip").mark("lm1.value").i32(1);
  b.mark("uv").u64(3).f64(0.1).f64(0.2).f64(0.3).f64(0.4).f64(0.5).f64(0.6);
  return b;
}

/// Version 4: expression PcaModel, no landmarks, texture coordinates indexed by texture triangles.
Bytes fileV4Expression() {
  Bytes b;
  b.mark("version").u32(4);
  b.pca("shape", 9, 2, kMean, kBasis(), kEig, kTris);
  b.emptyPca();
  b.mark("expression").u8(0).mark("variant").i32(0);
  b.pca("expr", 9, 1, std::vector<float>(9, 0.f), {0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f}, {9.f}, kTris);
  b.mark("landmarks").u8(1);
  b.mark("uv").u64(4).f64(0).f64(0).f64(1).f64(0).f64(0).f64(1).f64(1).f64(1);
  b.mark("tt").tris({{0, 2, 3}});
  return b;
}

/// Version 2: blendshapes as the expression model.
Bytes fileV2Blendshapes() {
  Bytes b;
  b.mark("version").u32(2);
  b.pca("shape", 9, 2, kMean, kBasis(), kEig, kTris);
  b.emptyPca();
  b.mark("expression").u8(0).i32(1).mark("bs.count").u64(2);
  std::vector<float> smile(9, 0.f), frown(9, 0.f);
  smile[1] = 0.5f;
  frown[7] = -0.25f;
  b.mark("bs0").str("smile").mark("bs0.def").mat(9, 1, smile);
  b.mark("bs1").str("frown").mark("bs1.def").mat(9, 1, frown);
  b.mark("uv").u64(0);
  return b;
}

/// Version 1 in the older PcaModel layout: mean, rescaled basis, orthonormal basis, eigenvalues.
Bytes fileV1Legacy() {
  Bytes b;
  b.u32(1);
  std::vector<float> rescaled = kBasis(), ortho = kBasis();
  for (int r = 0; r < 9; ++r) {
    rescaled[std::size_t(r)] *= 2.f;       // * sqrt(4)
    rescaled[std::size_t(9 + r)] *= 0.5f;  // * sqrt(0.25)
  }
  b.mat(9, 1, kMean).mat(9, 2, rescaled).mat(9, 2, ortho).mat(2, 1, kEig).tris(kTris);
  b.i32(0).i32(1).i32(0).i32(0).i32(0).i32(0).i32(0).i32(1).u64(0);  // empty colour model, older layout
  b.u64(0);
  return b;
}

void patchU32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + std::size_t(i)] = static_cast<char>((v >> (8 * i)) & 0xffu);
}
void patchU64(std::string& s, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) s[at + std::size_t(i)] = static_cast<char>((v >> (8 * i)) & 0xffu);
}
void patchF32(std::string& s, std::size_t at, float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  patchU32(s, at, u);
}

struct Failure {
  bool thrown = false;
  std::int64_t offset = -2;
  std::string what;
};
Failure parseFailure(const std::string& bytes) {
  Failure f;
  try {
    morphage::parseEosModel(bytes, "test.bin");
  } catch (const morphage::ParseError& e) {
    f.thrown = true;
    f.offset = e.byteOffset();
    f.what = e.what();
  }
  return f;
}
bool mentions(const Failure& f, const std::string& text) { return f.what.find(text) != std::string::npos; }

void checkShape(const morphage::EosModel& m) {
  REQUIRE(m.shape.dimension() == 9);
  REQUIRE(m.shape.numComponents() == 2);
  for (int i = 0; i < 9; ++i) CHECK(m.shape.mean()(i) == double(kMean[std::size_t(i)]));
  for (int c = 0; c < 2; ++c)
    for (int r = 0; r < 9; ++r) CHECK(m.shape.basis()(r, c) == double(basisValue(r, c)));
  CHECK(m.shape.stddev()(0) == 2.0);
  CHECK(m.shape.stddev()(1) == 0.5);
  CHECK(m.shape.noiseVariance() == 0.0);
  REQUIRE(m.triangles.rows() == 1);
  CHECK(m.triangles(0, 0) == 0);
  CHECK(m.triangles(0, 1) == 1);
  CHECK(m.triangles(0, 2) == 2);
}

void checkSameModel(const morphage::EosModel& a, const morphage::EosModel& b) {
  CHECK(a.version == b.version);
  CHECK(a.shape.mean() == b.shape.mean());
  CHECK(a.shape.basis() == b.shape.basis());
  CHECK(a.shape.stddev() == b.shape.stddev());
  REQUIRE(a.color.has_value() == b.color.has_value());
  if (a.color) {
    CHECK(a.color->mean() == b.color->mean());
    CHECK(a.color->basis() == b.color->basis());
    CHECK(a.color->stddev() == b.color->stddev());
  }
  REQUIRE(a.expression.has_value() == b.expression.has_value());
  if (a.expression) {
    CHECK(a.expression->mean() == b.expression->mean());
    CHECK(a.expression->basis() == b.expression->basis());
    CHECK(a.expression->stddev() == b.expression->stddev());
  }
  REQUIRE(a.blendshapes.has_value() == b.blendshapes.has_value());
  if (a.blendshapes) {
    CHECK(a.blendshapes->names == b.blendshapes->names);
    CHECK(a.blendshapes->deformations == b.blendshapes->deformations);
  }
  CHECK(a.triangles == b.triangles);
  CHECK(a.textureCoordinates == b.textureCoordinates);
  CHECK(a.textureTriangles == b.textureTriangles);
  CHECK(a.landmarks == b.landmarks);
}

}  // namespace

TEST_CASE("eos model: version 1 shape-only file read value by value", "[model][io][eos]") {
  const Bytes f = fileV1ShapeOnly();
  const morphage::EosModel m = morphage::parseEosModel(f.s, "v1.bin");
  CHECK(m.version == 1);
  checkShape(m);
  CHECK_FALSE(m.color);
  CHECK_FALSE(m.expression);
  CHECK_FALSE(m.blendshapes);
  CHECK(m.landmarks.empty());
  CHECK(m.textureCoordinates.rows() == 0);
  CHECK(m.textureTriangles.rows() == 0);
  CHECK(f.s.size() == 4 + (8 + 36) + (8 + 72) + (8 + 8) + (8 + 12) + (8 + 8 + 8 + 8) + 8);
  CHECK(morphage::encodeEosModel(m, 1) == f.s);
}

TEST_CASE("eos model: version 1 in the older two-basis PcaModel layout", "[model][io][eos]") {
  const morphage::EosModel m = morphage::parseEosModel(fileV1Legacy().s, "legacy.bin");
  checkShape(m);  // the orthonormal (second) basis is the one kept
  CHECK_FALSE(m.color);
  // Written back in the current layout, which is the shape-only file above.
  CHECK(morphage::encodeEosModel(m, 1) == fileV1ShapeOnly().s);
  // Versions 2-4 use the current layout only: the same PcaModel bytes there are malformed.
  std::string v2 = fileV1Legacy().s;
  patchU32(v2, 0, 2);
  CHECK(parseFailure(v2).thrown);
}

TEST_CASE("eos model: version 3 with colour model, landmarks and texture coordinates", "[model][io][eos]") {
  const Bytes f = fileV3Color();
  const morphage::EosModel m = morphage::parseEosModel(f.s, "v3.bin");
  CHECK(m.version == 3);
  checkShape(m);
  REQUIRE(m.color);
  REQUIRE(m.color->dimension() == 9);
  REQUIRE(m.color->numComponents() == 1);
  for (int i = 0; i < 9; ++i) {
    CHECK(m.color->mean()(i) == double(kColorMean[std::size_t(i)]));
    CHECK(m.color->basis()(i, 0) == double(kColorBasis[std::size_t(i)]));
  }
  CHECK(m.color->stddev()(0) == 0.25);
  CHECK_FALSE(m.expression);
  CHECK_FALSE(m.blendshapes);
  REQUIRE(m.landmarks.size() == 2);
  CHECK(m.landmarks.at("eye.right.outer_corner") == 2);
  CHECK(m.landmarks.at("nose_tip") == 1);
  REQUIRE(m.textureCoordinates.rows() == 3);
  CHECK(m.textureCoordinates(0, 0) == 0.1);
  CHECK(m.textureCoordinates(0, 1) == 0.2);
  CHECK(m.textureCoordinates(1, 0) == 0.3);
  CHECK(m.textureCoordinates(1, 1) == 0.4);
  CHECK(m.textureCoordinates(2, 0) == 0.5);
  CHECK(m.textureCoordinates(2, 1) == 0.6);
  CHECK(m.textureTriangles.rows() == 0);
  CHECK(morphage::encodeEosModel(m, 3) == f.s);
}

TEST_CASE("eos model: version 4 with an expression PcaModel and texture triangles", "[model][io][eos]") {
  const Bytes f = fileV4Expression();
  const morphage::EosModel m = morphage::parseEosModel(f.s, "v4.bin");
  CHECK(m.version == 4);
  checkShape(m);
  CHECK_FALSE(m.color);
  REQUIRE(m.expression);
  CHECK(m.expression->mean() == Eigen::VectorXd::Zero(9));
  REQUIRE(m.expression->numComponents() == 1);
  CHECK(m.expression->basis()(2, 0) == 1.0);
  CHECK(m.expression->basis().col(0).sum() == 1.0);
  CHECK(m.expression->stddev()(0) == 3.0);
  CHECK_FALSE(m.blendshapes);
  CHECK(m.landmarks.empty());
  REQUIRE(m.textureCoordinates.rows() == 4);
  CHECK(m.textureCoordinates(3, 0) == 1.0);
  CHECK(m.textureCoordinates(3, 1) == 1.0);
  CHECK(m.textureCoordinates(1, 0) == 1.0);
  CHECK(m.textureCoordinates(1, 1) == 0.0);
  REQUIRE(m.textureTriangles.rows() == 1);
  CHECK(m.textureTriangles(0, 0) == 0);
  CHECK(m.textureTriangles(0, 1) == 2);
  CHECK(m.textureTriangles(0, 2) == 3);
  CHECK(morphage::encodeEosModel(m, 4) == f.s);
}

TEST_CASE("eos model: version 2 with blendshapes", "[model][io][eos]") {
  const Bytes f = fileV2Blendshapes();
  const morphage::EosModel m = morphage::parseEosModel(f.s, "v2.bin");
  CHECK(m.version == 2);
  checkShape(m);
  CHECK_FALSE(m.expression);
  REQUIRE(m.blendshapes);
  CHECK(m.blendshapes->names == std::vector<std::string>{"smile", "frown"});
  REQUIRE(m.blendshapes->deformations.rows() == 9);
  REQUIRE(m.blendshapes->deformations.cols() == 2);
  CHECK(m.blendshapes->deformations(1, 0) == 0.5);
  CHECK(m.blendshapes->deformations(7, 1) == -0.25);
  CHECK(m.blendshapes->deformations.cwiseAbs().sum() == 0.75);
  CHECK(morphage::encodeEosModel(m, 2) == f.s);
}

TEST_CASE("eos model: encode -> parse round trip, and readEosModel from a file", "[model][io][eos]") {
  // Float-representable values so the float storage is exact.
  Eigen::MatrixXd Q = Eigen::MatrixXd::Random(12, 3);
  Q = Q.cast<float>().cast<double>();
  morphage::EosModel m;
  m.shape = morphage::PCAModel<double>(Eigen::VectorXd::LinSpaced(12, -1, 1).cast<float>().cast<double>(), Q,
                                       Eigen::Vector3d(2, 0.5, 0.25));
  m.color = morphage::PCAModel<double>(Eigen::VectorXd::Constant(12, 0.5), Q.leftCols(2), Eigen::Vector2d(0.125, 4));
  m.expression = morphage::PCAModel<double>(Eigen::VectorXd::Zero(12), Q.rightCols(1), Eigen::VectorXd::Constant(1, 8));
  m.triangles.resize(2, 3);
  m.triangles << 0, 1, 2, 1, 3, 2;
  m.textureCoordinates.resize(5, 2);
  m.textureCoordinates << 0, 0, 0.25, 0, 0.5, 0.75, 1, 1, 0.125, 0.875;
  m.textureTriangles.resize(2, 3);
  m.textureTriangles << 0, 1, 2, 1, 4, 3;
  m.landmarks = {{"chin", 3}, {"nose", 0}};
  m.version = 4;
  checkSameModel(morphage::parseEosModel(morphage::encodeEosModel(m, 4), "rt4.bin"), m);

  m.textureTriangles.resize(0, 3);
  m.textureCoordinates.conservativeResize(4, 2);  // one per vertex without texture triangles
  m.version = 3;
  checkSameModel(morphage::parseEosModel(morphage::encodeEosModel(m, 3), "rt3.bin"), m);
  m.landmarks.clear();
  m.version = 2;
  checkSameModel(morphage::parseEosModel(morphage::encodeEosModel(m, 2), "rt2.bin"), m);
  m.expression.reset();
  m.version = 1;
  checkSameModel(morphage::parseEosModel(morphage::encodeEosModel(m, 1), "rt1.bin"), m);

  const std::string path = (std::filesystem::temp_directory_path() / "morphage_eos_model_test.bin").string();
  {
    std::ofstream o(path, std::ios::binary);
    o << fileV3Color().s;
  }
  checkSameModel(morphage::readEosModel(path), morphage::parseEosModel(fileV3Color().s, "v3.bin"));
  std::filesystem::remove(path);
  CHECK_THROWS_AS(morphage::readEosModel(path), morphage::IOError);

  // What a version cannot hold is refused, not dropped.
  morphage::EosModel withLandmarks = morphage::parseEosModel(fileV3Color().s, "v3.bin");
  CHECK_THROWS_AS(morphage::encodeEosModel(withLandmarks, 2), morphage::InvalidArgument);
  CHECK_THROWS_AS(morphage::encodeEosModel(withLandmarks, 0), morphage::InvalidArgument);
  CHECK_THROWS_AS(morphage::encodeEosModel(withLandmarks, 5), morphage::InvalidArgument);
  morphage::EosModel withTT = morphage::parseEosModel(fileV4Expression().s, "v4.bin");
  CHECK_THROWS_AS(morphage::encodeEosModel(withTT, 3), morphage::InvalidArgument);
  withTT.textureTriangles.resize(0, 3);
  withTT.textureCoordinates.resize(0, 2);
  CHECK_THROWS_AS(morphage::encodeEosModel(withTT, 1), morphage::InvalidArgument);  // expression model
}

TEST_CASE("eos model: every truncation is a ParseError", "[model][io][eos]") {
  for (const std::string& full : {fileV1ShapeOnly().s, fileV1Legacy().s, fileV2Blendshapes().s, fileV3Color().s,
                                  fileV4Expression().s}) {
    for (std::size_t len = 0; len < full.size(); ++len) {
      const Failure f = parseFailure(full.substr(0, len));
      INFO("length " << len << " of " << full.size() << ": " << f.what);
      REQUIRE(f.thrown);
      CHECK(f.offset >= 0);
      CHECK(f.offset <= std::int64_t(len));
    }
  }
  // Cut inside a field: the field's offset; cut inside matrix data: the size check at its header.
  const Failure f = parseFailure(fileV1ShapeOnly().s.substr(0, 6));
  CHECK(mentions(f, "test.bin: byte 4: shape_model mean rows: expected 4 more bytes, found 2 (file truncated)"));
  const Failure g = parseFailure(fileV1ShapeOnly().s.substr(0, 30));
  CHECK(g.offset == 4);
  CHECK(mentions(g, "shape_model mean: 9 x 1 floats need 36 bytes, found 18 left"));
}

TEST_CASE("eos model: absurd sizes are refused before allocating", "[model][io][eos]") {
  const Bytes v1 = fileV1ShapeOnly();
  const std::size_t mean = v1.at.at("shape.mean");
  {
    std::string s = v1.s;
    patchU32(s, mean, 0x7fffffffu);  // 2^31 - 1 rows
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(mean));
    CHECK(mentions(f, "2147483647 x 1 floats need"));
  }
  {
    std::string s = v1.s;
    patchU32(s, v1.at.at("shape.basis"), 0x7fffffffu);
    patchU32(s, v1.at.at("shape.basis") + 4, 0x7fffffffu);  // rows * cols would overflow 32 bits
    CHECK(parseFailure(s).offset == std::int64_t(v1.at.at("shape.basis")));
  }
  {
    std::string s = v1.s;
    patchU32(s, mean, 0xffffffffu);  // -1 rows
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(mean));
    CHECK(mentions(f, "non-negative"));
  }
  {
    std::string s = v1.s;
    patchU64(s, v1.at.at("shape.tris"), std::uint64_t(1) << 62);
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(v1.at.at("shape.tris")));
    CHECK(mentions(f, "count 4611686018427387904"));
  }
  {
    std::string s = v1.s;
    patchU64(s, v1.at.at("uv"), ~std::uint64_t(0));
    CHECK(parseFailure(s).offset == std::int64_t(v1.at.at("uv")));
  }
  const Bytes v3 = fileV3Color();
  {
    std::string s = v3.s;
    patchU64(s, v3.at.at("landmarks") + 1, ~std::uint64_t(0) / 2);
    CHECK(parseFailure(s).offset == std::int64_t(v3.at.at("landmarks") + 1));
  }
  {
    std::string s = v3.s;
    patchU64(s, v3.at.at("lm0"), std::uint64_t(1) << 40);  // key length
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(v3.at.at("lm0")));
    CHECK(mentions(f, "string length"));
  }
  const Bytes v2 = fileV2Blendshapes();
  {
    std::string s = v2.s;
    patchU64(s, v2.at.at("bs.count"), 1000000);  // each blendshape needs >= 16 + 4 * 9 bytes
    CHECK(parseFailure(s).offset == std::int64_t(v2.at.at("bs.count")));
  }
}

TEST_CASE("eos model: bad versions, values and structure are ParseErrors at their byte", "[model][io][eos]") {
  const Bytes v1 = fileV1ShapeOnly();
  auto patched = [](const Bytes& b, void (*patch)(std::string&, std::size_t, std::uint32_t), std::size_t at,
                    std::uint32_t v) {
    std::string s = b.s;
    patch(s, at, v);
    return parseFailure(s);
  };
  {
    const Failure f = patched(v1, patchU32, 0, 0);
    CHECK(f.offset == 0);
    CHECK(mentions(f, "version 0"));
    const Failure g = patched(v1, patchU32, 0, 5);
    CHECK(g.offset == 0);
    CHECK(mentions(g, "expected 1..4, found 5"));
  }
  {  // a negative eigenvalue: offset of that float
    std::string s = v1.s;
    patchF32(s, v1.at.at("shape.eig") + 8 + 4, -0.25f);
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(v1.at.at("shape.eig") + 12));
    CHECK(mentions(f, "eigenvalue 1: expected a positive variance"));
    patchF32(s, v1.at.at("shape.eig") + 12, 0.f);
    CHECK(mentions(parseFailure(s), "positive standard deviation"));
  }
  {  // NaN and infinity
    std::string s = v1.s;
    patchF32(s, v1.at.at("shape.mean") + 8 + 4 * 5, std::numeric_limits<float>::quiet_NaN());
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(v1.at.at("shape.mean") + 8 + 20));
    CHECK(mentions(f, "shape_model mean(5, 0): expected a finite value"));
    s = v1.s;
    patchF32(s, v1.at.at("shape.basis") + 8 + 4 * 10, std::numeric_limits<float>::infinity());
    CHECK(mentions(parseFailure(s), "shape_model basis(1, 1)"));
  }
  {  // triangle index out of range
    std::string s = v1.s;
    patchU32(s, v1.at.at("shape.tris") + 8 + 4, 3);
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(v1.at.at("shape.tris") + 12));
    CHECK(mentions(f, "triangle 0 corner 1: expected an index below 3 (vertices), found 3"));
    patchU32(s, v1.at.at("shape.tris") + 12, 0xffffffffu);
    CHECK(mentions(parseFailure(s), "found -1"));
  }
  {  // dimension not a multiple of 3
    Bytes b;
    b.u32(1).mat(8, 1, std::vector<float>(8, 0.f)).mat(8, 1, std::vector<float>(8, 1.f)).mat(1, 1, {1.f}).tris({});
    b.emptyPca().u64(0);
    const Failure f = parseFailure(b.s);
    CHECK(f.offset == 4);
    CHECK(mentions(f, "divisible by 3"));
  }
  {  // mismatched basis and eigenvalue counts
    Bytes b;
    b.u32(2).mat(3, 1, {0, 0, 0}).mat(3, 1, {1, 0, 0}).mat(2, 1, {1, 1}).tris({}).emptyPca().u8(1).u64(0);
    CHECK(mentions(parseFailure(b.s), "expected 1 (one per basis column), found 2"));
  }
  {  // colour model of another dimension
    Bytes b;
    b.u32(1).mat(3, 1, {0, 0, 0}).mat(3, 1, {1, 0, 0}).mat(1, 1, {1}).tris({});
    b.mark("color").mat(6, 1, std::vector<float>(6, 0.f)).mat(6, 0, {}).mat(0, 1, {}).tris({}).u64(0);
    const Failure f = parseFailure(b.s);
    CHECK(f.offset == std::int64_t(b.at.at("color")));
    CHECK(mentions(f, "color_model mean: expected dimension 3 (the shape model's) or 0 (none), found 6"));
  }
  const Bytes v3 = fileV3Color();
  {  // optional flag that is not a bool
    std::string s = v3.s;
    s[v3.at.at("expression")] = 2;
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(v3.at.at("expression")));
    CHECK(mentions(f, "expected a bool byte 0 or 1, found 2"));
  }
  {  // landmark vertex out of range, duplicate landmark
    std::string s = v3.s;
    patchU32(s, v3.at.at("lm1.value"), 9);
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(v3.at.at("lm1.value")));
    CHECK(mentions(f, "landmark 'nose_tip': expected a vertex index below 3, found 9"));
    Bytes b = fileV3Color();
    std::string d = b.s.substr(0, b.at.at("lm1"));
    Bytes tail;
    tail.str("eye.right.outer_corner").i32(0).u64(0);
    d += tail.s;
    CHECK(mentions(parseFailure(d), "duplicate name 'eye.right.outer_corner'"));
  }
  {  // texture coordinates neither per vertex nor indexed
    std::string s = v3.s.substr(0, v3.at.at("uv"));
    Bytes tail;
    tail.u64(2).f64(0).f64(0).f64(1).f64(1);
    s += tail.s;
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(v3.at.at("uv")));
    CHECK(mentions(f, "expected 0 or 3"));
    s = v3.s.substr(0, v3.at.at("uv"));
    Bytes nan;
    nan.u64(3).f64(0).f64(0).f64(1).f64(std::nan("")).f64(0).f64(0);
    CHECK(mentions(parseFailure(s + nan.s), "texture coordinate 1[1]: expected a finite value"));
  }
  {  // variant index out of range; texture triangle out of range
    const Bytes v4 = fileV4Expression();
    std::string s = v4.s;
    patchU32(s, v4.at.at("variant"), 2);
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(v4.at.at("variant")));
    CHECK(mentions(f, "expected 0 (PcaModel) or 1 (Blendshapes), found 2"));
    s = v4.s;
    patchU32(s, v4.at.at("tt") + 8 + 8, 4);
    const Failure g = parseFailure(s);
    CHECK(g.offset == std::int64_t(v4.at.at("tt") + 16));
    CHECK(mentions(g, "expected an index below 4 (texture coordinates), found 4"));
  }
  {  // blendshape of the wrong dimension
    const Bytes v2 = fileV2Blendshapes();
    std::string s = v2.s;
    patchU32(s, v2.at.at("bs1.def"), 6);
    patchU32(s, v2.at.at("bs1.def") + 4, 1);
    const Failure f = parseFailure(s);
    CHECK(f.offset == std::int64_t(v2.at.at("bs1.def")));
    CHECK(mentions(f, "expected 9 x 1"));
  }
  {  // trailing bytes
    const Failure f = parseFailure(v1.s + std::string(3, '\0'));
    CHECK(f.offset == std::int64_t(v1.s.size()));
    CHECK(mentions(f, "found 3 more bytes"));
  }
  CHECK(parseFailure(std::string()).thrown);
}

TEST_CASE("eos model: every single-byte change parses or is a ParseError, nothing else", "[model][io][eos]") {
  for (const std::string& full : {fileV1ShapeOnly().s, fileV1Legacy().s, fileV2Blendshapes().s, fileV3Color().s,
                                  fileV4Expression().s}) {
    for (std::size_t i = 0; i < full.size(); ++i)
      for (unsigned v : {0x00u, 0x01u, 0x7fu, 0x80u, 0xffu}) {
        std::string s = full;
        s[i] = static_cast<char>(v);
        INFO("byte " << i << " set to " << v);
        try {
          morphage::parseEosModel(s, "mutated.bin");
        } catch (const morphage::ParseError&) {
        }  // any other exception fails the test
      }
  }
}
