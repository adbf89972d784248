// Tests for capture/surface_refinement.hpp (thesis Algorithm 2): a geometry sampled at a quarter
// of the map's resolution is refined against the true normal map of a known height field; its
// own normals (eq. 5.16) and heights are compared with the closed-form surface.
#include <catch2/catch.hpp>

#include <morphage/capture/surface_refinement.hpp>
#include <morphage/core/random.hpp>
#include <morphage/image/gaussian_blur.hpp>

#include <algorithm>
#include <cmath>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace {
constexpr double srTestPi = 3.14159265358979323846;

struct SrTestSurface {
  std::size_t N = 128;
  double amp[3] = {0.5, 1.0, 1.4};
  double h(double u, double v, int c) const {
    const double du = u - 0.5, dv = v - 0.5;
    return 0.2 * std::exp(-(du * du + dv * dv) / 0.08) +
           amp[c] * (0.0025 * std::sin(2 * srTestPi * 9 * u) * std::cos(2 * srTestPi * 7 * v) +
                     0.0008 * std::sin(2 * srTestPi * 21 * u + 1) * std::sin(2 * srTestPi * 19 * v));
  }
  Eigen::Vector3d normal(double u, double v, int c) const {
    const double e = 1e-6;
    const double hu = (h(u + e, v, c) - h(u - e, v, c)) / (2 * e), hv = (h(u, v + e, c) - h(u, v - e, c)) / (2 * e);
    return Eigen::Vector3d(-hu, -hv, 1).normalized();
  }
  double u(double x) const { return (x + 0.5) / double(N); }
  double v(double y) const { return 1.0 - (y + 0.5) / double(N); }
};

struct SrTestErrors {
  double normalDeg = 0, heightRms = 0;
};

// mean angle between eq.-5.16 normals and the truth, and RMS of z - h(x, y) at the moved
// points, over interior texels
SrTestErrors srTestErrors(const SrTestSurface& s, const morphage::Image<float>& P, std::size_t c0, int ch) {
  morphage::Image<float> one(P.width(), P.height(), 3);
  for (std::size_t y = 0; y < P.height(); ++y)
    for (std::size_t x = 0; x < P.width(); ++x)
      for (std::size_t q = 0; q < 3; ++q) one(x, y, q) = P(x, y, c0 + q);
  const auto nm = morphage::normalMapFromGeometry(one);
  SrTestErrors e;
  std::size_t n = 0;
  const std::size_t m = 6;
  for (std::size_t y = m; y < s.N - m; ++y)
    for (std::size_t x = m; x < s.N - m; ++x) {
      const Eigen::Vector3d p(one(x, y, 0), one(x, y, 1), one(x, y, 2));
      const Eigen::Vector3d nn(nm.values(x, y, 0), nm.values(x, y, 1), nm.values(x, y, 2));
      e.normalDeg += std::acos(std::min(1.0, nn.normalized().dot(s.normal(p.x(), p.y(), ch)))) * 180 / srTestPi;
      const double dz = p.z() - s.h(p.x(), p.y(), ch);
      e.heightRms += dz * dz;
      ++n;
    }
  e.normalDeg /= double(n);
  e.heightRms = std::sqrt(e.heightRms / double(n));
  return e;
}
}  // namespace

TEST_CASE("refineSurface: 40 iterations from a quarter-resolution geometry approach the true surface", "[capture][surface_refinement]") {
  SrTestSurface s;
  const std::size_t N = s.N, Q = N / 4;
  // coarse geometry: the (green) surface sampled on a Q x Q grid, bilinear in between
  auto coarse = [&](double x, double y) {
    const double gx = std::min(std::max((x - 1.5) / 4.0, 0.0), double(Q - 1)), gy = std::min(std::max((y - 1.5) / 4.0, 0.0), double(Q - 1));
    const std::size_t ix = std::min<std::size_t>(std::size_t(gx), Q - 2), iy = std::min<std::size_t>(std::size_t(gy), Q - 2);
    const double fx = gx - double(ix), fy = gy - double(iy);
    auto H = [&](std::size_t a, std::size_t b) { return s.h(s.u(double(a) * 4 + 1.5), s.v(double(b) * 4 + 1.5), 1); };
    return (1 - fy) * ((1 - fx) * H(ix, iy) + fx * H(ix + 1, iy)) + fy * ((1 - fx) * H(ix, iy + 1) + fx * H(ix + 1, iy + 1));
  };
  morphage::Image<double> P0(N, N, 3), A;
  morphage::Image<float> Nmap(N, N, 9), P0f(N, N, 3);
  morphage::Random rng(3);
  for (std::size_t y = 0; y < N; ++y)
    for (std::size_t x = 0; x < N; ++x) {
      P0(x, y, 0) = s.u(double(x)), P0(x, y, 1) = s.v(double(y)), P0(x, y, 2) = coarse(double(x), double(y));
      for (std::size_t q = 0; q < 3; ++q) P0f(x, y, q) = float(P0(x, y, q));
      for (int c = 0; c < 3; ++c) {
        Eigen::Vector3d n = s.normal(s.u(double(x)), s.v(double(y)), c);
        n += 0.01 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());  // photographic noise
        n.normalize();
        for (std::size_t q = 0; q < 3; ++q) Nmap(x, y, 3 * std::size_t(c) + q) = float(n[Eigen::Index(q)]);
      }
    }
  A = morphage::normalMapFromGeometry(P0).values;  // the coarse geometry's own normals as axes
  morphage::SurfaceRefinementOptions o;
  o.iterations = 40;
  const auto res = morphage::refineSurface(morphage::ImageView<const double>(P0.view()), morphage::ImageView<const double>(A.view()),
                                           morphage::ImageView<const float>(Nmap.view()), {}, o);
  REQUIRE(res.positions.channels() == 9);
  REQUIRE(res.displacement.channels() == 3);
  for (int c = 0; c < 3; ++c) {
    const auto before = srTestErrors(s, P0f, 0, c);
    const auto after = srTestErrors(s, res.positions, 3 * std::size_t(c), c);
    INFO("channel " << c << ": normals " << before.normalDeg << " -> " << after.normalDeg << " deg, height RMS " << before.heightRms << " -> "
                    << after.heightRms);
    CHECK(after.normalDeg * 1.5 <= before.normalDeg);
    CHECK(after.heightRms <= before.heightRms);
  }
  // the update shrinks over the iterations (approaching equilibrium)
  CHECK(res.rmsUpdate.back() < 0.5 * res.rmsUpdate.front());
  // displacement = movement along the axis; the returned normals are those of the refined geometry
  for (std::size_t y = 10; y < N; y += 37)
    for (std::size_t x = 10; x < N; x += 41) {
      Eigen::Vector3d d(res.positions(x, y, 3) - P0(x, y, 0), res.positions(x, y, 4) - P0(x, y, 1), res.positions(x, y, 5) - P0(x, y, 2));
      const Eigen::Vector3d a(A(x, y, 0), A(x, y, 1), A(x, y, 2));
      CHECK(res.displacement(x, y, 1) == Approx(d.dot(a)).margin(1e-6));
      CHECK((d - d.dot(a) * a).norm() < 1e-6);
    }
}

TEST_CASE("refineSurface keeps a geometry that already matches its normal map; bad input", "[capture][surface_refinement]") {
  const std::size_t N = 40;
  morphage::Image<double> P(N, N, 3), A(N, N, 3);
  morphage::Image<float> Nm(N, N, 3);
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 1).normalized();
  for (std::size_t y = 0; y < N; ++y)
    for (std::size_t x = 0; x < N; ++x) {
      const double u = double(x) / N, v = 1 - double(y) / N;
      const double z = -(n.x() * u + n.y() * v) / n.z();  // the plane with normal n
      P(x, y, 0) = u, P(x, y, 1) = v, P(x, y, 2) = z;
      for (std::size_t q = 0; q < 3; ++q) A(x, y, q) = q == 2 ? 1.0 : 0.0, Nm(x, y, q) = float(n[Eigen::Index(q)]);
    }
  morphage::Image<std::uint8_t> mask(N, N, 1, 1);
  for (std::size_t y = 0; y < 8; ++y)
    for (std::size_t x = 0; x < 8; ++x) mask(x, y) = 0;
  const auto res = morphage::refineSurface(morphage::ImageView<const double>(P.view()), morphage::ImageView<const double>(A.view()),
                                           morphage::ImageView<const float>(Nm.view()), morphage::ImageView<const std::uint8_t>(mask.view()));
  double maxMove = 0;
  for (std::size_t y = 0; y < N; ++y)
    for (std::size_t x = 0; x < N; ++x)
      if (mask(x, y)) maxMove = std::max(maxMove, std::abs(double(res.displacement(x, y, 0))));
  CHECK(maxMove < 1e-5);
  CHECK(res.displacement(2, 2, 0) == 0.f);
  morphage::Image<float> small(5, 5, 3);
  CHECK_THROWS_AS(morphage::refineSurface(morphage::ImageView<const double>(P.view()), morphage::ImageView<const double>(A.view()),
                                          morphage::ImageView<const float>(small.view())),
                  morphage::InvalidArgument);
  Nm(20, 20, 1) = std::nanf("");
  CHECK_THROWS_WITH(morphage::refineSurface(morphage::ImageView<const double>(P.view()), morphage::ImageView<const double>(A.view()),
                                            morphage::ImageView<const float>(Nm.view())),
                    Catch::Contains("(20, 20)"));
}

namespace {
// Algorithm 2 as the thesis writes it, in double, texel by texel: the error of every texel from
// its 8 neighbours' positions (direct weight 1, diagonal 0.5, normalised over the usable ones),
// its masked Gaussian average removed (normalised convolution with the exact kernel), and every
// texel moved along its axis. An independent reference for the header's stencil formulation.
morphage::Image<double> srTestReference(const morphage::Image<double>& P0, const morphage::Image<double>& A,
                                        const morphage::Image<float>& Nm, const morphage::Image<std::uint8_t>& mask, int iterations,
                                        double sigma) {
  const std::size_t W = P0.width(), H = P0.height();
  auto inside = [&](long long x, long long y) { return x >= 0 && y >= 0 && x < (long long)W && y < (long long)H && mask(std::size_t(x), std::size_t(y)); };
  auto nrm = [&](long long x, long long y) {
    return Eigen::Vector3d(Nm(std::size_t(x), std::size_t(y), 0), Nm(std::size_t(x), std::size_t(y), 1), Nm(std::size_t(x), std::size_t(y), 2)).normalized();
  };
  auto vec = [](const morphage::Image<double>& I, long long x, long long y) {
    return Eigen::Vector3d(I(std::size_t(x), std::size_t(y), 0), I(std::size_t(x), std::size_t(y), 1), I(std::size_t(x), std::size_t(y), 2));
  };
  morphage::Image<double> P = P0;
  morphage::Image<std::int32_t> label(W, H, 1, -1);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x)
      if (mask(x, y)) label(x, y) = 0;
  const int dx[8] = {1, -1, 0, 0, 1, -1, 1, -1}, dy[8] = {0, 0, 1, -1, 1, 1, -1, -1};
  for (int it = 0; it < iterations; ++it) {
    morphage::Image<double> err(W, H, 1, 0.0);
    for (long long y = 0; y < (long long)H; ++y)
      for (long long x = 0; x < (long long)W; ++x) {
        if (!inside(x, y)) continue;
        double e = 0, ws = 0;
        for (int k = 0; k < 8; ++k) {
          const long long sx = x + dx[k], sy = y + dy[k];
          if (!inside(sx, sy)) continue;
          Eigen::Vector3d n;
          if (k < 4) {
            n = nrm(x, y) + nrm(sx, sy);
          } else {  // the 2 x 2 cell between the two texels
            if (!inside(sx, y) || !inside(x, sy)) continue;
            n = nrm(x, y) + nrm(sx, y) + nrm(x, sy) + nrm(sx, sy);
          }
          n.normalize();
          const Eigen::Vector3d a = vec(A, x, y).normalized();
          const double an = a.dot(n);
          if (!(an > 0.2)) continue;
          const double w = k < 4 ? 1.0 : 0.5;
          e += w * (vec(P, x, y) - vec(P, sx, sy)).dot(n) / an;
          ws += w;
        }
        err(std::size_t(x), std::size_t(y)) = ws > 0 ? e / ws : 0.0;
      }
    const auto avg = morphage::gaussianBlurByLabel(err.view(), morphage::ImageView<const std::int32_t>(label.view()), sigma);
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x) {
        if (!mask(x, y)) continue;
        const double e = err(x, y) - avg(x, y);
        const Eigen::Vector3d a = vec(A, (long long)x, (long long)y).normalized();
        for (std::size_t q = 0; q < 3; ++q) P(x, y, q) -= e * a[Eigen::Index(q)];
      }
  }
  return P;
}
}  // namespace

TEST_CASE("refineSurface equals Algorithm 2 evaluated texel by texel, at any thread count", "[capture][surface_refinement]") {
  // A bumpy surface with tilted, varying axes, a noisy normal map and a mask with a hole and a
  // ragged edge.
  const std::size_t W = 56, H = 44;
  morphage::Image<double> P0(W, H, 3), A(W, H, 3);
  morphage::Image<float> Nm(W, H, 3);
  morphage::Image<std::uint8_t> mask(W, H, 1, 1);
  morphage::Random rng(11);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      const double u = double(x) / W, v = double(y) / H;
      P0(x, y, 0) = u, P0(x, y, 1) = v, P0(x, y, 2) = 0.05 * std::sin(7 * u) * std::cos(5 * v);
      const Eigen::Vector3d a = Eigen::Vector3d(0.2 * std::sin(3 * v), 0.15 * std::cos(2 * u), 1).normalized();
      for (std::size_t q = 0; q < 3; ++q) A(x, y, q) = a[Eigen::Index(q)];
      const Eigen::Vector3d n = (Eigen::Vector3d(-0.3 * std::cos(11 * u), 0.25 * std::sin(9 * v), 1) +
                                 0.05 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())).normalized();
      for (std::size_t q = 0; q < 3; ++q) Nm(x, y, q) = float(n[Eigen::Index(q)]);
      const double du = u - 0.4, dv = v - 0.5;
      if (du * du + dv * dv < 0.01 || x + y % 5 < 3) mask(x, y) = 0;
    }
  for (const double sigma : {1.5, 3.0}) {
    INFO("errorSigma " << sigma);
    morphage::SurfaceRefinementOptions o;
    o.iterations = 6;
    o.errorSigma = sigma;
    o.errorBlur = morphage::BlurMethod::Exact;
    const auto res = morphage::refineSurface(morphage::ImageView<const double>(P0.view()), morphage::ImageView<const double>(A.view()),
                                             morphage::ImageView<const float>(Nm.view()), morphage::ImageView<const std::uint8_t>(mask.view()), o);
    const auto ref = srTestReference(P0, A, Nm, mask, o.iterations, sigma);
    double maxDiff = 0, maxMove = 0;
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x) {
        if (!mask(x, y)) continue;
        for (std::size_t q = 0; q < 3; ++q) {
          maxDiff = std::max(maxDiff, std::abs(double(res.positions(x, y, q)) - ref(x, y, q)));
          maxMove = std::max(maxMove, std::abs(ref(x, y, q) - P0(x, y, q)));
        }
      }
    INFO("max difference " << maxDiff << ", max movement " << maxMove);
    CHECK(maxMove > 1e-3);            // the refinement does move the surface
    CHECK(maxDiff < 1e-4 * maxMove);  // float against double
  }
  // The same bits with one thread as with all.
  morphage::SurfaceRefinementOptions o;
  o.iterations = 10;
  const auto all = morphage::refineSurface(morphage::ImageView<const double>(P0.view()), morphage::ImageView<const double>(A.view()),
                                           morphage::ImageView<const float>(Nm.view()), morphage::ImageView<const std::uint8_t>(mask.view()), o);
#if defined(_OPENMP)
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
#endif
  const auto one = morphage::refineSurface(morphage::ImageView<const double>(P0.view()), morphage::ImageView<const double>(A.view()),
                                           morphage::ImageView<const float>(Nm.view()), morphage::ImageView<const std::uint8_t>(mask.view()), o);
#if defined(_OPENMP)
  omp_set_num_threads(threads);
#endif
  CHECK(std::equal(all.positions.data(), all.positions.data() + all.positions.size(), one.positions.data()));
  CHECK(all.rmsUpdate == one.rmsUpdate);
}
