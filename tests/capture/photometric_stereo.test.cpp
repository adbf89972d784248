// Tests for capture/photometric_stereo.hpp on rendered height fields with known per-channel
// normals and albedo: Lambert reflection under point lights with attached and cast shadows,
// a Phong lobe seen by one of three cameras, and a cone-shaped light falloff. The raw normals
// are compared with numpy's batched least squares on the same data.
#include <catch2/catch.hpp>

#include <morphage/capture/photometric_stereo.hpp>
#include <morphage/io/npy.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include "support/test_support.hpp"

namespace {

constexpr double psTestPi = 3.14159265358979323846;

struct PsTestScene {
  std::size_t N = 128;
  double detail[3] = {0.6, 1.0, 1.3};  // per-channel detail amplitude (red softer, blue sharper)
  double ripple = 0.003;
  // h_c(u, v): a smooth bump plus channel-dependent fine ripples
  double base(double u, double v) const {
    const double du = u - 0.5, dv = v - 0.5;
    return 0.18 * std::exp(-(du * du + dv * dv) / (2 * 0.2 * 0.2));
  }
  double height(double u, double v, int c) const {
    return base(u, v) + detail[c] * ripple * std::sin(2 * psTestPi * 9 * u) * std::sin(2 * psTestPi * 7 * v);
  }
  Eigen::Vector3d normal(double u, double v, int c, bool baseOnly = false) const {
    const double e = 1e-6;
    auto h = [&](double a, double b) { return baseOnly ? base(a, b) : height(a, b, c); };
    const double hu = (h(u + e, v) - h(u - e, v)) / (2 * e), hv = (h(u, v + e) - h(u, v - e)) / (2 * e);
    return Eigen::Vector3d(-hu, -hv, 1).normalized();
  }
  double albedo(double u, double v, int c) const {
    const double a[3] = {0.7, 0.5, 0.35};
    return a[c] * (1 + 0.25 * std::sin(2 * psTestPi * 3 * u + c) * std::cos(2 * psTestPi * 2 * v));
  }
  double u(std::size_t x) const { return (double(x) + 0.5) / double(N); }
  double v(std::size_t y) const { return 1.0 - (double(y) + 0.5) / double(N); }  // row 0 at v = 1
  Eigen::Vector3d point(std::size_t x, std::size_t y) const { return {u(x), v(y), base(u(x), v(y))}; }
  bool castShadow(const Eigen::Vector3d& p, const Eigen::Vector3d& light) const {
    const Eigen::Vector3d d = light - p;
    const double len2 = std::hypot(d.x(), d.y());
    const int steps = int(len2 * double(N) * 2) + 1;
    for (int s = 2; s <= steps; ++s) {
      const double t = double(s) / double(steps);
      const Eigen::Vector3d q = p + t * d;
      if (q.x() < 0 || q.y() < 0 || q.x() > 1 || q.y() > 1) return false;
      if (base(q.x(), q.y()) > q.z() + 1e-4) return true;
    }
    return false;
  }
};

struct PsTestRender {
  std::vector<Eigen::Vector3d> lights;
  std::vector<Eigen::Vector3d> cameras;  // directions towards the cameras
  double specular = 0, shininess = 30, falloff = 0;
  // maps[j][k] W x H x 3 float
  std::vector<std::vector<morphage::Image<float>>> maps;
  morphage::Image<double> positions;
  morphage::Image<float> vertexNormals;  // normals of the smooth base (the coarse mesh)
};

PsTestRender psTestRender(const PsTestScene& sc, std::size_t camerasPerLight, double specular, double falloff) {
  PsTestRender r;
  r.lights = {{-1.2, -1.1, 0.9}, {2.2, -0.9, 1.0}, {2.0, 2.1, 1.1}, {-1.0, 2.2, 0.8}};
  r.cameras = {Eigen::Vector3d(-0.7, 0.1, 1).normalized(), Eigen::Vector3d(0, -0.1, 1).normalized(), Eigen::Vector3d(0.7, 0.1, 1).normalized()};
  r.cameras.resize(camerasPerLight);
  r.specular = specular, r.falloff = falloff;
  const std::size_t N = sc.N;
  r.positions = morphage::Image<double>(N, N, 3);
  r.vertexNormals = morphage::Image<float>(N, N, 3);
  for (std::size_t y = 0; y < N; ++y)
    for (std::size_t x = 0; x < N; ++x) {
      const auto p = sc.point(x, y);
      const auto nb = sc.normal(sc.u(x), sc.v(y), 0, true);
      for (int q = 0; q < 3; ++q) r.positions(x, y, std::size_t(q)) = p[q], r.vertexNormals(x, y, std::size_t(q)) = float(nb[q]);
    }
  r.maps.resize(r.lights.size());
  for (std::size_t j = 0; j < r.lights.size(); ++j) {
    const Eigen::Vector3d axis = (Eigen::Vector3d(0.5, 0.5, 0.1) - r.lights[j]).normalized();
    for (std::size_t k = 0; k < camerasPerLight; ++k) {
      morphage::Image<float> m(N, N, 3, 0.f);
      for (std::size_t y = 0; y < N; ++y)
        for (std::size_t x = 0; x < N; ++x) {
          const auto p = sc.point(x, y);
          const Eigen::Vector3d l = (r.lights[j] - p).normalized();
          if (sc.castShadow(p, r.lights[j])) continue;
          // cone falloff: intensity drops with the angle to the light's axis
          const double ang = std::acos(std::min(1.0, (-l).dot(axis)));
          const double I = std::exp(-falloff * ang * ang / 0.18);
          for (int c = 0; c < 3; ++c) {
            const auto n = sc.normal(sc.u(x), sc.v(y), c);
            const double ln = l.dot(n);
            if (ln <= 0) continue;  // attached shadow
            const Eigen::Vector3d refl = 2 * ln * n - l;
            const double spec = specular * std::pow(std::max(0.0, refl.dot(r.cameras[k])), r.shininess);
            m(x, y, std::size_t(c)) = float(I * (sc.albedo(sc.u(x), sc.v(y), c) * ln + spec));
          }
        }
      r.maps[j].push_back(std::move(m));
    }
  }
  return r;
}

morphage::PhotometricStereoResult psTestRun(const PsTestRender& r, bool vertexNormals, double lowpassSigma = 8.0,
                                            morphage::BlurMethod method = morphage::BlurMethod::CoarseGrid) {
  morphage::PhotometricStereoOptions o;
  o.lowpassMethod = method;
  o.lowpassSigma = lowpassSigma;
  o.shadowThreshold = 1e-3;
  morphage::PhotometricStereo<morphage::Image<float>> ps(o);
  ps.setGeometryMap(morphage::ImageView<const double>(r.positions.view()));
  if (vertexNormals) ps.setVertexNormals(morphage::ImageView<const float>(r.vertexNormals.view()));
  for (std::size_t j = 0; j < r.lights.size(); ++j) {
    const auto jj = ps.addLight(morphage::PhotometricLight::point(r.lights[j]));
    for (std::size_t k = 0; k < r.maps[j].size(); ++k) ps.addRadianceMap(jj, k, r.maps[j][k]);
  }
  return ps.compute();
}

struct PsTestErrors {
  double meanDeg = 0, albedoRel = 0, albedoMean = 0;
  std::size_t worstX = 0, worstY = 0;
  std::size_t texels = 0;
};

// mean angular error (all channels) and max relative albedo error over texels with >= 3 lights
PsTestErrors psTestErrors(const PsTestScene& sc, const morphage::PhotometricStereoResult& res, const morphage::Image<float>& normals,
                          std::size_t border = 0) {
  PsTestErrors e;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t y = border; y < sc.N - border; ++y)
    for (std::size_t x = border; x < sc.N - border; ++x) {
      if (res.lightsUsed(x, y) < 3) continue;
      ++e.texels;
      for (int c = 0; c < 3; ++c) {
        const auto t = sc.normal(sc.u(x), sc.v(y), c);
        const Eigen::Vector3d m(normals(x, y, 3 * std::size_t(c)), normals(x, y, 3 * std::size_t(c) + 1), normals(x, y, 3 * std::size_t(c) + 2));
        sum += std::acos(std::min(1.0, std::max(-1.0, t.dot(m.normalized())))) * 180 / psTestPi;
        ++n;
        const double a = sc.albedo(sc.u(x), sc.v(y), c);
        const double ae = std::abs(res.albedo(x, y, std::size_t(c)) - a) / a;
        if (ae > e.albedoRel) e.albedoRel = ae, e.worstX = x, e.worstY = y;
        e.albedoMean += ae / 3;
      }
    }
  e.meanDeg = n ? sum / double(n) : 0;
  e.albedoMean /= double(std::max<std::size_t>(1, e.texels));
  return e;
}

}  // namespace

TEST_CASE("PhotometricStereo on Lambertian renders: normals and albedo per channel", "[capture][photometric_stereo]") {
  PsTestScene sc;
  const auto r = psTestRender(sc, 1, 0, 0);
  const auto res = psTestRun(r, false);
  const auto e = psTestErrors(sc, res, res.normals);
  INFO("texels with >= 3 lights " << e.texels << ", mean error " << e.meanDeg);
  INFO("albedo max " << e.albedoRel << " at (" << e.worstX << ", " << e.worstY << ") lights " << int(res.lightsUsed(e.worstX, e.worstY))
       << " set " << res.lightSet(e.worstX, e.worstY) << ", mean " << e.albedoMean);
  // shadows really happen: some texels are lit by fewer than 4 lights, most by at least 3
  std::size_t hist[5] = {0};
  for (auto v : res.lightsUsed.pixels()) ++hist[std::min<int>(v, 4)];
  CHECK(hist[4] > 0);
  CHECK(hist[3] > 500);
  CHECK(hist[2] + hist[1] + hist[0] > 0);
  CHECK(e.texels > sc.N * sc.N * 8 / 10);
  CHECK(e.meanDeg <= 0.2);
  CHECK(e.albedoRel <= 0.005);
  CHECK(res.areas >= 3);
  // the albedo was grown into texels lit by fewer than three lights
  for (std::size_t y = 0; y < sc.N; ++y)
    for (std::size_t x = 0; x < sc.N; ++x)
      if (res.lightsUsed(x, y) >= 1) CHECK(res.albedo(x, y, 1) > 0.f);
}

TEST_CASE("PhotometricStereo raw normals agree with numpy's batched least squares", "[capture][photometric_stereo]") {
  if (!morphage_test::havePeer("python:numpy")) return;
  PsTestScene sc;
  sc.N = 64;
  const auto r = psTestRender(sc, 1, 0, 0);
  const auto res = psTestRun(r, false);
  const std::size_t N = sc.N, J = r.lights.size();
  std::vector<float> maps(J * N * N * 3);
  for (std::size_t j = 0; j < J; ++j) std::copy(r.maps[j][0].pixels().begin(), r.maps[j][0].pixels().end(), maps.begin() + std::ptrdiff_t(j * N * N * 3));
  std::vector<double> lights;
  for (const auto& l : r.lights) lights.insert(lights.end(), {l.x(), l.y(), l.z()});
  const std::string d = morphage_test::tmpPath("ps_");
  morphage::writeNpy(d + "maps.npy", maps.data(), {J, N, N, 3});
  morphage::writeNpy(d + "pos.npy", r.positions.data(), {N, N, 3});
  morphage::writeNpy(d + "lights.npy", lights.data(), {J, 3});
  morphage_test::writeTestFile(d + "peer.py",
                               "import numpy as np, sys\n"
                               "d=sys.argv[1]; g=np.load(d+'maps.npy').astype(np.float64); P=np.load(d+'pos.npy'); Lp=np.load(d+'lights.npy')\n"
                               "l=Lp[:,None,None,:]-P[None]; l/=np.linalg.norm(l,axis=-1,keepdims=True)\n"
                               "lit=(g.mean(-1)>1e-3)&(g.min(-1)>0)\n"
                               "n=np.zeros((P.shape[0],P.shape[1],3,3)); ok=lit.sum(0)>=3\n"
                               "for c in range(3):\n"
                               "  use=lit\n"
                               "  A=np.where(use[...,None],l,0).transpose(1,2,0,3)[ok]\n"  // t,J,3
                               "  b=np.where(use,g[...,c],0).transpose(1,2,0)[ok]\n"  // t,J
                               "  sol=np.linalg.solve(np.einsum('tji,tjk->tik',A,A), np.einsum('tji,tj->ti',A,b)[...,None])[...,0]\n"
                               "  n[ok,c]=sol/np.linalg.norm(sol,axis=1,keepdims=True)\n"
                               "np.save(d+'numpy_normals.npy', n.reshape(P.shape[0],P.shape[1],9)); np.save(d+'numpy_ok.npy', ok.astype(np.uint8))\n");
  REQUIRE(morphage_test::run(morphage_test::python() + " " + d + "peer.py " + d) == 0);
  const auto ref = morphage::readNpy(d + "numpy_normals.npy").toVector<double>();
  const auto ok = morphage::readNpy(d + "numpy_ok.npy").toVector<int>();
  double maxDiff = 0;
  std::size_t compared = 0, disagree = 0;
  for (std::size_t t = 0; t < N * N; ++t) {
    const bool mine = res.lightsUsed.pixels()[t] >= 3;
    if (mine != (ok[t] != 0)) ++disagree;
    if (!mine || !ok[t]) continue;
    ++compared;
    for (std::size_t q = 0; q < 9; ++q) maxDiff = std::max(maxDiff, std::abs(double(res.rawNormals.pixels()[t * 9 + q]) - ref[t * 9 + q]));
  }
  INFO("compared " << compared << " texels, max difference " << maxDiff);
  CHECK(disagree == 0);
  CHECK(compared > N * N / 2);
  CHECK(maxDiff <= 1e-6);
}

TEST_CASE("PhotometricStereo: specularity reduction over three cameras", "[capture][photometric_stereo]") {
  PsTestScene sc;
  const auto r = psTestRender(sc, 3, 0.6, 0);
  // one camera alone sees the lobe: its normals are far off
  PsTestRender single = r;
  for (auto& m : single.maps) m.erase(m.begin(), m.begin() + 1), m.resize(1);  // camera 1 (frontal) only
  const auto e1 = psTestErrors(sc, psTestRun(single, false), psTestRun(single, false).normals);
  const auto res = psTestRun(r, false);
  const auto e = psTestErrors(sc, res, res.normals);
  INFO("one camera " << e1.meanDeg << " deg, minimum over three " << e.meanDeg << " deg");
  CHECK(e1.meanDeg > 1.0);
  CHECK(e.meanDeg <= 1.0);
}

TEST_CASE("PhotometricStereo: camera visibility borders blend smoothly", "[capture][photometric_stereo]") {
  PsTestScene sc;
  sc.N = 96;
  const auto r = psTestRender(sc, 3, 0.6, 0);
  morphage::PhotometricStereoOptions o;
  o.shadowThreshold = 1e-3;
  o.lowpassSigma = 0;
  morphage::PhotometricStereo<morphage::Image<float>> ps(o);
  ps.setGeometryMap(morphage::ImageView<const double>(r.positions.view()));
  for (std::size_t j = 0; j < 4; ++j) {
    ps.addLight(morphage::PhotometricLight::point(r.lights[j]));
    for (std::size_t k = 0; k < 3; ++k) ps.addRadianceMap(j, k, r.maps[j][k]);
  }
  // camera 0 sees the left 60 %, camera 2 the right 60 %, camera 1 everything
  morphage::Image<std::uint8_t> v0(sc.N, sc.N, 1, 0), v2(sc.N, sc.N, 1, 0);
  for (std::size_t y = 0; y < sc.N; ++y)
    for (std::size_t x = 0; x < sc.N; ++x) v0(x, y) = x < sc.N * 6 / 10, v2(x, y) = x >= sc.N * 4 / 10;
  ps.setCameraVisibility(0, morphage::ImageView<const std::uint8_t>(v0.view()));
  ps.setCameraVisibility(2, morphage::ImageView<const std::uint8_t>(v2.view()));
  const auto res = ps.compute();
  const auto e = psTestErrors(sc, res, res.normals);
  INFO("mean error " << e.meanDeg);
  CHECK(e.meanDeg <= 1.5);
  // continuity across camera 0's border at x = 0.6 N: the jump of the green normal there is no
  // bigger than between other neighbouring columns
  auto colDiff = [&](std::size_t x) {
    double s = 0;
    for (std::size_t y = 0; y < sc.N; ++y)
      for (std::size_t q = 3; q < 6; ++q) s += std::abs(res.normals(x + 1, y, q) - res.normals(x, y, q));
    return s / double(sc.N);
  };
  const double atBorder = colDiff(sc.N * 6 / 10 - 1);
  double typical = 0;
  for (std::size_t x = 10; x < 30; ++x) typical = std::max(typical, colDiff(x));
  INFO("border step " << atBorder << ", typical max " << typical);
  CHECK(atBorder <= 1.5 * typical);
}

TEST_CASE("PhotometricStereo: the low-pass correction removes a light-falloff bias", "[capture][photometric_stereo]") {
  PsTestScene sc;
  sc.ripple = 0.0015;
  const auto r = psTestRender(sc, 1, 0, 1.0);
  const auto res = psTestRun(r, true, 8.0);
  const std::size_t margin = 4;
  const auto raw = psTestErrors(sc, res, res.rawNormals, margin);
  const auto cor = psTestErrors(sc, res, res.normals, margin);
  const auto resEx = psTestRun(r, true, 8.0, morphage::BlurMethod::Exact);
  const auto corEx = psTestErrors(sc, resEx, resEx.normals, margin);
  INFO("raw " << raw.meanDeg << " deg, corrected " << cor.meanDeg << " deg (exact Gaussian " << corEx.meanDeg << ")");
  CHECK(corEx.meanDeg * 3 <= raw.meanDeg);
  CHECK(raw.meanDeg > 1.0);
  CHECK(cor.meanDeg * 3 <= raw.meanDeg);
  // texels lit by fewer than three lights carry the vertex normal
  for (std::size_t y = 0; y < sc.N; ++y)
    for (std::size_t x = 0; x < sc.N; ++x)
      if (res.lightsUsed(x, y) < 3) REQUIRE(res.normals(x, y, 4) == r.vertexNormals(x, y, 1));
  CHECK(res.vertexNormalTexels > 0);
}

TEST_CASE("PhotometricStereo: 8-bit maps, bad input", "[capture][photometric_stereo]") {
  PsTestScene sc;
  sc.N = 48;
  const auto r = psTestRender(sc, 1, 0, 0);
  std::vector<morphage::Image<std::uint8_t>> maps;
  for (std::size_t j = 0; j < 4; ++j) {
    morphage::Image<std::uint8_t> m(sc.N, sc.N, 3);
    for (std::size_t i = 0; i < m.size(); ++i) m.pixels()[i] = std::uint8_t(std::lround(std::min(1.0f, r.maps[j][0].pixels()[i]) * 255));
    maps.push_back(std::move(m));
  }
  morphage::PhotometricStereo<morphage::Image<std::uint8_t>> ps;
  ps.setGeometryMap(morphage::ImageView<const double>(r.positions.view()));
  for (std::size_t j = 0; j < 4; ++j) ps.addRadianceMap(ps.addLight(morphage::PhotometricLight::point(r.lights[j])), 0, maps[j]);
  const auto res = ps.compute();
  const auto e = psTestErrors(sc, res, res.normals, 2);
  INFO("8-bit: " << e.meanDeg << " deg, albedo " << e.albedoRel);
  CHECK(e.meanDeg < 1.5);  // quantisation
  // mismatched size
  morphage::Image<std::uint8_t> small(10, 10, 3);
  morphage::PhotometricStereo<morphage::Image<std::uint8_t>> bad;
  bad.setGeometryMap(morphage::ImageView<const double>(r.positions.view()));
  for (std::size_t j = 0; j < 3; ++j) bad.addRadianceMap(bad.addLight(morphage::PhotometricLight::point(r.lights[j])), 0, maps[j]);
  bad.addRadianceMap(bad.addLight(morphage::PhotometricLight::point(r.lights[3])), 0, small);
  CHECK_THROWS_WITH(bad.compute(), Catch::Contains("radiance map 0 of light 3") && Catch::Contains("10x10"));
  // a light behind every texel
  morphage::PhotometricStereo<morphage::Image<std::uint8_t>> behind;
  behind.setGeometryMap(morphage::ImageView<const double>(r.positions.view()));
  for (std::size_t j = 0; j < 3; ++j) behind.addRadianceMap(behind.addLight(morphage::PhotometricLight::point(r.lights[j])), 0, maps[j]);
  behind.addRadianceMap(behind.addLight(morphage::PhotometricLight::distant({0, 0, -1})), 0, maps[3]);
  CHECK_THROWS_WITH(behind.compute(), Catch::Contains("light 3") && Catch::Contains("behind every texel"));
  // NaN in the geometry map, too few lights
  morphage::Image<double> nanPos = r.positions;
  nanPos(5, 7, 2) = std::nan("");
  morphage::PhotometricStereo<morphage::Image<std::uint8_t>> nanPs;
  CHECK_THROWS_WITH(nanPs.setGeometryMap(morphage::ImageView<const double>(nanPos.view())), Catch::Contains("(5, 7)"));
  morphage::PhotometricStereo<morphage::Image<std::uint8_t>> two;
  two.setGeometryMap(morphage::ImageView<const double>(r.positions.view()));
  for (std::size_t j = 0; j < 2; ++j) two.addRadianceMap(two.addLight(morphage::PhotometricLight::point(r.lights[j])), 0, maps[j]);
  CHECK_THROWS_AS(two.compute(), morphage::InvalidArgument);
}
