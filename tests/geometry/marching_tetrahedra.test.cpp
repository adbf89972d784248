// Iso-surface extraction (marching tetrahedra) of analytic volumes and the Inrimage reader.
#include <morphage/geometry/marching_tetrahedra.hpp>
#include <morphage/io/inr.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <map>
#include <utility>

#include "support/test_support.hpp"

namespace {

// f = R - |x - c| sampled on an n^3 grid with the given spacing: positive inside the sphere.
std::vector<float> sphereVolume(std::size_t n, const Eigen::Vector3d& h, const Eigen::Vector3d& c, double R) {
  std::vector<float> v(n * n * n);
  for (std::size_t z = 0; z < n; ++z)
    for (std::size_t y = 0; y < n; ++y)
      for (std::size_t x = 0; x < n; ++x)
        v[x + n * (y + n * z)] = float(R - (Eigen::Vector3d(double(x) * h(0), double(y) * h(1), double(z) * h(2)) - c).norm());
  return v;
}

std::string inrHeader(const std::string& lines) {
  std::string h = "#INRIMAGE-4#{\n" + lines;
  const std::size_t len = ((h.size() + 4 + 255) / 256) * 256;
  h.append(len - h.size() - 4, '\n');
  return h + "##}\n";
}

}  // namespace

TEST_CASE("marchingTetrahedra: sphere is accurate, closed and outward oriented", "[geometry][iso]") {
  const Eigen::Vector3d h = GENERATE(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(0.8, 1.0, 1.3));
  const std::size_t n = 24;
  const Eigen::Vector3d c = h * 11.5 + Eigen::Vector3d(0.13, -0.07, 0.05);
  const double R = 8.0;
  const auto mesh = morphage::marchingTetrahedra<double>(sphereVolume(n, h, c, R), {{n, n, n}}, h, 0.0);
  REQUIRE(mesh.numFaces() > 500);
  const double voxel = h.maxCoeff();

  // Positions: linear interpolation of the distance along edges of length <= |h| deviates by
  // about |h|^2 / (8 R), i.e. a small fraction of a voxel.
  double worst = 0;
  for (Eigen::Index i = 0; i < mesh.vertices.rows(); ++i)
    worst = std::max(worst, std::abs((mesh.vertices.row(i).transpose() - c).norm() - R));
  CHECK(worst < 0.1 * voxel);

  // Closed and consistently oriented: every directed edge appears once and its reverse once.
  std::map<std::pair<int, int>, int> directed;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++directed[{mesh.faces(f, k), mesh.faces(f, (k + 1) % 3)}];
  std::size_t bad = 0;
  for (const auto& e : directed)
    if (e.second != 1 || directed.count({e.first.second, e.first.first}) == 0 ||
        directed.at({e.first.second, e.first.first}) != 1)
      ++bad;
  CHECK(bad == 0);
  // Euler characteristic of a sphere: V - E + F = 2.
  const long E = long(directed.size()) / 2;
  CHECK(long(mesh.numVertices()) - E + long(mesh.numFaces()) == 2);

  // Outward: enclosed signed volume matches the ball, and each sizeable triangle faces away from c.
  double vol = 0;
  std::size_t inward = 0;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose() - c;
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1)).transpose() - c;
    const Eigen::Vector3d d = mesh.vertices.row(mesh.faces(f, 2)).transpose() - c;
    const Eigen::Vector3d nrm = (b - a).cross(d - a);
    vol += a.dot(b.cross(d)) / 6;
    if (nrm.norm() > 1e-3 * voxel * voxel && nrm.normalized().dot(((a + b + d) / 3).normalized()) < 0.5) ++inward;
  }
  const double ball = 4.0 / 3.0 * M_PI * R * R * R;
  CHECK(std::abs(vol - ball) / ball < 0.02);
  CHECK(inward == 0);
}

TEST_CASE("marchingTetrahedra: a shape cut by the grid border is capped and closed", "[geometry][iso]") {
  // Half of the sphere lies outside the grid: the virtual border layer closes it.
  const std::size_t n = 12;
  const Eigen::Vector3d h(1, 1, 1);
  const auto mesh = morphage::marchingTetrahedra<float>(sphereVolume(n, h, Eigen::Vector3d(0.3, 5.5, 5.5), 4.0), {{n, n, n}}, h, 0.0);
  std::map<std::pair<int, int>, int> undirected;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      int a = mesh.faces(f, k), b = mesh.faces(f, (k + 1) % 3);
      ++undirected[{std::min(a, b), std::max(a, b)}];
    }
  for (const auto& e : undirected) REQUIRE(e.second == 2);
  CHECK(mesh.vertices.col(0).minCoeff() < 0.0f);  // the cap sits in the border layer
  CHECK_THROWS_AS(morphage::marchingTetrahedra<double>(std::vector<float>(7), {{2, 2, 2}}, h, 0.0), morphage::InvalidArgument);
}

TEST_CASE("Inrimage: round trip, endianness, and header errors", "[io][inr]") {
  // A 3x2x2 float volume, x fastest, little endian (CPU=decm).
  std::vector<float> vals(12);
  for (std::size_t i = 0; i < vals.size(); ++i) vals[i] = float(i) * 0.5f - 1.0f;
  const std::string hdr = "XDIM=3\nYDIM=2\nZDIM=2\nVDIM=1\nTYPE=float\nPIXSIZE=32 bits\nSCALE=2**0\nCPU=decm\nVX=0.5\nVY=0.75\nVZ=2\n";
  std::string file = inrHeader(hdr);
  REQUIRE(file.size() == 256);
  std::string data(vals.size() * 4, '\0');
  for (std::size_t i = 0; i < vals.size(); ++i) {
    std::uint32_t u;
    std::memcpy(&u, &vals[i], 4);
    for (int b = 0; b < 4; ++b) data[4 * i + std::size_t(b)] = char((u >> (8 * b)) & 0xff);  // little endian
  }
  const auto v = morphage::io::parseInr(file + data);
  CHECK(v.dims == std::array<std::size_t, 3>{{3, 2, 2}});
  CHECK(v.voxelSize.isApprox(Eigen::Vector3d(0.5, 0.75, 2)));
  REQUIRE(v.values.size() == 12);
  CHECK(v.at(2, 1, 1) == vals[11]);
  CHECK(v.at(1, 0, 1) == vals[7]);

  // Big endian 16-bit signed (CPU=sun): bytes 0xff 0xfe = -2.
  std::string be = inrHeader("XDIM=2\nYDIM=1\nZDIM=1\nTYPE=signed fixed\nPIXSIZE=16 bits\nCPU=sun\n");
  be += std::string("\xff\xfe\x01\x00", 4);
  const auto w = morphage::io::parseInr(be);
  CHECK(w.values[0] == -2.0f);
  CHECK(w.values[1] == 256.0f);

  auto offsetOf = [](const std::string& bytes) -> std::int64_t {
    try {
      morphage::io::parseInr(bytes, "t.inr");
    } catch (const morphage::ParseError& e) {
      return e.byteOffset();
    }
    return -100;  // did not throw
  };
  // Bad magic, truncated, and overlong data.
  CHECK(offsetOf("#INRIMAGE-3#{\n" + file.substr(14) + data) == 0);
  CHECK(offsetOf(file + data.substr(0, 40)) == 256);
  CHECK(offsetOf(file + data + "x") == 256);
  CHECK(offsetOf(file.substr(0, 200)) == 0);
  // Missing terminator.
  std::string noEnd = file;
  noEnd[253] = '\n';
  CHECK(offsetOf(noEnd + data) >= 0);
  // Bad values: the offset is the one of the offending header line.
  const std::string badType = inrHeader("XDIM=3\nYDIM=2\nZDIM=2\nTYPE=complex\nPIXSIZE=32 bits\n");
  CHECK(offsetOf(badType + data) == std::int64_t(badType.find("TYPE=")));
  const std::string badCpu = inrHeader("XDIM=3\nYDIM=2\nZDIM=2\nTYPE=float\nPIXSIZE=32 bits\nCPU=vax\n");
  CHECK(offsetOf(badCpu + data) == std::int64_t(badCpu.find("CPU=")));
  const std::string badDim = inrHeader("XDIM=3x\nYDIM=2\nZDIM=2\nTYPE=float\nPIXSIZE=32 bits\n");
  CHECK(offsetOf(badDim + data) == std::int64_t(badDim.find("XDIM=")));
  const std::string noZ = inrHeader("XDIM=3\nYDIM=2\nTYPE=float\nPIXSIZE=32 bits\n");
  CHECK(offsetOf(noZ + data) >= 0);
  const std::string badPix = inrHeader("XDIM=3\nYDIM=2\nZDIM=2\nTYPE=float\nPIXSIZE=16 bits\n");
  CHECK(offsetOf(badPix + data) == std::int64_t(badPix.find("PIXSIZE=")));
  CHECK_THROWS_AS(morphage::io::readInr(morphage_test::tmpPath("does_not_exist.inr")), morphage::IOError);
}
