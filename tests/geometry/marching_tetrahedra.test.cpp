// Iso-surface extraction (marching tetrahedra) of analytic volumes: accuracy, closedness,
// orientation, capping at the grid border.
#include <morphage/core/constants.hpp>
#include <morphage/geometry/marching_tetrahedra.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <utility>
#include <vector>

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
  const double ball = 4.0 / 3.0 * morphage::kPi * R * R * R;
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
