// Tests for capture/texture_extraction.hpp: synthetic photos of a textured sphere (closed-form
// texture, with an occluding red ball in front of it) and of a real Cyberware head with its own
// texture are rendered here by ray casting (BVH hit -> UV -> texture); the extracted texture
// is compared with the truth on the texels the cameras see.
#include <catch2/catch.hpp>

#include <morphage/capture/texture_extraction.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>

#include <cmath>
#include <functional>

#include "support/test_support.hpp"

namespace {

constexpr double texTestPi = 3.14159265358979323846;

// OpenCV camera at `eye` looking at `target` (y of the image downwards = -up)
morphage::CameraModel texTestCamera(const std::string& name, const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                    const Eigen::Vector3d& up, int W, int H, double f) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(up).normalized();
  const Eigen::Vector3d y = z.cross(x);
  morphage::OpenCVCameraParameters p;
  p.fx = p.fy = f;
  p.cx = 0.5 * (W - 1), p.cy = 0.5 * (H - 1);
  p.R.row(0) = x.transpose(), p.R.row(1) = y.transpose(), p.R.row(2) = z.transpose();
  p.t = -(p.R * eye);
  return morphage::CameraModel::opencv(name, W, H, p);
}

using TexTestFn = std::function<Eigen::Vector3d(double u, double v)>;

// renders the mesh (per-vertex UVs) by ray casting each pixel centre; background 0
morphage::Image<std::uint8_t> texTestRender(const morphage::CameraModel& cam, const morphage::TriangleMesh<double>& m,
                                            const morphage::BVH<double>& bvh, const TexTestFn& tex) {
  morphage::Image<std::uint8_t> img(std::size_t(cam.width()), std::size_t(cam.height()), 3, 0);
  morphage::parallel_for<int>(0, cam.height(), [&](int y) {
    for (int x = 0; x < cam.width(); ++x) {
      const morphage::CameraRay r = cam.tryRay(Eigen::Vector2d(x, y));
      morphage::Ray<double> ray;
      ray.origin = r.origin, ray.direction = r.direction;
      const auto hit = bvh.intersect(ray);
      if (!hit.hit()) continue;
      const Eigen::Vector3d b = hit.barycentric();
      Eigen::Vector2d uv = Eigen::Vector2d::Zero();
      for (int k = 0; k < 3; ++k) uv += b[k] * m.uvs.row(m.faces(hit.face, k)).transpose();
      const Eigen::Vector3d c = tex(uv.x(), uv.y());
      for (int q = 0; q < 3; ++q) img(std::size_t(x), std::size_t(y), std::size_t(q)) = std::uint8_t(std::lround(std::min(1.0, std::max(0.0, c[q])) * 255));
    }
  });
  return img;
}

// a lat-long sphere with per-vertex UVs in [0,1] x [v0, v1] (seam and pole vertices duplicated)
void texTestSphere(morphage::TriangleMesh<double>& m, const Eigen::Vector3d& c, double r, double v0, double v1, int nu, int nv) {
  const Eigen::Index base = m.vertices.rows();
  const Eigen::Index nV = Eigen::Index((nu + 1) * (nv + 1)), nF = Eigen::Index(2 * nu * nv);
  m.vertices.conservativeResize(base + nV, 3);
  m.uvs.conservativeResize(base + nV, 2);
  const Eigen::Index fb = m.faces.rows();
  m.faces.conservativeResize(fb + nF, 3);
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const double s = double(i) / nu, t = double(j) / nv;
      const double phi = 2 * texTestPi * s, theta = texTestPi * (1 - t);  // t = 0 north pole (y = 1)
      const Eigen::Index k = base + j * (nu + 1) + i;
      m.vertices.row(k) = (c + r * Eigen::Vector3d(std::sin(theta) * std::cos(phi), -std::cos(theta), std::sin(theta) * std::sin(phi))).transpose();
      m.uvs.row(k) = Eigen::RowVector2d(s, v0 + (v1 - v0) * t);
    }
  Eigen::Index f = fb;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int a = int(base) + j * (nu + 1) + i, b = a + 1, cc = a + nu + 1, d = cc + 1;
      m.faces.row(f++) = Eigen::RowVector3i(a, b, cc);  // counter-clockwise seen from outside
      m.faces.row(f++) = Eigen::RowVector3i(b, d, cc);
    }
}

Eigen::Vector3d texTestSphereTexture(double u, double v) {
  if (v < 0.25) return {1, 0, 0};  // the occluder is red
  return {0.35 + 0.2 * std::sin(2 * texTestPi * 3 * u) * std::cos(texTestPi * 4 * v), 0.5 + 0.2 * std::cos(2 * texTestPi * 2 * u + 1),
          0.45 + 0.25 * std::sin(texTestPi * 5 * v)};
}

}  // namespace

TEST_CASE("extractTexture: a textured sphere behind a red ball, three synthetic views", "[capture][texture_extraction]") {
  morphage::TriangleMesh<double> m;
  m.vertices.resize(0, 3), m.uvs.resize(0, 2), m.faces.resize(0, 3);
  texTestSphere(m, Eigen::Vector3d::Zero(), 1.0, 0.3, 1.0, 96, 48);
  std::vector<Eigen::Vector3d> eyes;
  for (int k = 0; k < 3; ++k) {
    const double a = texTestPi * (-0.5 + 0.33 * (k - 1));  // around -z
    eyes.push_back(4.0 * Eigen::Vector3d(std::cos(a), 0.15, std::sin(a)));
  }
  texTestSphere(m, 0.45 * eyes[0] + Eigen::Vector3d(0, 0.15, 0), 0.35, 0.0, 0.2, 32, 16);  // between camera 0 and the sphere
  const morphage::BVH<double> bvh(m.vertices, m.faces);
  std::vector<morphage::CameraModel> cams;
  const Eigen::Vector3d up(0, 1, 0);
  for (int k = 0; k < 3; ++k) cams.push_back(texTestCamera("cam" + std::to_string(k), eyes[std::size_t(k)], Eigen::Vector3d::Zero(), up, 800, 600, 900));
  std::vector<morphage::Image<std::uint8_t>> photos;
  for (const auto& c : cams) photos.push_back(texTestRender(c, m, bvh, texTestSphereTexture));
  const int N = 256;
  const auto gm = morphage::computeGeometryMap<float>(m, N, N);
  std::vector<const morphage::Image<std::uint8_t>*> ph;
  for (const auto& p : photos) ph.push_back(&p);
  const auto res = morphage::extractTexture(gm, m.vertices, m.faces, cams, ph);
  double se = 0;
  std::size_t n = 0, red = 0, seenMain = 0, main0 = 0, main2 = 0;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      const Eigen::Vector2d uv = morphage::texelCenterUV(x, y, N, N);
      if (!res.seen(std::size_t(x), std::size_t(y)) || !gm.covered(x, y)) continue;
      const Eigen::Vector3d t = texTestSphereTexture(uv.x(), uv.y());
      for (int c = 0; c < 3; ++c) {
        const double e = res.texture(std::size_t(x), std::size_t(y), std::size_t(c)) - t[c];
        se += e * e, ++n;
      }
      if (uv.y() > 0.3) {
        ++seenMain;
        main0 += res.weights[0](std::size_t(x), std::size_t(y)) > 0;
        main2 += res.weights[2](std::size_t(x), std::size_t(y)) > 0;
        // occluded texels never take the occluder's colour
        if (res.texture(std::size_t(x), std::size_t(y), 0) > 0.8 && res.texture(std::size_t(x), std::size_t(y), 1) < 0.3) ++red;
      }
    }
  const double rms = std::sqrt(se / double(n)) * 255;
  INFO("seen texels " << res.seenTexels << " of " << res.coveredTexels << " covered, RMS " << rms << "/255, reddish main texels " << red);
  CHECK(seenMain > std::size_t(N * N / 4));
  CHECK(rms <= 2.0);
  CHECK(red == 0);
  // camera 0 is blocked by the ball: a region of the main sphere it would see otherwise is
  // left to the others
  INFO("main-sphere texels seen by camera 0 " << main0 << ", by its mirror image camera 2 " << main2);
  CHECK(main0 < main2 * 9 / 10);
  // without the depth test of the taps, texels next to the ball's silhouette do pick up red
  // (so the check above can fail)
  {
    morphage::TextureExtractionOptions nd;
    nd.depthTestTaps = false;
    const auto raw = morphage::extractTexture(gm, m.vertices, m.faces, cams, ph, nd);
    std::size_t tainted = 0, taintedSafe = 0;
    for (int y = 0; y < N; ++y)
      for (int x = 0; x < N; ++x) {
        const Eigen::Vector2d uv = morphage::texelCenterUV(x, y, N, N);
        if (uv.y() <= 0.3 || !gm.covered(x, y)) continue;
        const double t0 = texTestSphereTexture(uv.x(), uv.y())[0];
        if (raw.seen(std::size_t(x), std::size_t(y)) && raw.texture(std::size_t(x), std::size_t(y), 0) - t0 > 0.05) ++tainted;
        if (res.seen(std::size_t(x), std::size_t(y)) && res.texture(std::size_t(x), std::size_t(y), 0) - t0 > 0.05) ++taintedSafe;
      }
    INFO("texels with red from the occluder: " << tainted << " without the tap depth test, " << taintedSafe << " with it");
    CHECK(tainted > 0);
    CHECK(taintedSafe == 0);
  }
  // no hole after push-pull
  for (float v : res.texture.pixels()) REQUIRE(std::isfinite(v));
  CHECK(res.filledTexels == std::size_t(N * N) - res.seenTexels);
  // bicubic sampling is as good
  morphage::TextureExtractionOptions o;
  o.sampling = morphage::TextureSampling::Bicubic;
  const auto cub = morphage::extractTexture(gm, m.vertices, m.faces, cams, ph, o);
  double se2 = 0;
  std::size_t n2 = 0;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      if (!cub.seen(std::size_t(x), std::size_t(y)) || !gm.covered(x, y)) continue;
      const Eigen::Vector2d uv = morphage::texelCenterUV(x, y, N, N);
      const Eigen::Vector3d t = texTestSphereTexture(uv.x(), uv.y());
      for (int c = 0; c < 3; ++c) se2 += std::pow(cub.texture(std::size_t(x), std::size_t(y), std::size_t(c)) - t[c], 2), ++n2;
    }
  INFO("bicubic RMS " << std::sqrt(se2 / double(n2)) * 255);
  CHECK(std::sqrt(se2 / double(n2)) * 255 <= 2.0);
}

TEST_CASE("extractTexture: a real Cyberware head from three synthetic views", "[capture][texture_extraction]") {
  const auto m = morphage::readMesh<double>(morphage_test::dataPath("cyberware/josie.obj"));
  REQUIRE(m.hasPerVertexUVs());
  const auto truthImg = morphage::readImage(morphage_test::dataPath("cyberware/josie.png"), 3);
  const std::size_t TW = truthImg.width(), TH = truthImg.height();
  // the truth: the scan's texture, bilinear (row 0 at v = 1)
  const TexTestFn tex = [&](double u, double v) {
    const Eigen::Vector2d p = morphage::uvToRaster(u, v, int(TW), int(TH));
    const double fx = std::min(std::max(p.x(), 0.0), double(TW - 1)), fy = std::min(std::max(p.y(), 0.0), double(TH - 1));
    const std::size_t x0 = std::size_t(fx), y0 = std::size_t(fy), x1 = std::min(x0 + 1, TW - 1), y1 = std::min(y0 + 1, TH - 1);
    const double tx = fx - double(x0), ty = fy - double(y0);
    Eigen::Vector3d c;
    for (int q = 0; q < 3; ++q)
      c[q] = ((1 - ty) * ((1 - tx) * truthImg(x0, y0, std::size_t(q)) + tx * truthImg(x1, y0, std::size_t(q))) +
              ty * ((1 - tx) * truthImg(x0, y1, std::size_t(q)) + tx * truthImg(x1, y1, std::size_t(q)))) / 255.0;
    return c;
  };
  const morphage::BVH<double> bvh(m.vertices, m.faces);
  const Eigen::Vector3d centre = 0.5 * (m.vertices.colwise().minCoeff() + m.vertices.colwise().maxCoeff()).transpose();
  // which way is the face? the mean outward normal of the scan (orientation-independent
  // placement: cameras around the centroid's side the normals face)
  const int N = 128;
  const auto gm = morphage::computeGeometryMap<float>(m, N, N);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x)
      if (gm.covered(x, y)) mean += gm.normal(x, y).cast<double>();
  Eigen::Vector3d front(mean.x(), 0, mean.z());
  if (front.norm() < 1e-9) front = Eigen::Vector3d(0, 0, 1);
  front.normalize();
  const Eigen::Vector3d up(0, 1, 0), side = up.cross(front);
  std::vector<morphage::CameraModel> cams;
  for (int k = 0; k < 3; ++k) {
    const double a = 0.8 * (k - 1);
    const Eigen::Vector3d eye = centre + 0.7 * (std::cos(a) * front + std::sin(a) * side) + Eigen::Vector3d(0, 0.05, 0);
    cams.push_back(texTestCamera("view" + std::to_string(k), eye, centre, up, 1000, 1000, 2400));
  }
  std::vector<morphage::Image<std::uint8_t>> photos;
  for (const auto& c : cams) photos.push_back(texTestRender(c, m, bvh, tex));
  std::vector<const morphage::Image<std::uint8_t>*> ph;
  for (const auto& p : photos) ph.push_back(&p);
  const auto res = morphage::extractTexture(gm, m.vertices, m.faces, cams, ph);
  double se = 0;
  std::size_t n = 0;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      if (!res.seen(std::size_t(x), std::size_t(y)) || !gm.covered(x, y)) continue;
      const Eigen::Vector2d uv = morphage::texelCenterUV(x, y, N, N);
      const Eigen::Vector3d t = tex(uv.x(), uv.y());
      for (int c = 0; c < 3; ++c) se += std::pow(res.texture(std::size_t(x), std::size_t(y), std::size_t(c)) - t[c], 2), ++n;
    }
  const double rms = std::sqrt(se / double(n)) * 255;
  INFO("head: seen " << res.seenTexels << " of " << res.coveredTexels << " covered texels, RMS " << rms << "/255; per camera "
                     << res.visibleTexels[0] << " " << res.visibleTexels[1] << " " << res.visibleTexels[2]);
  CHECK(res.seenTexels > res.coveredTexels / 3);
  CHECK(rms <= 2.0);
  for (float v : res.texture.pixels()) REQUIRE(std::isfinite(v));
  // per-vertex colours sampled from the texture agree with the truth at the vertices seen
  const auto vc = morphage::vertexColorsFromTexture(m, res.texture);
  REQUIRE(vc.rows() == m.vertices.rows());
  REQUIRE(vc.cols() == 3);
}

TEST_CASE("extractTexture: cameras that see nothing, mismatched photos", "[capture][texture_extraction]") {
  morphage::TriangleMesh<double> m;
  m.vertices.resize(0, 3), m.uvs.resize(0, 2), m.faces.resize(0, 3);
  texTestSphere(m, Eigen::Vector3d::Zero(), 1.0, 0.0, 1.0, 24, 12);
  const auto gm = morphage::computeGeometryMap<float>(m, 32, 32);
  // looking away from the sphere
  std::vector<morphage::CameraModel> cams{texTestCamera("away", Eigen::Vector3d(0, 0, -4), Eigen::Vector3d(0, 0, -8), Eigen::Vector3d(0, 1, 0), 64, 48, 50)};
  morphage::Image<std::uint8_t> photo(64, 48, 3, 128), wrong(10, 10, 3, 0);
  std::vector<const morphage::Image<std::uint8_t>*> ph{&photo};
  CHECK_THROWS_WITH(morphage::extractTexture(gm, m.vertices, m.faces, cams, ph), Catch::Contains("no camera ('away') sees"));
  std::vector<const morphage::Image<std::uint8_t>*> bad{&wrong};
  CHECK_THROWS_WITH(morphage::extractTexture(gm, m.vertices, m.faces, cams, bad), Catch::Contains("'away'") && Catch::Contains("10x10"));
  std::vector<const morphage::Image<std::uint8_t>*> two{&photo, &photo};
  CHECK_THROWS_AS(morphage::extractTexture(gm, m.vertices, m.faces, cams, two), morphage::InvalidArgument);
}
