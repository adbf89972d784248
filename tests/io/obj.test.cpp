// OBJ: every corner form, seams and per-corner UVs, colours and continuation lines, exact number
// parsing, chunked reading, round trips, materials and corrupt files (ParseError at the line).
#include <morphage/core/error.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/obj.hpp>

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

TEST_CASE("OBJ: corners v, v/vt, v//vn, v/vt/vn, negative indices, fan triangulation", "[io][obj]") {
  const std::string obj =
      "# test\nmtllib none.mtl\no thing\ng group\ns 1\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 1\n"
      "vn 0 0 1\n"
      "f 1/1/1 2/2/1 3/3/1 4/4/1   # a quad\n"
      "f -2/-2/-1 -3/-3/-1 -1/-1/-1\n";  // relative: vertices 4, 3, 5
  const auto m = parseOBJ(obj, "mem.obj");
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

  const auto p = parseOBJ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 2 2\nf 1 2 3 4 5\n", "pent.obj");
  REQUIRE(p.numFaces() == 3);
  CHECK(p.faces.row(2) == Eigen::RowVector3i(0, 3, 4));
  CHECK(!p.hasUVs());
  const auto n = parseOBJ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 2\nf 1//1 2//1 3//1\n", "vn.obj");
  CHECK(n.normals.row(1) == Eigen::RowVector3d(0, 0, 2));  // consistent normals kept as written
}

TEST_CASE("OBJ: seams give per-corner UVs, inconsistent normals are averaged", "[io][obj]") {
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.9 0.9\n"
      "vn 1 0 0\nvn 0 1 0\n"
      "f 1/1/1 2/2/1 3/3/1\nf 1/1/2 3/5/2 4/4/2\n";
  const auto m = parseOBJ(obj, "seam.obj");
  REQUIRE(m.uvFaces.rows() == 2);
  CHECK(m.uvs.rows() == 5);
  CHECK(m.uvFaces.row(1) == Eigen::RowVector3i(0, 4, 3));
  CHECK(!m.hasPerVertexUVs());
  const double s = std::sqrt(0.5);
  CHECK(m.normals.row(0).isApprox(Eigen::RowVector3d(s, s, 0)));
  CHECK(m.normals.row(1) == Eigen::RowVector3d(1, 0, 0));
  CHECK(m.normals.row(3) == Eigen::RowVector3d(0, 1, 0));
  // Some corners without vt: they share an extra (0, 0) coordinate.
  const auto mix = parseOBJ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0.5 0.5\nf 1/1 2/1 3/1\nf 2 4 3\n", "mix.obj");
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
  const auto m = parseOBJ(obj, "c.obj");
  REQUIRE(m.numVertices() == 4);
  REQUIRE(m.numFaces() == 1);
  CHECK(m.vertices.row(2) == Eigen::RowVector3d(0, 1, 0));
  CHECK(!m.hasColors());
  CHECK(m.uvs(0, 0) == 0.25);
  CHECK(m.uvs(0, 1) == 0.0);
  const auto c = parseOBJ("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 0.5\nf 1 2 3\n", "c2.obj");
  REQUIRE(c.hasColors());
  CHECK(c.colors.row(2) == Eigen::RowVector3d(0, 0, 0.5));
}

TEST_CASE("OBJ: numbers are parsed exactly (correct rounding)", "[io][obj]") {
  Random rng(7);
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
  const auto m = parseOBJ(obj, "num.obj");
  REQUIRE(m.vertices.size() == Eigen::Index(expect.size()));
  int bad = 0;
  for (std::size_t i = 0; i < expect.size(); ++i) bad += m.vertices(Eigen::Index(i / 3), Eigen::Index(i % 3)) != expect[i];
  CHECK(bad == 0);
}

TEST_CASE("OBJ: chunked file reading equals in-memory parsing, across chunk boundaries", "[io][obj]") {
  auto m = randomMesh<double>(300, 500, 11, false);
  std::string text = encodeOBJ(m);
  text += "f 1 \\\n 2 \\\n 3\n";  // a continued record that chunks must not split
  const auto whole = parseOBJ(text, "whole.obj");
  const std::string path = tmpPath("chunks.obj");
  writeTestFile(path, text);
  for (std::size_t chunk : {std::size_t(7), std::size_t(64), std::size_t(1000)}) {
    morphage::detail::ObjParser<double> P;
    P.name = path;
    morphage::detail::forEachChunk(path, [&](const char* b, const char* e) { P.feed(b, e); }, chunk);
    requireSameMesh(whole, P.finish());
  }
  requireSameMesh(whole, readOBJ(path));
  CHECK(whole.numFaces() == 501);
}

TEST_CASE("OBJ: write then read gives the same mesh (double and float)", "[io][obj]") {
  for (bool perCorner : {false, true}) {
    const auto md = randomMesh<double>(200, 350, 3, perCorner);
    writeOBJ(tmpPath("rt.obj"), md);
    requireSameMesh(md, readOBJ(tmpPath("rt.obj")));
    const auto mf = randomMesh<float>(200, 350, 4, perCorner);
    writeOBJ(tmpPath("rtf.obj"), mf);
    requireSameMesh(mf, readOBJ<float>(tmpPath("rtf.obj")));
  }
}

TEST_CASE("OBJ: mtllib/usemtl/map_Kd give the texture file, written back through a .mtl", "[io][obj]") {
  const std::string dir = tmpPath("objtex");
  run("mkdir -p " + dir + "/sub");
  writeTestFile(dir + "/sub/lib.mtl", "newmtl other\nmap_Kd wrong.png\nnewmtl skin\nKd 1 1 1\nmap_Kd -s 1 1 1 tex/skin.png\n");
  writeTestFile(dir + "/sub/face.obj", "mtllib lib.mtl\nusemtl skin\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
  const auto m = readOBJ(dir + "/sub/face.obj");
  CHECK(m.textureFile == dir + "/sub/tex/skin.png");
  writeOBJ(dir + "/out.obj", m);
  CHECK(readTestFile(dir + "/out.mtl").find("map_Kd sub/tex/skin.png\n") != std::string::npos);  // relative to out.obj
  const auto back = readOBJ(dir + "/out.obj");
  CHECK(back.textureFile == dir + "/sub/tex/skin.png");
  // A missing material library only loses the texture.
  writeTestFile(dir + "/nolib.obj", "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  CHECK(readOBJ(dir + "/nolib.obj").textureFile.empty());
}

TEST_CASE("OBJ: corrupt files raise ParseError at the right line", "[io][obj][corrupt]") {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const std::vector<TextCorrupt> cases = {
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
  for (const auto& c : cases) expectTextCorrupt(c, [](const std::string& d) { return parseOBJ(d, "bad.obj"); });
  CHECK_THROWS_AS(readOBJ(tmpPath("does_not_exist.obj")), IOError);
  CHECK_THROWS_AS(readMesh(tmpPath("does_not_exist.ply")), IOError);
  CHECK_THROWS_AS(readMesh(tmpPath("mesh.xyz")), InvalidArgument);
}
