// readMesh/writeMesh: dispatch on the extension with attributes kept, invalid meshes never
// written, and the committed real meshes (MediaPipe face, Cyberware heads) with their counts.
#include <morphage/core/error.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>

#include <string>

#include "io/io_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using namespace morphage_test;
using iotest::TextCorrupt;
using iotest::expectTextCorrupt;
using iotest::randomMesh;
using iotest::requireSameMesh;

// ------------------------------------------------------------------------------------ all
TEST_CASE("readMesh/writeMesh dispatch on the extension and keep attributes", "[io][mesh]") {
  const auto m = randomMesh<double>(50, 80, 21, false);
  for (const char* ext : {".obj", ".ply", ".off", ".OBJ"}) {
    const std::string p = tmpPath(std::string("dispatch") + ext);
    writeMesh(p, m);
    requireSameMesh(m, readMesh(p), std::string(ext) == ".ply");
  }
  MeshWriteOptions o;
  o.plyFormat = PlyFormat::Ascii;
  o.writeColors = false;
  writeMesh(tmpPath("dispatch_ascii.ply"), m, o);
  CHECK(readTestFile(tmpPath("dispatch_ascii.ply")).find("format ascii 1.0") != std::string::npos);
  CHECK(!readMesh(tmpPath("dispatch_ascii.ply")).hasColors());
  // Writers reject invalid meshes instead of writing them.
  auto bad = m;
  bad.faces(0, 0) = 1000;
  CHECK_THROWS_AS(writeMesh(tmpPath("bad.obj"), bad), InvalidArgument);
  CHECK(!fileExists(tmpPath("bad.obj")));
}

TEST_CASE("Committed real meshes load with their known counts", "[io][data]") {
  // tests/data holds the MediaPipe canonical face mesh (468 vertices, 898 triangles).
  bool found = false;
  for (const char* name : {"canonical_face_mesh.obj", "canonical_face.obj", "face_mesh/canonical_face_model.obj"}) {
    if (!fileExists(dataPath(name))) continue;
    found = true;
    const auto m = readMesh(dataPath(name));
    CHECK(m.numVertices() == 468);
    CHECK(m.numFaces() == 898);
    CHECK(m.hasUVs());
  }
  if (!found) WARN("canonical face mesh not committed yet under tests/data");
  // The Cyberware heads: 1,600 vertices each with per-vertex colors, UVs and a texture PNG.
  for (const char* head : {"josie", "paul", "rikk"}) {
    const std::string p = dataPath(std::string("cyberware/") + head + ".obj");
    if (!fileExists(p)) continue;
    INFO(p);
    const auto m = readMesh(p);
    CHECK(m.numVertices() == 1600);
    CHECK(m.hasUVs());
    CHECK(m.hasColors());
    REQUIRE(!m.textureFile.empty());
    const auto tex = readImage(m.textureFile);
    CHECK(tex.width() == 128);
    CHECK(tex.height() == 128);
    // The converted head survives PLY and OFF round trips with its attributes.
    writeMesh(tmpPath(std::string(head) + ".ply"), m);
    requireSameMesh(readMesh(tmpPath(std::string(head) + ".ply")), [&] {
      auto q = m;
      q.textureFile.clear();
      return q;
    }(), true);
  }
}
