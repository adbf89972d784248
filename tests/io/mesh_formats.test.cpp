// OBJ, PLY and OFF: features, round trips, files written by an independent writer (python),
// corrupt files (each must raise morphage::ParseError with its position), and the CLI.
#include <morphage/core/random.hpp>
#include <morphage/io/image_io.hpp>  // second TU including stb privately (the other: npy_image)
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/npy.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/parse_error_check.hpp"
#include "support/test_support.hpp"

using morphage::ParseError;
using morphage::TriangleMesh;
namespace io = morphage::io;
using namespace morphage_test;

namespace {

/// Runs a shell command and returns its stdout (stderr appended), with the exit status.
int runCapture(const std::string& cmd, std::string& out) {
  const std::string file = tmpPath("cli_out_" + std::to_string(std::rand()) + ".txt");
  const int rc = run(cmd + " >" + file + " 2>&1");
  out = readTestFile(file);
  std::remove(file.c_str());
  return rc;
}

using Corrupt = CorruptCase;
template <class Parse>
void expectCorrupt(const Corrupt& c, Parse parse) {
  expectParseError(c, parse);
}

/// A random mesh with every attribute (fixed seed), double or float.
template <class S>
TriangleMesh<S> randomMesh(int nv, int nf, std::uint64_t seed, bool perCornerUV) {
  morphage::Random rng(seed);
  TriangleMesh<S> m;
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

template <class S>
void requireSameMesh(const TriangleMesh<S>& a, const TriangleMesh<S>& b, bool colorsQuantized = false) {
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

}  // namespace

// ------------------------------------------------------------------------------------ OBJ
TEST_CASE("OBJ: corners v, v/vt, v//vn, v/vt/vn, negative indices, fan triangulation", "[io][obj]") {
  const std::string obj =
      "# test\nmtllib none.mtl\no thing\ng group\ns 1\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 1\n"
      "vn 0 0 1\n"
      "f 1/1/1 2/2/1 3/3/1 4/4/1   # a quad\n"
      "f -2/-2/-1 -3/-3/-1 -1/-1/-1\n";  // relative: vertices 4, 3, 5
  const auto m = io::parseOBJ(obj, "mem.obj");
  REQUIRE(m.numVertices() == 5);
  REQUIRE(m.numFaces() == 3);
  CHECK(m.faces.row(0) == Eigen::RowVector3i(0, 1, 2));
  CHECK(m.faces.row(1) == Eigen::RowVector3i(0, 2, 3));
  CHECK(m.faces.row(2) == Eigen::RowVector3i(3, 2, 4));
  REQUIRE(m.hasPerVertexUVs());  // every vertex used with one vt
  CHECK(m.uvs(4, 0) == 0.5);
  CHECK(m.uvs(4, 1) == 1.0);
  REQUIRE(m.hasNormals());
  CHECK(m.normals.col(2).minCoeff() == 1.0);
  CHECK(!m.hasColors());
  CHECK(m.textureFile.empty());  // parseOBJ without baseDir does not open materials

  const auto p = io::parseOBJ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 2 2\nf 1 2 3 4 5\n", "pent.obj");
  REQUIRE(p.numFaces() == 3);
  CHECK(p.faces.row(2) == Eigen::RowVector3i(0, 3, 4));
  CHECK(!p.hasUVs());
  const auto n = io::parseOBJ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 2\nf 1//1 2//1 3//1\n", "vn.obj");
  CHECK(n.normals.row(1) == Eigen::RowVector3d(0, 0, 2));  // consistent normals kept as written
}

TEST_CASE("OBJ: seams give per-corner UVs, inconsistent normals are averaged", "[io][obj]") {
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.9 0.9\n"
      "vn 1 0 0\nvn 0 1 0\n"
      "f 1/1/1 2/2/1 3/3/1\nf 1/1/2 3/5/2 4/4/2\n";
  const auto m = io::parseOBJ(obj, "seam.obj");
  REQUIRE(m.uvFaces.rows() == 2);
  CHECK(m.uvs.rows() == 5);
  CHECK(m.uvFaces.row(1) == Eigen::RowVector3i(0, 4, 3));
  CHECK(!m.hasPerVertexUVs());
  const double s = std::sqrt(0.5);
  CHECK(m.normals.row(0).isApprox(Eigen::RowVector3d(s, s, 0)));
  CHECK(m.normals.row(1) == Eigen::RowVector3d(1, 0, 0));
  CHECK(m.normals.row(3) == Eigen::RowVector3d(0, 1, 0));
  // Some corners without vt: they share an extra (0, 0) coordinate.
  const auto mix = io::parseOBJ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0.5 0.5\nf 1/1 2/1 3/1\nf 2 4 3\n", "mix.obj");
  REQUIRE(mix.uvFaces.rows() == 2);
  CHECK(mix.uvs.rows() == 2);
  CHECK(mix.uvFaces.row(1) == Eigen::RowVector3i(1, 1, 1));
  CHECK(mix.uvs.row(1) == Eigen::RowVector2d(0, 0));
}

TEST_CASE("OBJ: vertex colors, continuation lines, CRLF, comments, 'vt u' and 'v x y z w'", "[io][obj]") {
  const std::string obj =
      "v 0 0 0 1 0 0\r\nv 1 0 0 0 1 0\r\nv 0 1 \\\r\n 0 0 0 1\r\n"
      "vt 0.25\r\n"
      "f 1/1 \\\n2/1 \\\n3/1 # continued over three lines\r\n"
      "v 5 5 5 1\n";  // x y z w: no color, so the colors are dropped (not every vertex has one)
  const auto m = io::parseOBJ(obj, "c.obj");
  REQUIRE(m.numVertices() == 4);
  REQUIRE(m.numFaces() == 1);
  CHECK(m.vertices.row(2) == Eigen::RowVector3d(0, 1, 0));
  CHECK(!m.hasColors());
  CHECK(m.uvs(0, 0) == 0.25);
  CHECK(m.uvs(0, 1) == 0.0);
  const auto c = io::parseOBJ("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 0.5\nf 1 2 3\n", "c2.obj");
  REQUIRE(c.hasColors());
  CHECK(c.colors.row(2) == Eigen::RowVector3d(0, 0, 0.5));
}

TEST_CASE("OBJ: numbers are parsed exactly (correct rounding)", "[io][obj]") {
  morphage::Random rng(7);
  std::string obj;
  std::vector<double> expect;
  char buf[64];
  for (int i = 0; i < 3000; ++i) {
    const double v = rng.normal(0, 1) * std::pow(10.0, double(int(rng.uniformInt(40)) - 20));
    const char* f = i % 3 == 0 ? "%.17g" : i % 3 == 1 ? "%.6f" : "%.9e";
    std::snprintf(buf, sizeof buf, f, v);
    expect.push_back(std::strtod(buf, nullptr));
    obj += std::string(i % 3 == 0 ? "v " : " ") + buf + (i % 3 == 2 ? "\n" : "");
  }
  obj += "v 1e-320 -0.0 +3.25E+2\nv 123456789012345678901234567890 0.000000000000000000000001 .5\n";
  expect.insert(expect.end(), {1e-320, -0.0, 325.0, 123456789012345678901234567890.0, 1e-24, 0.5});
  const auto m = io::parseOBJ(obj, "num.obj");
  REQUIRE(m.vertices.size() == Eigen::Index(expect.size()));
  int bad = 0;
  for (std::size_t i = 0; i < expect.size(); ++i) bad += m.vertices(Eigen::Index(i / 3), Eigen::Index(i % 3)) != expect[i];
  CHECK(bad == 0);
}

TEST_CASE("OBJ: chunked file reading equals in-memory parsing, across chunk boundaries", "[io][obj]") {
  auto m = randomMesh<double>(300, 500, 11, false);
  std::string text = io::encodeOBJ(m);
  text += "f 1 \\\n 2 \\\n 3\n";  // a continued record that chunks must not split
  const auto whole = io::parseOBJ(text, "whole.obj");
  const std::string path = tmpPath("chunks.obj");
  writeTestFile(path, text);
  for (std::size_t chunk : {std::size_t(7), std::size_t(64), std::size_t(1000)}) {
    io::detail_obj::ObjParser<double> P;
    P.name = path;
    io::detail_obj::forEachChunk(path, [&](const char* b, const char* e) { P.feed(b, e); }, chunk);
    requireSameMesh(whole, P.finish());
  }
  requireSameMesh(whole, io::readOBJ(path));
  CHECK(whole.numFaces() == 501);
}

TEST_CASE("OBJ: write then read gives the same mesh (double and float)", "[io][obj]") {
  for (bool perCorner : {false, true}) {
    const auto md = randomMesh<double>(200, 350, 3, perCorner);
    io::writeOBJ(tmpPath("rt.obj"), md);
    requireSameMesh(md, io::readOBJ(tmpPath("rt.obj")));
    const auto mf = randomMesh<float>(200, 350, 4, perCorner);
    io::writeOBJ(tmpPath("rtf.obj"), mf);
    requireSameMesh(mf, io::readOBJ<float>(tmpPath("rtf.obj")));
  }
}

TEST_CASE("OBJ: mtllib/usemtl/map_Kd give the texture file, written back through a .mtl", "[io][obj]") {
  const std::string dir = tmpPath("objtex");
  run("mkdir -p " + dir + "/sub");
  writeTestFile(dir + "/sub/lib.mtl", "newmtl other\nmap_Kd wrong.png\nnewmtl skin\nKd 1 1 1\nmap_Kd -s 1 1 1 tex/skin.png\n");
  writeTestFile(dir + "/sub/face.obj", "mtllib lib.mtl\nusemtl skin\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
  const auto m = io::readOBJ(dir + "/sub/face.obj");
  CHECK(m.textureFile == dir + "/sub/tex/skin.png");
  io::writeOBJ(dir + "/out.obj", m);
  CHECK(readTestFile(dir + "/out.mtl").find("map_Kd sub/tex/skin.png\n") != std::string::npos);  // relative to out.obj
  const auto back = io::readOBJ(dir + "/out.obj");
  CHECK(back.textureFile == dir + "/sub/tex/skin.png");
  // A missing material library only loses the texture.
  writeTestFile(dir + "/nolib.obj", "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  CHECK(io::readOBJ(dir + "/nolib.obj").textureFile.empty());
}

TEST_CASE("OBJ: corrupt files raise ParseError at the right line", "[io][obj][corrupt]") {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const std::vector<Corrupt> cases = {
      {"too few coordinates", "v 1 2\n", 1, -1},
      {"bad number", "v 1 2 abc\n", 1, -1},
      {"vertex index out of range", tri + "f 1 2 4\n", 4, -1},
      {"face before any vertex", "f 1 2 3\n", 1, -1},
      {"index 0", tri + "f 0 1 2\n", 4, -1},
      {"face with two corners", tri + "f 1 2\n", 4, -1},
      {"texture index without vt", tri + "f 1/5 2/1 3/1\n", 4, -1},
      {"normal index out of range", tri + "vn 0 0 1\nf 1//2 2//1 3//1\n", 5, -1},
      {"overflowing exponent", "v 1e999 0 0\n", 1, -1},
      {"nan coordinate", "v nan 0 0\n", 1, -1},
      {"relative index before the first vertex", tri + "f 1 2 -4\n", 4, -1},
      {"unknown record", tri + "bogus 1 2\n", 4, -1},
      {"garbage after a corner", tri + "f 1 2 3x\n", 4, -1},
      {"five values in v", "v 1 2 3 4 5\n", 1, -1},
      {"empty vt", "# c\nvt\n", 2, -1},
      {"huge index", "v 0 0 0\r\n# c\r\nv 1 1 1\r\nf 1 2 99999999999999999999\r\n", 4, -1},
      {"slash garbage", tri + "f 1/x 2 3\n", 4, -1},
      {"binary noise", std::string("v 0 0 0\n\x01\x02\x03\xff\n", 13), 2, -1},
  };
  for (const auto& c : cases) expectCorrupt(c, [](const std::string& d) { return io::parseOBJ(d, "bad.obj"); });
  CHECK_THROWS_AS(io::readOBJ(tmpPath("does_not_exist.obj")), morphage::IOError);
  CHECK_THROWS_AS(io::readMesh(tmpPath("does_not_exist.ply")), morphage::IOError);
  CHECK_THROWS_AS(io::readMesh(tmpPath("mesh.xyz")), morphage::InvalidArgument);
}

// ------------------------------------------------------------------------------------ PLY
TEST_CASE("PLY: write then read in ascii, binary little and big endian", "[io][ply]") {
  for (auto fmt : {io::PlyFormat::Ascii, io::PlyFormat::BinaryLittleEndian, io::PlyFormat::BinaryBigEndian})
    for (bool perCorner : {false, true}) {
      io::PlyWriteOptions o;
      o.format = fmt;
      const auto md = randomMesh<double>(150, 260, 5, perCorner);
      io::writePLY(tmpPath("rt.ply"), md, o);
      requireSameMesh(md, io::readPLY(tmpPath("rt.ply")), true);
      const auto mf = randomMesh<float>(150, 260, 6, perCorner);
      io::writePLY(tmpPath("rtf.ply"), mf, o);
      requireSameMesh(mf, io::readPLY<float>(tmpPath("rtf.ply")), true);
    }
}

TEST_CASE("PLY: files written by python (struct) with quads, extra properties and elements", "[io][ply]") {
  if (!havePeer("python:numpy")) return;
  // Independent writer: python's struct module, a grid of quads in big endian with uchar
  // colors, float normals, s/t UVs, an unknown per-vertex property and an unknown element;
  // plus an ascii twin with uint16 colors and int8 list counts. Expected arrays go to .npy.
  const std::string dir = tmpPath("pyply");
  run("mkdir -p " + dir);
  const std::string script = dir + "/make.py";
  writeTestFile(script, R"PY(
import struct, sys, numpy as np
d = sys.argv[1]
G = 6
V = np.array([[x * 0.5, y * 0.25, 0.1 * x * y] for y in range(G) for x in range(G)], dtype=np.float32)
N = np.tile(np.array([0, 0, 1], np.float32), (G * G, 1))
C = np.array([[(7 * i) % 256, (13 * i) % 256, (29 * i) % 256] for i in range(G * G)], np.uint8)
UV = np.array([[x / (G - 1), y / (G - 1)] for y in range(G) for x in range(G)], np.float32)
Q = [[y * G + x, y * G + x + 1, (y + 1) * G + x + 1, (y + 1) * G + x] for y in range(G - 1) for x in range(G - 1)]
T = np.array([[q[0], q[k], q[k + 1]] for q in Q for k in (1, 2)], np.int32)
hdr = ("ply\nformat binary_big_endian 1.0\ncomment by python\nelement vertex %d\n"
       "property float x\nproperty float y\nproperty float z\nproperty double confidence\n"
       "property float nx\nproperty float ny\nproperty float nz\n"
       "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float s\nproperty float t\n"
       "element face %d\nproperty list uchar uint vertex_indices\nproperty list int float junk\n"
       "element edge 2\nproperty int vertex1\nproperty int vertex2\nend_header\n") % (G * G, len(Q))
with open(d + "/grid_be.ply", "wb") as f:
    f.write(hdr.encode())
    for i in range(G * G):
        f.write(struct.pack(">3fd3f3B2f", *V[i], 0.5 * i, *N[i], *C[i], *UV[i]))
    for q in Q:
        f.write(struct.pack(">B4I", 4, *q))
        f.write(struct.pack(">i2f", 2, 1.0, 2.0))
    f.write(struct.pack(">4i", 0, 1, 1, 2))
with open(d + "/grid_ascii.ply", "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
            "property ushort red\nproperty ushort green\nproperty ushort blue\n"
            "element face %d\nproperty list char int vertex_index\nend_header\n" % (G * G, len(Q)))
    for i in range(G * G):
        f.write("%r %r %r %d %d %d\n" % (float(V[i, 0]), float(V[i, 1]), float(V[i, 2]), 257 * C[i, 0], 257 * C[i, 1], 257 * C[i, 2]))
    for q in Q:
        f.write("4 %d %d %d %d\n" % tuple(q))
np.save(d + "/V.npy", V.astype(np.float64)); np.save(d + "/T.npy", T)
np.save(d + "/C.npy", C.astype(np.float64) / 255); np.save(d + "/UV.npy", UV.astype(np.float64))
)PY");
  REQUIRE(run("\"" + python() + "\" " + script + " " + dir) == 0);
  const auto V = io::readNpyMatrix<double>(dir + "/V.npy");
  const auto T = io::readNpyMatrix<std::int32_t>(dir + "/T.npy");
  const auto C = io::readNpyMatrix<double>(dir + "/C.npy");
  const auto UV = io::readNpyMatrix<double>(dir + "/UV.npy");
  for (const char* f : {"grid_be.ply", "grid_ascii.ply"}) {
    INFO(f);
    const auto m = io::readMesh(dir + "/" + f);
    REQUIRE(m.numVertices() == 36);
    REQUIRE(m.numFaces() == 50);
    CHECK(m.vertices == V);
    CHECK(m.faces == T);
    REQUIRE(m.hasColors());
    CHECK((m.colors - C).cwiseAbs().maxCoeff() < 1e-12);
    if (std::string(f) == "grid_be.ply") {
      CHECK(m.hasPerVertexUVs());
      CHECK((m.uvs - UV).cwiseAbs().maxCoeff() < 1e-7);
      CHECK(m.hasNormals());
    }
  }
}

TEST_CASE("PLY: corrupt files raise ParseError with line or byte offset", "[io][ply][corrupt]") {
  const std::string asciiHead =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string binHead =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  auto f32 = [](float v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  auto i32 = [](std::int32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  std::string verts;
  for (int i = 0; i < 9; ++i) verts += f32(float(i));
  const std::size_t faceStart = binHead.size() + verts.size();
  const std::vector<Corrupt> cases = {
      {"not ply", "plx\nformat ascii 1.0\nend_header\n", 1, -1},
      {"no end_header", "ply\nformat ascii 1.0\nelement vertex 1\n", 3, -1},
      {"unknown format", "ply\nformat foo 1.0\nend_header\n", 2, -1},
      {"negative count", "ply\nformat ascii 1.0\nelement vertex -5\nend_header\n", 3, -1},
      {"count beyond 2^31", "ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\nend_header\n", 3, -1},
      {"10^9 vertices in a tiny file",
       "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\n"
       "property float z\nend_header\n" + verts, 3, -1},
      {"unknown property type", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n", 4, -1},
      {"binary face index out of range", binHead + verts + "\x03" + i32(0) + i32(1) + i32(7), -1,
       std::int64_t(faceStart + 13)},
      {"binary truncated vertex data", binHead + verts.substr(0, 30), -1, std::int64_t(binHead.size())},
      {"binary face with two vertices", binHead + verts + "\x02" + i32(0) + i32(1) + i32(2), -1,
       std::int64_t(faceStart + 1)},
      {"ascii face index out of range", asciiHead + "0 0 0\n1 0 0\n0 1 0\n3 0 1 10\n", 13, -1},
      {"ascii bad number", asciiHead + "0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", 11, -1},
      {"ascii extra values", asciiHead + "0 0 0 7\n1 0 0\n0 1 0\n3 0 1 2\n", 10, -1},
      {"ascii line ends early", asciiHead + "0 0 0\n1 0\n0 1 0\n3 0 1 2\n", 11, -1},
      {"vertex without z", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n", 3, -1},
      {"float list count", "ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n", 4, -1},
      {"property before element", "ply\nformat ascii 1.0\nproperty float x\nend_header\n", 3, -1},
      {"no vertex element", "ply\nformat ascii 1.0\nend_header\n", -1, -1},
      {"ascii nan", asciiHead + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", 11, -1},
  };
  for (const auto& c : cases) expectCorrupt(c, [](const std::string& d) { return io::parsePLY(d, "bad.ply"); });
}

// ------------------------------------------------------------------------------------ OFF
TEST_CASE("OFF: OFF/COFF/NOFF/STOFF, comments, polygons, 0-255 colors; round trip", "[io][off]") {
  const auto m = io::parseOFF(
      "# a comment\nOFF\n# counts follow\n5 2 0\n0 0 0\n1 0 0\n1 1 0 # trailing comment\n0 1 0\n2 2 2\n"
      "4 0 1 2 3 1 0 0\n3 2 3 4\n",
      "quad.off");
  REQUIRE(m.numVertices() == 5);
  REQUIRE(m.numFaces() == 3);
  CHECK(m.faces.row(1) == Eigen::RowVector3i(0, 2, 3));
  const auto c = io::parseOFF("COFF 3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 51 255\n3 0 1 2\n", "c.off");
  REQUIRE(c.hasColors());
  CHECK(std::abs(c.colors(2, 2) - 0.2) < 1e-12);
  const auto n = io::parseOFF("NOFF\n3 1 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n", "n.off");
  CHECK(n.hasNormals());
  const auto st = io::parseOFF("STCOFF\n3 1 0\n0 0 0 1 0 0 0.1 0.2\n1 0 0 0 1 0 0.3 0.4\n0 1 0 0 0 1 0.5 0.6\n3 0 1 2\n", "st.off");
  REQUIRE(st.hasPerVertexUVs());
  CHECK(st.uvs(2, 1) == 0.6);
  CHECK(st.colors(1, 1) == 1.0);

  auto md = randomMesh<double>(120, 200, 9, false);
  io::writeOFF(tmpPath("rt.off"), md);
  requireSameMesh(md, io::readOFF(tmpPath("rt.off")));
  auto mf = randomMesh<float>(120, 200, 10, false);
  io::writeMesh(tmpPath("rtf.off"), mf);
  requireSameMesh(mf, io::readMesh<float>(tmpPath("rtf.off")));
}

TEST_CASE("OFF: corrupt files raise ParseError at the right line", "[io][off][corrupt]") {
  const std::string h = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
  const std::vector<Corrupt> cases = {
      {"bad keyword", "OFX\n3 1 0\n", 1, -1},
      {"no counts", "OFF\n", 1, -1},
      {"face missing", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n", -1, -1},
      {"counts too large for the file", "OFF\n1000000000 1 0\n0 0 0\n", 2, -1},
      {"negative count", "OFF\n-3 1 0\n", 2, -1},
      {"vertex with two values", "OFF\n3 1 0\n0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 3, -1},
      {"face index out of range", h + "3 0 1 5\n", 6, -1},
      {"face with two vertices", h + "2 0 1\n", 6, -1},
      {"face with fewer indices than its count", h + "4 0 1 2\n", 6, -1},
      {"nan coordinate", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", 4, -1},
      {"bad number", "OFF\n3 1 0\n0 0 0\n1 abc 0\n0 1 0\n3 0 1 2\n", 4, -1},
      {"color above 255", "COFF\n3 1 0\n0 0 0 300 0 0\n1 0 0 0 0 0\n0 1 0 0 0 0\n3 0 1 2\n", -1, -1},
      {"4D OFF", "4OFF\n1 0 0\n0 0 0 0\n", 1, -1},
      {"bad count", "OFF\n3 x 0\n", 2, -1},
      {"negative index", h + "3 0 -1 2\n", 6, -1},
  };
  for (const auto& c : cases) expectCorrupt(c, [](const std::string& d) { return io::parseOFF(d, "bad.off"); });
}

// ------------------------------------------------------------------------------------ all
TEST_CASE("readMesh/writeMesh dispatch on the extension and keep attributes", "[io][mesh]") {
  const auto m = randomMesh<double>(50, 80, 21, false);
  for (const char* ext : {".obj", ".ply", ".off", ".OBJ"}) {
    const std::string p = tmpPath(std::string("dispatch") + ext);
    io::writeMesh(p, m);
    requireSameMesh(m, io::readMesh(p), std::string(ext) == ".ply");
  }
  io::MeshWriteOptions o;
  o.plyFormat = io::PlyFormat::Ascii;
  o.writeColors = false;
  io::writeMesh(tmpPath("dispatch_ascii.ply"), m, o);
  CHECK(readTestFile(tmpPath("dispatch_ascii.ply")).find("format ascii 1.0") != std::string::npos);
  CHECK(!io::readMesh(tmpPath("dispatch_ascii.ply")).hasColors());
  // Writers reject invalid meshes instead of writing them.
  auto bad = m;
  bad.faces(0, 0) = 1000;
  CHECK_THROWS_AS(io::writeMesh(tmpPath("bad.obj"), bad), morphage::InvalidArgument);
  CHECK(!fileExists(tmpPath("bad.obj")));
}

TEST_CASE("Committed real meshes load with their known counts", "[io][data]") {
  // tests/data holds the MediaPipe canonical face mesh (468 vertices, 898 triangles).
  bool found = false;
  for (const char* name : {"canonical_face_mesh.obj", "canonical_face.obj", "face_mesh/canonical_face_model.obj"}) {
    if (!fileExists(dataPath(name))) continue;
    found = true;
    const auto m = io::readMesh(dataPath(name));
    CHECK(m.numVertices() == 468);
    CHECK(m.numFaces() == 898);
    CHECK(m.hasUVs());
    std::string out;
    REQUIRE(runCapture("\"" + cli() + "\" info \"" + dataPath(name) + "\"", out) == 0);
    CHECK(out.find("vertices: 468\n") != std::string::npos);
    CHECK(out.find("triangles: 898\n") != std::string::npos);
  }
  if (!found) WARN("canonical face mesh not committed yet under tests/data");
  // The Cyberware heads: 1,600 vertices each with per-vertex colors, UVs and a texture PNG.
  for (const char* head : {"josie", "paul", "rikk"}) {
    const std::string p = dataPath(std::string("cyberware/") + head + ".obj");
    if (!fileExists(p)) continue;
    INFO(p);
    const auto m = io::readMesh(p);
    CHECK(m.numVertices() == 1600);
    CHECK(m.hasUVs());
    CHECK(m.hasColors());
    REQUIRE(!m.textureFile.empty());
    const auto tex = io::readImage(m.textureFile);
    CHECK(tex.width() == 128);
    CHECK(tex.height() == 128);
    // The converted head survives PLY and OFF round trips with its attributes.
    io::writeMesh(tmpPath(std::string(head) + ".ply"), m);
    requireSameMesh(io::readMesh(tmpPath(std::string(head) + ".ply")), [&] {
      auto q = m;
      q.textureFile.clear();
      return q;
    }(), true);
  }
}

TEST_CASE("CLI: morphage info and convert", "[io][cli]") {
  if (!fileExists(cli())) {
    WARN("morphage CLI not built: " << cli());
    return;
  }
  const auto m = randomMesh<double>(40, 60, 31, true);
  io::writeOBJ(tmpPath("cli.obj"), m);
  std::string out;
  REQUIRE(runCapture("\"" + cli() + "\" info \"" + tmpPath("cli.obj") + "\"", out) == 0);
  CHECK(out.find("vertices: 40\n") != std::string::npos);
  CHECK(out.find("triangles: 60\n") != std::string::npos);
  CHECK(out.find("uvs: per-corner") != std::string::npos);
  CHECK(out.find("normals: yes") != std::string::npos);
  CHECK(out.find("colors: yes") != std::string::npos);
  const Eigen::RowVector3d lo = m.vertices.colwise().minCoeff();
  std::ostringstream bb;
  bb.precision(9);
  bb << "bounding box min: " << lo(0) << " " << lo(1) << " " << lo(2) << "\n";
  CHECK(out.find(bb.str()) != std::string::npos);

  REQUIRE(runCapture("\"" + cli() + "\" convert \"" + tmpPath("cli.obj") + "\" \"" + tmpPath("cli.ply") + "\" --ascii", out) == 0);
  CHECK(readTestFile(tmpPath("cli.ply")).find("format ascii") != std::string::npos);
  requireSameMesh(m, io::readPLY(tmpPath("cli.ply")), true);
  REQUIRE(runCapture("\"" + cli() + "\" convert \"" + tmpPath("cli.ply") + "\" \"" + tmpPath("cli_bin.ply") + "\" --binary", out) == 0);
  CHECK(readTestFile(tmpPath("cli_bin.ply")).find("format binary_little_endian") != std::string::npos);
  REQUIRE(runCapture("\"" + cli() + "\" convert \"" + tmpPath("cli_bin.ply") + "\" \"" + tmpPath("cli.off") + "\"", out) == 0);
  CHECK(out.find("per-corner UVs") != std::string::npos);  // OFF cannot hold them: warned
  const auto off = io::readOFF(tmpPath("cli.off"));
  CHECK(off.vertices == m.vertices);
  CHECK(!off.hasUVs());
  REQUIRE(runCapture("\"" + cli() + "\" info --json \"" + tmpPath("cli.off") + "\"", out) == 0);
  CHECK(out.find("\"triangles\": 60") != std::string::npos);

  // Errors: exit code 1 and the parse position in the message.
  writeTestFile(tmpPath("cli_bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  CHECK(runCapture("\"" + cli() + "\" info \"" + tmpPath("cli_bad.obj") + "\"", out) != 0);
  CHECK(out.find("cli_bad.obj:4:") != std::string::npos);
  CHECK(runCapture("\"" + cli() + "\" convert \"" + tmpPath("cli.obj") + "\" \"" + tmpPath("cli.xyz") + "\"", out) != 0);
  CHECK(runCapture("\"" + cli() + "\" convert \"" + tmpPath("cli.obj") + "\" \"" + tmpPath("cli2.obj") + "\" --ascii", out) != 0);
}
