// OFF: the OFF/COFF/NOFF/STOFF variants, comments, polygons, 0-255 colours, round trips, and
// corrupt files (ParseError at the line).
#include <morphage/core/error.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/off.hpp>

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

// ------------------------------------------------------------------------------------ OFF
TEST_CASE("OFF: OFF/COFF/NOFF/STOFF, comments, polygons, 0-255 colors; round trip", "[io][off]") {
  const auto m = parseOFF(
      "# a comment\nOFF\n# counts follow\n5 2 0\n0 0 0\n1 0 0\n1 1 0 # trailing comment\n0 1 0\n2 2 2\n"
      "4 0 1 2 3 1 0 0\n3 2 3 4\n",
      "quad.off");
  REQUIRE(m.numVertices() == 5);
  REQUIRE(m.numFaces() == 3);
  CHECK(m.faces.row(1) == Eigen::RowVector3i(0, 2, 3));
  const auto c = parseOFF("COFF 3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 51 255\n3 0 1 2\n", "c.off");
  REQUIRE(c.hasColors());
  CHECK(std::abs(c.colors(2, 2) - 0.2) < 1e-12);
  const auto n = parseOFF("NOFF\n3 1 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n", "n.off");
  CHECK(n.hasNormals());
  const auto st = parseOFF("STCOFF\n3 1 0\n0 0 0 1 0 0 0.1 0.2\n1 0 0 0 1 0 0.3 0.4\n0 1 0 0 0 1 0.5 0.6\n3 0 1 2\n", "st.off");
  REQUIRE(st.hasPerVertexUVs());
  CHECK(st.uvs(2, 1) == 0.6);
  CHECK(st.colors(1, 1) == 1.0);

  auto md = randomMesh<double>(120, 200, 9, false);
  writeOFF(tmpPath("rt.off"), md);
  requireSameMesh(md, readOFF(tmpPath("rt.off")));
  auto mf = randomMesh<float>(120, 200, 10, false);
  writeMesh(tmpPath("rtf.off"), mf);
  requireSameMesh(mf, readMesh<float>(tmpPath("rtf.off")));
}

TEST_CASE("OFF: corrupt files raise ParseError at the right line", "[io][off][corrupt]") {
  const std::string h = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
  const std::vector<TextCorrupt> cases = {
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
  for (const auto& c : cases) expectTextCorrupt(c, [](const std::string& d) { return parseOFF(d, "bad.off"); });
}
