// Mean curvature flow of depth maps against a brute-force solve of the same semi-implicit scheme,
// its analytic behaviour (planes, a spherical cap), and depth <-> geometry map conversion.
#include <morphage/core/random.hpp>
#include <morphage/registration/mean_curvature_flow.hpp>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <cmath>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;

namespace {
// Brute-force reference of the same semi-implicit discretisation: dense matrix, dense LU.
std::vector<double> mcfReference(std::vector<double> U, const std::vector<int>& valid, int w, int h, int steps, double tau, double sp) {
  const int n = w * h;
  auto at = [&](int x, int y) { return y * w + x; };
  for (int s = 0; s < steps; ++s) {
    std::vector<double> Q(std::size_t(n), 1.0);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (!valid[std::size_t(at(x, y))]) continue;
        auto v = [&](int xx, int yy) { return xx >= 0 && yy >= 0 && xx < w && yy < h && valid[std::size_t(at(xx, yy))]; };
        auto u = [&](int xx, int yy) { return U[std::size_t(at(xx, yy))]; };
        double gx = 0, gy = 0;
        if (v(x - 1, y) && v(x + 1, y)) gx = (u(x + 1, y) - u(x - 1, y)) / (2 * sp);
        else if (v(x + 1, y)) gx = (u(x + 1, y) - u(x, y)) / sp;
        else if (v(x - 1, y)) gx = (u(x, y) - u(x - 1, y)) / sp;
        if (v(x, y - 1) && v(x, y + 1)) gy = (u(x, y + 1) - u(x, y - 1)) / (2 * sp);
        else if (v(x, y + 1)) gy = (u(x, y + 1) - u(x, y)) / sp;
        else if (v(x, y - 1)) gy = (u(x, y) - u(x, y - 1)) / sp;
        Q[std::size_t(at(x, y))] = std::sqrt(1 + gx * gx + gy * gy);
      }
    Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    for (int p = 0; p < n; ++p)
      if (valid[std::size_t(p)]) {
        A(p, p) = 1.0 / Q[std::size_t(p)];
        b(p) = U[std::size_t(p)] / Q[std::size_t(p)];
      }
    const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int p = at(x, y);
        if (!valid[std::size_t(p)]) continue;
        for (int k = 0; k < 4; ++k) {
          const int xx = x + dx[k], yy = y + dy[k];
          if (xx < 0 || yy < 0 || xx >= w || yy >= h || !valid[std::size_t(at(xx, yy))]) continue;
          const int q = at(xx, yy);
          const double g = tau / (sp * sp) * 2.0 / (Q[std::size_t(p)] + Q[std::size_t(q)]);
          A(p, p) += g;
          A(p, q) -= g;
        }
      }
    const Eigen::VectorXd X = A.partialPivLu().solve(b);
    for (int p = 0; p < n; ++p)
      if (valid[std::size_t(p)]) U[std::size_t(p)] = X(p);
  }
  return U;
}
}  // namespace

TEST_CASE("Mean curvature flow matches a brute-force solve of the same scheme on small grids", "[registration][mcf]") {
  Random rng(5);
  for (int trial = 0; trial < 3; ++trial) {
    const int w = 9 + trial, h = 7;
    Image<double> D(std::size_t(w), std::size_t(h), 1, 0.0);
    Image<std::uint8_t> M(std::size_t(w), std::size_t(h), 1, 1);
    std::vector<double> U(std::size_t(w * h));
    std::vector<int> valid(std::size_t(w * h), 1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double v = 3.0 * std::sin(0.7 * x) * std::cos(0.5 * y) + rng.normal(0, 0.5);
        D(std::size_t(x), std::size_t(y)) = v;
        U[std::size_t(y * w + x)] = v;
        if ((x == 4 && y >= 2 && y <= 4) || (x == 0 && y == 0) || rng.uniform() < 0.08) {  // holes
          M(std::size_t(x), std::size_t(y)) = 0;
          valid[std::size_t(y * w + x)] = 0;
        }
      }
    MeanCurvatureFlowOptions o;
    o.iterations = 10;
    o.step = 0.3 + trial;  // large steps on purpose: the scheme is stable for any step
    o.spacing = 0.8;
    const auto rep = meanCurvatureFlow(D.view(), M.view(), o);
    CHECK(rep.converged);
    const auto ref = mcfReference(U, valid, w, h, o.iterations, o.step, o.spacing);
    double maxDiff = 0, lo = 1e300, hi = -1e300, lo0 = 1e300, hi0 = -1e300;
    for (int p = 0; p < w * h; ++p) {
      maxDiff = std::max(maxDiff, std::abs(D.pixels()[std::size_t(p)] - ref[std::size_t(p)]));
      if (valid[std::size_t(p)]) {
        lo = std::min(lo, D.pixels()[std::size_t(p)]);
        hi = std::max(hi, D.pixels()[std::size_t(p)]);
        lo0 = std::min(lo0, U[std::size_t(p)]);
        hi0 = std::max(hi0, U[std::size_t(p)]);
      } else {
        CHECK(D.pixels()[std::size_t(p)] == U[std::size_t(p)]);  // missing data untouched
      }
    }
    CHECK(maxDiff < 1e-8);
    CHECK(lo >= lo0 - 1e-9);  // discrete maximum principle
    CHECK(hi <= hi0 + 1e-9);
  }
}

TEST_CASE("Mean curvature flow: planes stay, a spherical cap sinks at speed 2/R, 100 x 0.02 is stable", "[registration][mcf]") {
  const int n = 61;
  Image<float> plane(n, n, 1, 0.f);
  Image<std::uint8_t> M(n, n, 1, 1);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) plane(std::size_t(x), std::size_t(y)) = float(0.3 * x - 0.7 * y + 2);
  const Image<float> plane0 = plane;
  meanCurvatureFlow(plane.view(), M.view());
  // away from the map's edge (zero-flux boundary, which bends a plane there) the plane stays
  for (std::size_t y = 12; y + 12 < std::size_t(n); ++y)
    for (std::size_t x = 12; x + 12 < std::size_t(n); ++x) CHECK(plane(x, y) == Approx(plane0(x, y)).margin(1e-4));

  // cap of a sphere of radius R = 40 px: the apex sinks by about 2/R per unit time (graph MCF at a
  // horizontal tangent); 100 steps of 0.02 = time 2 -> R - sqrt(R^2 - 4t) = 0.1003
  Image<double> cap(n, n, 1, 0.0);
  Image<std::uint8_t> Mc(n, n, 1, 0);
  const double R = 40;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double dx = x - 30, dy = y - 30;
      if (dx * dx + dy * dy > 28 * 28) continue;
      cap(std::size_t(x), std::size_t(y)) = std::sqrt(R * R - dx * dx - dy * dy);
      Mc(std::size_t(x), std::size_t(y)) = 1;
    }
  const double apex0 = cap(30, 30);
  MeanCurvatureFlowOptions o;  // thesis defaults: 100 iterations, step 0.02
  const auto rep = meanCurvatureFlow(cap.view(), Mc.view(), o);
  CHECK(rep.iterations == 100);
  const double sink = apex0 - cap(30, 30);
  CHECK(sink == Approx(R - std::sqrt(R * R - 4 * 2.0)).epsilon(0.03));
  // noisy depth with a hole: finite, smoother, untouched hole
  Random rng(1);
  Image<double> noisy(n, n, 1, 0.0);
  Image<std::uint8_t> Mh(n, n, 1, 1);
  for (std::size_t i = 0; i < noisy.size(); ++i) noisy.pixels()[i] = 50 + rng.normal(0, 1.0);
  for (int y = 20; y < 30; ++y)
    for (int x = 20; x < 35; ++x) Mh(std::size_t(x), std::size_t(y)) = 0;
  auto roughness = [&](const Image<double>& I) {
    double s = 0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x + 1 < n; ++x)
        if (Mh(std::size_t(x), std::size_t(y)) && Mh(std::size_t(x + 1), std::size_t(y))) s += std::pow(I(std::size_t(x + 1), std::size_t(y)) - I(std::size_t(x), std::size_t(y)), 2);
    return s;
  };
  const double r0 = roughness(noisy);
  meanCurvatureFlow(noisy.view(), Mh.view(), o);
  for (double v : noisy.pixels()) CHECK(std::isfinite(v));
  CHECK(roughness(noisy) < 0.5 * r0);
  CHECK_THROWS_AS(meanCurvatureFlow(noisy.view(), Image<std::uint8_t>(3, 3, 1, 1).view(), o), InvalidArgument);
}

TEST_CASE("Depth maps convert to 3D points and back along the viewing rays", "[registration][mcf]") {
  Image<double> D(5, 4, 1, 0.0);
  Image<std::uint8_t> M(5, 4, 1, 1);
  for (std::size_t i = 0; i < D.size(); ++i) D.pixels()[i] = 10.0 + double(i);
  DepthCamera cam;
  cam.perspective = true;
  cam.fx = cam.fy = 100;
  cam.cx = 2;
  cam.cy = 1.5;
  cam.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  cam.center = Eigen::Vector3d(1, 2, 3);
  Image<double> G = depthToGeometryMap<double>(D.view(), M.view(), cam);
  const Image<double> back = geometryMapToDepth<double>(G.view(), M.view(), cam);
  for (std::size_t i = 0; i < D.size(); ++i) CHECK(back.pixels()[i] == Approx(D.pixels()[i]));
  Image<double> D2 = D;
  for (auto& v : D2.pixels()) v *= 1.5;
  applyDepthToGeometryMap<double>(G.view(), D2.view(), M.view(), cam);
  const Image<double> G2 = depthToGeometryMap<double>(D2.view(), M.view(), cam);
  for (std::size_t i = 0; i < G.size(); ++i) CHECK(G.pixels()[i] == Approx(G2.pixels()[i]));
}
