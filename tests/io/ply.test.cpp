// PLY: round trips in ascii and both binary byte orders, files written by python (struct) with
// quads, extra properties and elements, and corrupt files (ParseError with line or byte offset).
#include <morphage/core/error.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/io/ply.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "io/io_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using namespace morphage_test;
using iotest::TextCorrupt;
using iotest::expectTextCorrupt;
using iotest::randomMesh;
using iotest::requireSameMesh;

// ------------------------------------------------------------------------------------ PLY
TEST_CASE("PLY: write then read in ascii, binary little and big endian", "[io][ply]") {
  for (auto fmt : {PlyFormat::Ascii, PlyFormat::BinaryLittleEndian, PlyFormat::BinaryBigEndian})
    for (bool perCorner : {false, true}) {
      PlyWriteOptions o;
      o.format = fmt;
      const auto md = randomMesh<double>(150, 260, 5, perCorner);
      writePLY(tmpPath("rt.ply"), md, o);
      requireSameMesh(md, readPLY(tmpPath("rt.ply")), true);
      const auto mf = randomMesh<float>(150, 260, 6, perCorner);
      writePLY(tmpPath("rtf.ply"), mf, o);
      requireSameMesh(mf, readPLY<float>(tmpPath("rtf.ply")), true);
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
  const auto V = readNpyMatrix<double>(dir + "/V.npy");
  const auto T = readNpyMatrix<std::int32_t>(dir + "/T.npy");
  const auto C = readNpyMatrix<double>(dir + "/C.npy");
  const auto UV = readNpyMatrix<double>(dir + "/UV.npy");
  for (const char* f : {"grid_be.ply", "grid_ascii.ply"}) {
    INFO(f);
    const auto m = readMesh(dir + "/" + f);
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
  const std::vector<TextCorrupt> cases = {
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
  for (const auto& c : cases) expectTextCorrupt(c, [](const std::string& d) { return parsePLY(d, "bad.ply"); });
}
