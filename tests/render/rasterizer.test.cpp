// The small rasterizer against analytic coverage, depth order, Lambert shading, perspective-
// correct texturing and ray casting through the BVH.
#include <morphage/geometry/bounding_box.hpp>
#include <morphage/geometry/bvh.hpp>
#include <morphage/render/camera.hpp>
#include <morphage/render/rasterizer.hpp>

#include <cmath>

#include "geometry/shapes.hpp"
#include "support/test_support.hpp"

using namespace morphage;

namespace {

/// Axis-aligned rectangle [x0,x1] x [y0,y1] in the plane z, split into two triangles
/// (counter-clockwise seen from +z).
TriangleMesh<double> rectangle(double x0, double y0, double x1, double y1, double z = 0) {
  TriangleMesh<double> m;
  m.vertices.resize(4, 3);
  m.vertices << x0, y0, z, x1, y0, z, x1, y1, z, x0, y1, z;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 0, 2, 3;
  return m;
}

/// Orthographic camera looking down -z with one pixel per world unit: pixel x = world x,
/// pixel y = height - world y.
Camera pixelCamera(int w, int h) {
  return Camera::orthographic(Eigen::Vector3d(w / 2.0, h / 2.0, 10), Eigen::Vector3d(w / 2.0, h / 2.0, 0),
                              Eigen::Vector3d(0, 1, 0), double(h), w, h);
}

RenderOptions unlit() {
  RenderOptions o;
  o.shade = false;
  o.background = Eigen::Vector3d::Zero();
  o.baseColor = Eigen::Vector3d::Ones();
  return o;
}

}  // namespace

TEST_CASE("A rectangle facing the camera covers exactly the pixel centres inside it", "[render][coverage]") {
  const int W = 64, H = 48;
  const Camera cam = pixelCamera(W, H);
  struct Case {
    double x0, y0, x1, y1;
  };
  for (const Case& c : {Case{10.3, 5.2, 30.7, 20.9}, Case{10, 10, 30, 30}, Case{-5, -5, 70, 60}, Case{0.5, 0.5, 1.5, 1.5}}) {
    const auto m = rectangle(c.x0, c.y0, c.x1, c.y1);
    const auto r = renderMesh(m, cam, unlit());
    // Brute force over pixel centres; y flips.
    std::size_t expect = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const double wx = x + 0.5, wy = H - (y + 0.5);
        const bool in = wx >= c.x0 && wx <= c.x1 && wy >= c.y0 && wy <= c.y1;
        expect += in ? 1 : 0;
        // Interior centres (away from the outline) must be covered, exterior ones not.
        const bool strictlyIn = wx > c.x0 && wx < c.x1 && wy > c.y0 && wy < c.y1;
        if (strictlyIn) REQUIRE(r.faceId(std::size_t(x), std::size_t(y)) >= 0);
        if (!in) REQUIRE(r.faceId(std::size_t(x), std::size_t(y)) == -1);
        REQUIRE(int(r.image(std::size_t(x), std::size_t(y), 0)) == (r.faceId(std::size_t(x), std::size_t(y)) >= 0 ? 255 : 0));
      }
    // Where centres lie exactly on the outline the tie rule decides; the diagonal shared by the
    // two triangles passes through centres for the integer square and must be covered once.
    if (c.x0 == 0.5) {
      // Unit square whose corners are exactly 4 pixel centres: the tie rule keeps some, not all.
      CHECK(expect == 4);
      CHECK(r.coveredPixels() >= 1);
      CHECK(r.coveredPixels() <= expect);
    } else {
      CHECK(r.coveredPixels() == expect);
    }
  }
  // 20 x 20 square with integer corners: centres never on the outline, all 400 inside, and the
  // 20 centres on the shared diagonal belong to exactly one face each.
  const auto sq = rectangle(10, 10, 30, 30);
  const auto r = renderMesh(sq, cam, unlit());
  CHECK(r.coveredPixels() == 400);
  std::size_t f0 = 0, f1 = 0;
  for (std::int32_t f : r.faceId.pixels()) {
    f0 += f == 0;
    f1 += f == 1;
  }
  // Triangle areas are 200 each; the 20 diagonal centres go to one side.
  CHECK(f0 + f1 == 400);
  CHECK(((f0 == 210 && f1 == 190) || (f0 == 190 && f1 == 210)));
}

TEST_CASE("Z-buffer keeps the nearer of two overlapping triangles in either draw order", "[render][depth]") {
  const Camera cam = Camera::lookAt(Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 1, 0), 40, 80, 80);
  for (int order = 0; order < 2; ++order) {
    TriangleMesh<double> m;
    m.vertices.resize(6, 3);
    const double zNear = 1.0, zFar = -1.0;
    const double za = order == 0 ? zFar : zNear, zb = order == 0 ? zNear : zFar;
    m.vertices << -1, -1, za, 1, -1, za, 0, 1, za,  // face 0
        -1, 1, zb, 0, -1, zb, 1, 1, zb;           // face 1 (inverted triangle, overlapping)
    m.faces.resize(2, 3);
    m.faces << 0, 1, 2, 3, 4, 5;
    m.colors.resize(6, 3);
    const Eigen::RowVector3d ca = order == 0 ? Eigen::RowVector3d(1, 0, 0) : Eigen::RowVector3d(0, 0, 1);
    const Eigen::RowVector3d cb = order == 0 ? Eigen::RowVector3d(0, 0, 1) : Eigen::RowVector3d(1, 0, 0);
    m.colors << ca, ca, ca, cb, cb, cb;  // the near triangle is always blue
    RenderOptions o = unlit();
    const auto r = renderMesh(m, cam, o, appearanceOf(m));
    const int nearFace = order == 0 ? 1 : 0;
    // The image centre is inside both triangles.
    CHECK(r.faceId(40, 40) == nearFace);
    CHECK(int(r.image(40, 40, 2)) == 255);
    CHECK(int(r.image(40, 40, 0)) == 0);
    CHECK(r.depth(40, 40) == Approx(5.0 - zNear).epsilon(1e-5));
    // Pixels where only the far triangle is visible are red.
    std::size_t red = 0;
    for (int y = 0; y < 80; ++y)
      for (int x = 0; x < 80; ++x)
        if (r.image(std::size_t(x), std::size_t(y), 0) == 255) {
          ++red;
          REQUIRE(r.faceId(std::size_t(x), std::size_t(y)) == 1 - nearFace);
        }
    CHECK(red > 50);
  }
}

TEST_CASE("Lambert: pixel intensity is max(0, n . l) with a directional light", "[render][shading]") {
  // A rectangle tilted about the x axis, seen head-on-ish from +z.
  const double tilt = 0.4;
  TriangleMesh<double> m = rectangle(-1, -1, 1, 1);
  for (Eigen::Index i = 0; i < 4; ++i) {
    const double y = m.vertices(i, 1);
    m.vertices(i, 1) = y * std::cos(tilt);
    m.vertices(i, 2) = y * std::sin(tilt);
  }
  const Eigen::Vector3d n(0, -std::sin(tilt), std::cos(tilt));
  const Camera cam = Camera::lookAt(Eigen::Vector3d(0, 0, 6), Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 1, 0), 30, 64, 64);
  for (const Eigen::Vector3d& l : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.3, -0.5, 0.8), Eigen::Vector3d(1, 1, 0.2),
                                   Eigen::Vector3d(0, 0.2, -1)}) {
    RenderOptions o;
    o.ambient = 0;
    o.diffuse = 1;
    o.baseColor = Eigen::Vector3d::Ones();
    o.lightDirection = l;
    o.lightInCameraFrame = false;
    o.smoothNormals = false;
    const auto r = renderMesh(m, cam, o);
    const double expect = 255.0 * std::max(0.0, n.dot(l.normalized()));
    for (int c = 0; c < 3; ++c) CHECK(double(r.image(32, 32, std::size_t(c))) == Approx(expect).margin(0.51));
    // Smooth shading with the (constant) vertex normals of a plane gives the same.
    o.smoothNormals = true;
    const auto rs = renderMesh(m, cam, o);
    CHECK(double(rs.image(20, 40, 1)) == Approx(expect).margin(0.51));
  }
  // Ambient adds a constant; a light in the camera frame along +z (towards the viewer) equals
  // the world light (0, 0, 1) for a camera on the +z axis.
  RenderOptions o;
  o.ambient = 0.2;
  o.diffuse = 0.5;
  o.baseColor = Eigen::Vector3d(1, 0.5, 0.25);
  o.lightDirection = Eigen::Vector3d(0, 0, 1);
  o.lightInCameraFrame = true;
  const auto r = renderMesh(m, cam, o);
  const double i = 0.2 + 0.5 * n.z();
  CHECK(double(r.image(32, 32, 0)) == Approx(255 * i).margin(0.51));
  CHECK(double(r.image(32, 32, 1)) == Approx(255 * i * 0.5).margin(0.51));
  CHECK(double(r.image(32, 32, 2)) == Approx(255 * i * 0.25).margin(0.51));
}

TEST_CASE("Texture lookup is perspective-correct on an oblique checkerboard quad", "[render][texture]") {
  // Quad in the plane y = 0, x and z in [-1, 1], u = (x+1)/2, v = (z+1)/2; two triangles only,
  // so screen-space (affine) interpolation would be visibly wrong.
  TriangleMesh<double> m;
  m.vertices.resize(4, 3);
  m.vertices << -1, 0, 1, 1, 0, 1, 1, 0, -1, -1, 0, -1;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 0, 2, 3;
  m.uvs.resize(4, 2);
  m.uvs << 0, 1, 1, 1, 1, 0, 0, 0;
  const int T = 128, cell = 16;
  Image<std::uint8_t> tex(T, T, 3);
  for (int y = 0; y < T; ++y)
    for (int x = 0; x < T; ++x)
      for (int c = 0; c < 3; ++c) tex(std::size_t(x), std::size_t(y), std::size_t(c)) = ((x / cell + y / cell) % 2) ? 0 : 255;
  const Camera cam = Camera::lookAt(Eigen::Vector3d(0, 0.7, 2.0), Eigen::Vector3d(0, 0, -0.2), Eigen::Vector3d(0, 1, 0), 60, 160, 120);
  RenderOptions o = unlit();
  o.background = Eigen::Vector3d(0.5, 0.5, 0.5);

  for (int layout = 0; layout < 2; ++layout) {
    TriangleMesh<double> mm = m;
    if (layout == 1) {  // per-corner UVs through uvFaces (a seamed layout) must behave the same
      mm.uvs.resize(6, 2);
      mm.uvs << 0, 1, 1, 1, 1, 0, 0, 1, 1, 0, 0, 0;
      mm.uvFaces.resize(2, 3);
      mm.uvFaces << 0, 1, 2, 3, 4, 5;
    }
    const auto r = renderMesh(mm, cam, o, appearanceOf(mm, tex.view()));
    int checked = 0, wrong = 0, affineWrong = 0;
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        const auto ray = cam.pixelRay(x + 0.5, y + 0.5);
        if (ray.second.y() >= 0) continue;
        const double t = -ray.first.y() / ray.second.y();
        const Eigen::Vector3d p = ray.first + t * ray.second;
        const double u = (p.x() + 1) / 2, v = (p.z() + 1) / 2;
        if (u < 0 || u > 1 || v < 0 || v > 1) continue;
        const double tx = u * T, ty = (1 - v) * T;
        // Stay 1.5 texels from cell borders, where bilinear filtering blends.
        const double bx = std::fmod(tx, cell), by = std::fmod(ty, cell);
        if (bx < 1.5 || bx > cell - 1.5 || by < 1.5 || by > cell - 1.5) continue;
        const int expect = ((int(tx) / cell + int(ty) / cell) % 2) ? 0 : 255;
        ++checked;
        wrong += std::abs(int(r.image(std::size_t(x), std::size_t(y), 0)) - expect) > 2 ? 1 : 0;
        // What affine interpolation of the visible face's UVs would have shown: the screen-space
        // barycentrics of the projected corners.
        const std::int32_t f = r.faceId(std::size_t(x), std::size_t(y));
        REQUIRE(f >= 0);
        Eigen::Vector2d P[3];
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d q = cam.project(m.vertices.row(m.faces(f, k)).transpose());
          P[k] = q.head<2>();
        }
        const Eigen::Vector2d s(x + 0.5, y + 0.5);
        const auto cross2 = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); };
        const double A = cross2(P[1] - P[0], P[2] - P[0]);
        const double l1 = cross2(s - P[0], P[2] - P[0]) / A, l2 = cross2(P[1] - P[0], s - P[0]) / A;
        const Eigen::Vector2d uvA = (1 - l1 - l2) * m.uvs.row(m.faces(f, 0)).transpose() +
                                    l1 * m.uvs.row(m.faces(f, 1)).transpose() + l2 * m.uvs.row(m.faces(f, 2)).transpose();
        const double ax = uvA.x() * T, ay = (1 - uvA.y()) * T;
        const int affine = ((int(ax) / cell + int(ay) / cell) % 2) ? 0 : 255;
        affineWrong += affine != expect ? 1 : 0;
      }
    CHECK(checked > 3000);
    CHECK(wrong == 0);
    CHECK(affineWrong > checked / 10);  // the scene does discriminate correct from affine
    // The barycentric buffer reproduces the perspective-correct UV at a covered pixel.
    const std::int32_t f = r.faceId(80, 80);
    REQUIRE(f >= 0);
    const double w1 = r.barycentric(80, 80, 0), w2 = r.barycentric(80, 80, 1);
    const Eigen::Vector3d p = (1 - w1 - w2) * m.vertices.row(m.faces(f, 0)).transpose() +
                              w1 * m.vertices.row(m.faces(f, 1)).transpose() + w2 * m.vertices.row(m.faces(f, 2)).transpose();
    const auto ray = cam.pixelRay(80.5, 80.5);
    const Eigen::Vector3d hit = ray.first + (-ray.first.y() / ray.second.y()) * ray.second;
    CHECK((p - hit).norm() < 1e-5);
    CHECK(double(r.depth(80, 80)) == Approx((hit - cam.eye).dot(cam.forward())).epsilon(1e-5));
  }
}

TEST_CASE("Face-id buffer equals BVH ray casting (perspective, with near-plane clipping)", "[render][visibility]") {
  const auto tor = morphage_test::torus<double>(48, 24, 1.0, 0.35);
  // Torus seen obliquely; and a large ground grid that extends behind the camera (clipping).
  auto ground = morphage_test::grid<double>(20, 20, 1.0);
  for (Eigen::Index i = 0; i < ground.vertices.rows(); ++i) {
    const Eigen::RowVector3d p = ground.vertices.row(i);
    ground.vertices.row(i) << p.x() - 10, -0.5, -(p.y() - 10);  // y = -0.5 plane, facing +y
  }
  struct Scene {
    const TriangleMesh<double>* mesh;
    Camera cam;
  };
  Camera persp = Camera::lookAt(Eigen::Vector3d(0.4, 2.2, 2.6), Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 1, 0), 45, 96, 80);
  Camera inside = Camera::lookAt(Eigen::Vector3d(0, 0.5, 0), Eigen::Vector3d(0, -0.2, -3), Eigen::Vector3d(0, 1, 0), 70, 96, 80);
  Camera ortho = Camera::orthographic(Eigen::Vector3d(0, 3, 3), Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 1, 0), 3.0, 96, 80);
  inside.nearPlane = 0.05;
  for (const Scene& sc : {Scene{&tor, persp}, Scene{&ground, inside}, Scene{&tor, ortho}}) {
    const BVH<double> bvh(*sc.mesh);
    const auto r = renderMesh(*sc.mesh, sc.cam, unlit());
    int agree = 0, total = 0, covered = 0;
    for (int y = 0; y < sc.cam.height; ++y)
      for (int x = 0; x < sc.cam.width; ++x) {
        const auto pr = sc.cam.pixelRay(x + 0.5, y + 0.5);
        Ray<double> ray;
        ray.origin = pr.first;
        ray.direction = pr.second;
        // Same near plane as the rasterizer (depth along the view axis).
        ray.tMin = sc.cam.nearPlane / pr.second.dot(sc.cam.forward());
        const auto h = bvh.intersect(ray);
        const std::int32_t f = r.faceId(std::size_t(x), std::size_t(y));
        ++total;
        covered += f >= 0;
        if (h.face == f) {
          ++agree;
          if (f >= 0) {
            const double depth = (h.t * pr.second).dot(sc.cam.forward());
            REQUIRE(double(r.depth(std::size_t(x), std::size_t(y))) == Approx(depth).epsilon(1e-4));
          }
        } else if (h.hit() && f >= 0) {
          // Disagreement only on shared edges: same depth either way.
          const double depth = (h.t * pr.second).dot(sc.cam.forward());
          CHECK(double(r.depth(std::size_t(x), std::size_t(y))) == Approx(depth).epsilon(1e-3));
        }
      }
    CHECK(covered > total / 10);
    CHECK(agree >= total - total / 100);  // > 99 % identical; rest are edge ties
  }
}

TEST_CASE("Supersampling antialiases edges and keeps interiors and the id buffer", "[render][supersampling]") {
  const Camera cam = pixelCamera(40, 40);
  const auto m = rectangle(10.25, 10.25, 29.75, 29.75);
  RenderOptions o = unlit();
  const auto r1 = renderMesh(m, cam, o);
  o.supersampling = 4;
  const auto r4 = renderMesh(m, cam, o);
  CHECK(r4.faceId.pixels() == r1.faceId.pixels());
  CHECK(int(r4.image(20, 20, 0)) == 255);
  CHECK(int(r4.image(2, 2, 0)) == 0);
  // The left edge at x = 10.25 covers 3 of 4 sample columns of pixel 10: 191.
  CHECK(int(r4.image(10, 20, 0)) == 191);
  // A corner pixel: 3 x 3 of 16 samples.
  CHECK(int(r4.image(10, 29, 0)) == int(std::lround(255.0 * 9 / 16)));
  CHECK(int(r1.image(10, 20, 0)) == 255);  // the centre 10.5 > 10.25: covered
  CHECK(int(r1.image(9, 20, 0)) == 0);
}

TEST_CASE("Vertex colors, scalar fields and normal colors", "[render][color]") {
  const Camera cam = pixelCamera(60, 60);
  TriangleMesh<double> m;
  m.vertices.resize(3, 3);
  m.vertices << 0.5, 0.5, 0, 59.5, 0.5, 0, 0.5, 59.5, 0;
  m.faces.resize(1, 3);
  m.faces << 0, 1, 2;
  m.colors.resize(3, 3);
  m.colors << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  const auto r = renderMesh(m, cam, unlit(), appearanceOf(m));
  // Pixel (x, y) centre at world (x + 0.5, 60 - y - 0.5): weights are linear in world x, y.
  for (auto [x, y] : {std::pair<int, int>{10, 40}, {30, 45}, {5, 10}}) {
    const double wx = x + 0.5, wy = 60 - y - 0.5;
    const double w1 = (wx - 0.5) / 59.0, w2 = (wy - 0.5) / 59.0, w0 = 1 - w1 - w2;
    CHECK(double(r.image(std::size_t(x), std::size_t(y), 0)) == Approx(255 * w0).margin(0.51));
    CHECK(double(r.image(std::size_t(x), std::size_t(y), 1)) == Approx(255 * w1).margin(0.51));
    CHECK(double(r.image(std::size_t(x), std::size_t(y), 2)) == Approx(255 * w2).margin(0.51));
  }
  // Scalar field s = vertex x coordinate, fixed range [0, 60] -> viridis((x + 0.5) / 60).
  Eigen::VectorXd s = m.vertices.col(0);
  const auto rs = renderScalarField(m, cam, s, unlit(), 0.0, 60.0);
  for (int x : {3, 20, 40}) {
    const Eigen::Vector3d c = viridis((x + 0.5) / 60.0);
    for (int k = 0; k < 3; ++k) CHECK(double(rs.image(std::size_t(x), 55, std::size_t(k))) == Approx(255 * c(k)).margin(0.51));
  }
  // viridis endpoints (#440154, #FDE725) and clamping.
  CHECK((viridis(0.0) * 255 - Eigen::Vector3d(68, 1, 84)).norm() < 1e-9);
  CHECK((viridis(1.0) * 255 - Eigen::Vector3d(253, 231, 37)).norm() < 1e-9);
  CHECK(viridis(2.0) == viridis(1.0));
  CHECK(viridis(std::nan("")) == viridis(0.0));
  // Missing values show missingColor.
  Eigen::VectorXd sn = Eigen::VectorXd::Constant(3, std::nan(""));
  RenderOptions on = unlit();
  on.missingColor = Eigen::Vector3d(0, 1, 0);
  const auto rn = renderScalarField(m, cam, sn, on);
  CHECK(int(rn.image(10, 40, 1)) == 255);
  CHECK(int(rn.image(10, 40, 0)) == 0);
  // Normal colors: +z facing -> (0.5, 0.5, 1).
  RenderOptions onrm = unlit();
  onrm.colorSource = ColorSource::Normals;
  const auto rnrm = renderMesh(m, cam, onrm);
  CHECK(int(rnrm.image(10, 40, 0)) == 128);
  CHECK(int(rnrm.image(10, 40, 2)) == 255);
  // Back-face culling removes a triangle seen from behind.
  const Camera behind = Camera::orthographic(Eigen::Vector3d(30, 30, -10), Eigen::Vector3d(30, 30, 0),
                                             Eigen::Vector3d(0, 1, 0), 60, 60, 60);
  CHECK(renderMesh(m, behind, unlit()).coveredPixels() > 1000);
  RenderOptions cull = unlit();
  cull.cullBackFaces = true;
  CHECK(renderMesh(m, behind, cull).coveredPixels() == 0);
}

TEST_CASE("Camera projection, pixel rays and fitToBox", "[render][camera]") {
  const Camera c = Camera::lookAt(Eigen::Vector3d(1, 2, 5), Eigen::Vector3d(0, 0.5, 0), Eigen::Vector3d(0, 1, 0), 35, 200, 100);
  const Eigen::Vector3d p(0.3, -0.2, 0.4);
  const Eigen::Vector3d q = c.project(p);
  const auto ray = c.pixelRay(q.x(), q.y());
  const Eigen::Vector3d back = ray.first + ray.second * (q.z() / ray.second.dot(c.forward()));
  CHECK((back - p).norm() < 1e-9);
  // The target projects to the image centre.
  const Eigen::Vector3d t = c.project(c.target);
  CHECK(t.x() == Approx(100));
  CHECK(t.y() == Approx(50));
  // Up in the world is up in the picture (smaller row).
  CHECK(c.project(c.target + Eigen::Vector3d(0, 0.1, 0)).y() < 50);
  CHECK(c.project(c.target + c.right() * 0.1).x() > 100);

  const auto sphere = morphage_test::uvSphere<float>(16, 32, 3.0);
  for (Projection proj : {Projection::Perspective, Projection::Orthographic}) {
    Camera base;
    base.projection = proj;
    base.width = 120;
    base.height = 90;
    const Camera fit = base.fitToBox(boundingBox(sphere), Eigen::Vector3d(-1, -0.5, -2), 0.1);
    double minx = 1e9, maxx = -1e9, miny = 1e9, maxy = -1e9;
    for (Eigen::Index i = 0; i < sphere.vertices.rows(); ++i) {
      const Eigen::Vector3d pp = fit.project(sphere.vertices.row(i).transpose().cast<double>());
      minx = std::min(minx, pp.x());
      maxx = std::max(maxx, pp.x());
      miny = std::min(miny, pp.y());
      maxy = std::max(maxy, pp.y());
      CHECK(pp.z() > fit.nearPlane);
      CHECK(pp.z() < fit.farPlane);
    }
    // Within the frame (10% margin on each side: 12 px left/right, 9 px top/bottom).
    CHECK(minx >= 12 - 1e-6);
    CHECK(maxx <= 108 + 1e-6);
    CHECK(miny >= 9 - 1e-6);
    CHECK(maxy <= 81 + 1e-6);
    CHECK(maxy - miny > 40);
    // Tight: some box corner touches the allowed frame.
    const auto bb = boundingBox(sphere);
    double slack = 1e9;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner(k & 1 ? bb.max().x() : bb.min().x(), k & 2 ? bb.max().y() : bb.min().y(),
                                   k & 4 ? bb.max().z() : bb.min().z());
      const Eigen::Vector3d pc = fit.project(corner);
      CHECK(pc.x() >= 12 - 1e-6);
      CHECK(pc.x() <= 108 + 1e-6);
      CHECK(pc.y() >= 9 - 1e-6);
      CHECK(pc.y() <= 81 + 1e-6);
      slack = std::min({slack, pc.x() - 12, 108 - pc.x(), pc.y() - 9, 81 - pc.y()});
    }
    CHECK(slack < 1e-6);
    CHECK(renderMesh(sphere, fit).coveredPixels() > 1000);  // pi * 20^2 for a 40 px disc
  }
  CHECK_THROWS_AS(Camera::lookAt(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), 30, 10, 10),
                  InvalidArgument);
  CHECK_THROWS_AS(Camera::lookAt(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 1, 0), 30, 0, 10),
                  InvalidArgument);
  CHECK_THROWS_AS(Camera().fitToBox(Eigen::AlignedBox3d(), Eigen::Vector3d(0, 0, -1)), InvalidArgument);
}

TEST_CASE("Rasterizer rejects malformed attributes and options", "[render][validation]") {
  auto m = rectangle(0, 0, 1, 1);
  const Camera cam = pixelCamera(8, 8);
  MeshAppearance a;
  a.vertexColors = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>::Zero(3, 3);
  RenderOptions o;
  o.colorSource = ColorSource::VertexColors;
  CHECK_THROWS_WITH(renderMesh(m, cam, o, a), Catch::Contains("vertexColors has 3 rows, expected 4"));
  o.colorSource = ColorSource::Texture;
  CHECK_THROWS_AS(renderMesh(m, cam, o, a), InvalidArgument);
  RenderOptions ss;
  ss.supersampling = 0;
  CHECK_THROWS_AS(Rasterizer(cam, ss), InvalidArgument);
  Eigen::VectorXd s(2);
  CHECK_THROWS_AS(renderScalarField(m, cam, s), InvalidArgument);
  m.vertices(0, 0) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(renderMesh(m, cam), Catch::Contains("non-finite"));
}
