// The committed real data (tests/data, see docs/data.md) loads through the library and has the
// documented counts, attributes and orientation. Counts are cross-checked against an
// independent line count of the files.
#include "conformance/mesh_conformance.hpp"

#include <morphage/geometry/triangle_mesh.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/obj.hpp>

#include <Eigen/Geometry>

#include <fstream>
#include <map>
#include <string>
#include <utility>

#include "support/test_support.hpp"

using namespace morphage;
using morphage_test::dataPath;

namespace {

struct LineCounts {
  std::size_t v = 0, vt = 0, f = 0;
};

// Independent of the OBJ reader: counts records by their keyword.
LineCounts countRecords(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  LineCounts c;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) == 0) ++c.v;
    if (line.rfind("vt ", 0) == 0) ++c.vt;
    if (line.rfind("f ", 0) == 0) ++c.f;
  }
  return c;
}

// Every directed edge at most once: no two neighbouring triangles disagree on orientation.
template <class S>
bool consistentlyOriented(const TriangleMesh<S>& m) {
  std::map<std::pair<int, int>, int> directed;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (++directed[{m.faces(f, k), m.faces(f, (k + 1) % 3)}] > 1) return false;
  return true;
}

template <class S>
Eigen::Vector3d faceNormal(const TriangleMesh<S>& m, Eigen::Index f) {
  const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)).transpose().template cast<double>();
  const Eigen::Vector3d b = m.vertices.row(m.faces(f, 1)).transpose().template cast<double>();
  const Eigen::Vector3d c = m.vertices.row(m.faces(f, 2)).transpose().template cast<double>();
  return (b - a).cross(c - a);
}

}  // namespace

TEST_CASE("data: MediaPipe canonical face mesh", "[data][adaptors]") {
  const std::string path = dataPath("canonical_face.obj");
  const LineCounts lines = countRecords(path);
  CHECK(lines.v == 468);
  CHECK(lines.vt == 468);
  CHECK(lines.f == 898);

  const auto m = readOBJ(path);
  REQUIRE(m.numVertices() == 468);
  REQUIRE(m.numFaces() == 898);
  morphage::conformance::checkMeshAdaptor(m, lines.v, lines.f);
  CHECK(m.hasPerVertexUVs());
  CHECK(m.uvs.minCoeff() >= 0.0);
  CHECK(m.uvs.maxCoeff() <= 1.0);
  CHECK(consistentlyOriented(m));

  // Outward normals face the viewer (+z): the summed area vector points along +z and the face
  // is left-right symmetric (x in [-7.74, 7.74] cm).
  Eigen::Vector3d area = Eigen::Vector3d::Zero();
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) area += 0.5 * faceNormal(m, f);
  CHECK(area.z() > 200.0);  // cm^2
  CHECK(std::abs(area.x()) < 1e-3 * area.z());
  CHECK(m.vertices.col(0).maxCoeff() == Approx(7.743095).margin(1e-6));
  CHECK(m.vertices.col(0).minCoeff() == Approx(-7.743095).margin(1e-6));

  // Texture upright (OBJ: v up): the forehead is higher in v than the chin, and every triangle
  // is counter-clockwise in UV space as it is seen from +z.
  Eigen::Index top = 0, bottom = 0;
  m.vertices.col(1).maxCoeff(&top);
  m.vertices.col(1).minCoeff(&bottom);
  CHECK(m.uvs(top, 1) > m.uvs(bottom, 1) + 0.5);
  int uvCCW = 0;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    const Eigen::Vector2d a = m.uvs.row(m.faces(f, 0)).transpose(), b = m.uvs.row(m.faces(f, 1)).transpose(),
                          c = m.uvs.row(m.faces(f, 2)).transpose();
    const Eigen::Vector2d u = b - a, v = c - a;
    uvCCW += u.x() * v.y() - u.y() * v.x() > 0;
  }
  CHECK(uvCCW == 898);

  // The format-generic entry point reads the same mesh.
  const auto viaReadMesh = readMesh(path);
  CHECK(viaReadMesh.vertices == m.vertices);
  CHECK(viaReadMesh.faces == m.faces);
  CHECK(viaReadMesh.uvs == m.uvs);

  // Float reading gives the same mesh to float precision.
  const auto mf = readOBJ<float>(path);
  CHECK((mf.vertices.cast<double>() - m.vertices).cwiseAbs().maxCoeff() < 1e-5);
  CHECK(mf.faces == m.faces);
}

TEST_CASE("data: Cyberware heads share one 40x40 grid", "[data][adaptors]") {
  TriangleMesh<double> first;
  for (const char* name : {"josie", "paul", "rikk"}) {
    INFO(name);
    const std::string path = dataPath(std::string("cyberware/") + name + ".obj");
    const LineCounts lines = countRecords(path);
    CHECK(lines.v == 1600);
    CHECK(lines.vt == 1600);
    CHECK(lines.f == 2 * 39 * 39);

    const auto m = readOBJ(path);
    REQUIRE(m.numVertices() == 1600);
    REQUIRE(m.numFaces() == 3042);
    morphage::conformance::checkMeshAdaptor(m, 1600, 3042);
    CHECK(m.hasPerVertexUVs());
    REQUIRE(m.hasColors());
    CHECK(m.colors.minCoeff() >= 0.0);
    CHECK(m.colors.maxCoeff() <= 1.0);
    // Skin: on average more red than green than blue.
    const Eigen::Vector3d mean = m.colors.colwise().mean().transpose();
    CHECK(mean.x() > mean.y());
    CHECK(mean.y() > mean.z());
    CHECK(consistentlyOriented(m));

    // Metres: a head is 10-35 cm across; normals point away from the vertical axis.
    const Eigen::Vector3d extent = (m.vertices.colwise().maxCoeff() - m.vertices.colwise().minCoeff()).transpose();
    CHECK(extent.x() > 0.1);
    CHECK(extent.x() < 0.35);
    CHECK(extent.y() > 0.1);
    CHECK(extent.y() < 0.35);
    const Eigen::Vector3d centroid = m.vertices.colwise().mean().transpose();
    int outward = 0;
    for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
      Eigen::Vector3d mid = Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) mid += m.vertices.row(m.faces(f, k)).transpose() / 3.0;
      Eigen::Vector3d radial = mid - centroid;
      radial.y() = 0;
      outward += faceNormal(m, f).dot(radial) > 0;
    }
    CHECK(outward > 0.9 * 3042);

    // The texture the material library names: a 128x128 RGB PNG next to the OBJ.
    CHECK(m.textureFile.size() >= std::string(name).size() + 4);
    CHECK(m.textureFile.substr(m.textureFile.size() - std::string(name).size() - 4) == std::string(name) + ".png");
    const auto tex = readImage(m.textureFile);
    CHECK(tex.width() == 128);
    CHECK(tex.height() == 128);
    CHECK(tex.channels() == 3);

    if (first.numVertices() == 0)
      first = m;
    else
      CHECK(m.faces == first.faces);  // same grid, so the scans are in correspondence
  }
}

// The larger real meshes scripts/fetch-data.sh extracts from Debian's libcgal-demo. Needs
// build/data (not committed), hence [slow]; skips with a WARN when the data were not fetched.
TEST_CASE("data: fetched CGAL meshes", "[data][adaptors][slow]") {
  const std::string dir = std::string(MORPHAGE_FETCHED_DATA_DIR) + "/meshes/";
  struct Expect {
    const char* file;
    std::size_t vertices, faces;
  };
  for (const Expect& e : {Expect{"bunny00.off", 37706, 75408}, Expect{"femur.off", 3897, 7798},
                          Expect{"head.off", 1487, 2918}, Expect{"kitten.off", 5210, 0}}) {
    INFO(e.file);
    const std::string path = dir + e.file;
    if (!morphage_test::fileExists(path)) {
      WARN(path << " missing: run scripts/fetch-data.sh; check skipped");
      continue;
    }
    const auto m = readMesh(path);
    CHECK(m.numVertices() == e.vertices);
    CHECK(m.numFaces() == e.faces);
    morphage::conformance::checkMeshAdaptor(m, e.vertices, e.faces);
  }
}
