// The `morphage info` and `morphage convert` commands, driven as users drive them, on meshes,
// images and NPY files: printed properties, conversions between formats, exit codes and parse
// positions on bad input.
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/io/obj.hpp>
#include <morphage/io/off.hpp>
#include <morphage/io/ply.hpp>
#include <morphage/io/image_io.hpp>

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "io/io_support.hpp"
#include "support/test_support.hpp"

using iotest::pattern16;
using iotest::randomMesh;
using iotest::requireSameMesh;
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

}  // namespace

TEST_CASE("Committed real meshes: morphage info prints their known counts", "[io][cli][data]") {
  const std::string path = dataPath("canonical_face.obj");  // MediaPipe: 468 vertices, 898 triangles
  if (!fileExists(path)) {
    WARN("canonical face mesh not committed yet under tests/data");
    return;
  }
  std::string out;
  REQUIRE(runCapture("\"" + cli() + "\" info \"" + path + "\"", out) == 0);
  CHECK(out.find("vertices: 468\n") != std::string::npos);
  CHECK(out.find("triangles: 898\n") != std::string::npos);
}

TEST_CASE("CLI: morphage info and convert", "[io][cli]") {
  if (!fileExists(cli())) {
    WARN("morphage CLI not built: " << cli());
    return;
  }
  const auto m = randomMesh<double>(40, 60, 31, true);
  morphage::writeOBJ(tmpPath("cli.obj"), m);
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
  requireSameMesh(m, morphage::readPLY(tmpPath("cli.ply")), true);
  REQUIRE(runCapture("\"" + cli() + "\" convert \"" + tmpPath("cli.ply") + "\" \"" + tmpPath("cli_bin.ply") + "\" --binary", out) == 0);
  CHECK(readTestFile(tmpPath("cli_bin.ply")).find("format binary_little_endian") != std::string::npos);
  REQUIRE(runCapture("\"" + cli() + "\" convert \"" + tmpPath("cli_bin.ply") + "\" \"" + tmpPath("cli.off") + "\"", out) == 0);
  CHECK(out.find("per-corner UVs") != std::string::npos);  // OFF cannot hold them: warned
  const auto off = morphage::readOFF(tmpPath("cli.off"));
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

TEST_CASE("CLI: morphage info on images and NPY files", "[io][cli]") {
  if (!fileExists(cli())) {
    WARN("morphage CLI not built: " << cli());
    return;
  }
  morphage::writePNG(tmpPath("cli16.png"), pattern16(33, 21, 3));
  std::vector<float> a(2 * 3 * 4, 1.0f);
  morphage::writeNpy(tmpPath("cli.npy"), a.data(), {2, 3, 4}, true);
  const std::string out1 = tmpPath("cli_info_png.txt"), out2 = tmpPath("cli_info_npy.txt");
  REQUIRE(run("\"" + cli() + "\" info \"" + tmpPath("cli16.png") + "\" >" + out1) == 0);
  const std::string s1 = readTestFile(out1);
  CHECK(s1.find("width: 33\n") != std::string::npos);
  CHECK(s1.find("height: 21\n") != std::string::npos);
  CHECK(s1.find("channels: 3\n") != std::string::npos);
  CHECK(s1.find("bit depth: 16\n") != std::string::npos);
  REQUIRE(run("\"" + cli() + "\" info \"" + tmpPath("cli.npy") + "\" >" + out2) == 0);
  const std::string s2 = readTestFile(out2);
  CHECK(s2.find("dtype: float32\n") != std::string::npos);
  CHECK(s2.find("shape: (2, 3, 4)\n") != std::string::npos);
  CHECK(s2.find("order: F") != std::string::npos);
  writeTestFile(tmpPath("cli_bad.png"), "\x89PNG\r\n\x1a\n\x00\x00");
  CHECK(run("\"" + cli() + "\" info \"" + tmpPath("cli_bad.png") + "\" >/dev/null 2>&1") != 0);
}
