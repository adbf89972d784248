// ScanTransfer (aging/scan_transfer.hpp) on a flat square template with a known border: the
// weights follow the documented bands at the defaults and at other widths, vertices beyond them
// are copied bit for bit, and the change is the barycentric interpolation at the closest point.
#include <morphage/aging/scan_transfer.hpp>

#include <cmath>

#include "support/test_support.hpp"

namespace {

/// The unit square z = 0 as an n x n grid of vertices (its open border is the square's outline).
morphage::TriangleMesh<double> scanTransferSquare(int n) {
  morphage::TriangleMesh<double> m;
  m.vertices.resize(n * n, 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) m.vertices.row(j * n + i) << double(i) / (n - 1), double(j) / (n - 1), 0.0;
  m.faces.resize(2 * (n - 1) * (n - 1), 3);
  for (int j = 0, r = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i;
      m.faces.row(r++) << a, a + 1, a + n + 1;
      m.faces.row(r++) << a, a + n + 1, a + n;
    }
  return m;
}

/// The documented weight of a point at border distance b and height d (square of diagonal sqrt 2).
double scanTransferWeight(double b, double d, const morphage::ScanTransferOptions& o) {
  const double diag = std::sqrt(2.0), full = o.fullDistance * diag, fade = o.fadeDistance * diag;
  const double wd = d <= full ? 1.0 : 1.0 - morphage::ScanTransfer::smoothstep((d - full) / (fade - full));
  return morphage::ScanTransfer::smoothstep(b / (o.borderBand * diag)) * wd;
}

}  // namespace

TEST_CASE("ScanTransfer: weights follow the border and distance bands, at the defaults and other widths", "[aging][scan]") {
  const auto square = scanTransferSquare(21);
  for (const morphage::ScanTransferOptions o :
       {morphage::ScanTransferOptions{}, morphage::ScanTransferOptions{0.15, 0.01, 0.04}, morphage::ScanTransferOptions{0.03, 0.0, 0.1}}) {
    // Points over the square at border distances 0..0.5 and heights 0..0.2.
    morphage::PointMatrix<double> P(0, 3);
    std::vector<std::pair<double, double>> bd;
    for (double x : {0.0, 0.02, 0.05, 0.1, 0.2, 0.35, 0.5})
      for (double z : {0.0, 0.01, 0.03, 0.06, 0.2}) {
        P.conservativeResize(P.rows() + 1, 3);
        P.row(P.rows() - 1) << x, 0.5, z;
        bd.push_back({x, z});
      }
    const morphage::ScanTransfer t(square, P, o);
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      INFO("border " << bd[std::size_t(i)].first << ", height " << bd[std::size_t(i)].second);
      CHECK(t.weights()(i) == Approx(scanTransferWeight(bd[std::size_t(i)].first, bd[std::size_t(i)].second, o)).margin(1e-12));
    }
    // A change of (0, 0, 1) everywhere moves each point by its weight; weight 0 is bitwise untouched.
    const morphage::PointMatrix<double> delta = morphage::PointMatrix<double>::Constant(square.vertices.rows(), 3, 0.0).rowwise() +
                                                Eigen::RowVector3d(0, 0, 1);
    const morphage::PointMatrix<double> moved = t.apply(P, delta);
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      if (t.weights()(i) == 0) CHECK((moved.row(i).array() == P.row(i).array()).all());
      else CHECK(moved(i, 2) - P(i, 2) == Approx(t.weights()(i)).margin(1e-12));
    }
  }
  CHECK_THROWS_AS(morphage::ScanTransfer(square, morphage::PointMatrix<double>::Zero(1, 3), {0.15, 0.01, 0.1}),
                  morphage::InvalidArgument);  // bands wider than 20 % together
}

TEST_CASE("ScanTransfer: the change is the barycentric interpolation at the closest point", "[aging][scan]") {
  const auto square = scanTransferSquare(5);
  morphage::PointMatrix<double> delta(square.vertices.rows(), 3);
  for (Eigen::Index v = 0; v < delta.rows(); ++v)  // linear in x and y: interpolation is exact
    delta.row(v) << 0.1 * square.vertices(v, 0), -0.2 * square.vertices(v, 1), 0.3 * square.vertices(v, 0) + 0.05;
  morphage::PointMatrix<double> P(1, 3);
  P << 0.43, 0.61, 0.0;
  const morphage::ScanTransfer t(square, P);
  REQUIRE(t.weights()(0) == Approx(1.0));
  const Eigen::RowVector3d got = t.apply(P, delta).row(0) - P.row(0);
  CHECK(got(0) == Approx(0.1 * 0.43));
  CHECK(got(1) == Approx(-0.2 * 0.61));
  CHECK(got(2) == Approx(0.3 * 0.43 + 0.05));
}
