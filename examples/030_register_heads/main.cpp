// 030_register_heads: register the MediaPipe canonical face onto the three Cyberware heads.
//
//   example_030_register_heads [OUT_DIR=out]
//
// Run from the repository root (reads tests/data/canonical_face.obj and
// tests/data/cyberware/{josie,paul,rikk}.obj). Per head it writes
//   register_<head>_before.png    left: the textured head; right: the template (blue) after the
//                                 similarity alignment, drawn where it is in front of the head
//   register_<head>_after.png     the registered template, shaded
//   register_<head>_distance.png  the registered template coloured by the distance of each vertex
//                                 to the head surface, viridis over [0, 5] mm (clamped)
//   register_<head>.obj           the registered template (template faces and UVs, metres)
// and prints mean / 95th-percentile distance in mm and the number of flipped triangles.
//
// Landmarks (automatic, deliberately simple): both meshes are +y up and look towards +z.
//  1. Nose tip on the head: the most forward (max z) vertex among those near the head's
//     left-right centre (|x - x_c| < 2.5 cm, x_c = median x of the frontmost 10% of vertices)
//     and away from the top and bottom cuts of the scan.
//  2. Pre-alignment: the canonical face is in centimetres of a real-sized face, so scale 0.01,
//     no rotation, translate its nose tip (vertex 4) onto the head's nose tip.
//  3. Six more canonical vertices (outer/inner eye corners 33/263/133/362, mouth corners 61/291)
//     are mapped through the pre-alignment and moved to their closest point on the head.
//  4. Umeyama similarity of the 7 canonical landmarks onto those 7 head points, then
//     NonRigidICP (default 8-level schedule) with the same 7 point landmarks (fading weight).
#include <morphage/geometry/bounding_box.hpp>
#include <morphage/geometry/closest_point.hpp>
#include <morphage/geometry/subdivide.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/registration/non_rigid_icp.hpp>
#include <morphage/registration/rigid_alignment.hpp>
#include <morphage/render/camera.hpp>
#include <morphage/render/rasterizer.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>
#include <string>
#include <utility>
#include <vector>
#include <filesystem>

namespace {

using Mesh = morphage::TriangleMesh<double>;

bool exists(const std::string& p) {
  return std::filesystem::exists(p);
}

// Nose tip of a head scan: see step 1 in the header comment.
Eigen::Index noseTip(const Mesh& head) {
  const auto& V = head.vertices;
  std::vector<std::pair<double, Eigen::Index>> byZ;
  for (Eigen::Index i = 0; i < V.rows(); ++i) byZ.emplace_back(-V(i, 2), i);
  std::sort(byZ.begin(), byZ.end());
  std::vector<double> xs;
  for (std::size_t k = 0; k < std::max<std::size_t>(1, byZ.size() / 10); ++k) xs.push_back(V(byZ[k].second, 0));
  std::nth_element(xs.begin(), xs.begin() + std::ptrdiff_t(xs.size() / 2), xs.end());
  const double xc = xs[xs.size() / 2];
  const double ylo = V.col(1).minCoeff() + 0.03, yhi = V.col(1).maxCoeff() - 0.02;
  Eigen::Index best = -1;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (std::abs(V(i, 0) - xc) < 0.025 && V(i, 1) > ylo && V(i, 1) < yhi && (best < 0 || V(i, 2) > V(best, 2))) best = i;
  if (best < 0) throw morphage::InvalidArgument("noseTip: no vertex in the central band of the head");
  return best;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const std::size_t i = std::size_t(pos);
  const double t = pos - double(i);
  return i + 1 < v.size() ? (1 - t) * v[i] + t * v[i + 1] : v.back();
}

Eigen::Vector3d faceNormal(const morphage::PointMatrix<double>& V, const Mesh::Triangles& F, Eigen::Index f) {
  const Eigen::Vector3d a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(), c = V.row(F(f, 2)).transpose();
  return (b - a).cross(c - a);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string outDir = argc > 1 ? argv[1] : "out";
    const std::string facePath = "tests/data/canonical_face.obj";
    if (!exists(facePath)) {
      std::fprintf(stderr, "example_030_register_heads: %s not found (run from the repository root)\n", facePath.c_str());
      return 1;
    }
    std::filesystem::create_directories(outDir);
    const Mesh canonical = morphage::readMesh<double>(facePath);
    const Mesh templ = morphage::subdivideMidpoint(morphage::subdivideMidpoint(canonical));  // 468 -> 7,257 vertices; originals keep their indices
    std::printf("template: %zu vertices, %zu triangles (canonical face subdivided twice)\n", templ.numVertices(),
                templ.numFaces());
    const std::vector<Eigen::Index> lmVertices{4, 33, 263, 133, 362, 61, 291};  // nose tip, eyes, mouth corners

    for (const std::string head : {"josie", "paul", "rikk"}) {
      const std::string headPath = "tests/data/cyberware/" + head + ".obj";
      const Mesh target = morphage::readMesh<double>(headPath);
      const morphage::ClosestPointQuery<double> surface(target.vertices, target.faces);

      // Landmarks: nose tip by the extreme point, the rest by the pre-alignment + closest point.
      const Eigen::Index nose = noseTip(target);
      const Eigen::Vector3d shift = target.vertices.row(nose).transpose() - 0.01 * canonical.vertices.row(4).transpose();
      const Eigen::Index L = Eigen::Index(lmVertices.size());
      morphage::PointMatrix<double> src(L, 3), dst(L, 3);
      for (Eigen::Index l = 0; l < L; ++l) {
        src.row(l) = templ.vertices.row(lmVertices[std::size_t(l)]);
        const Eigen::Vector3d p = 0.01 * src.row(l).transpose() + shift;
        if (l == 0) dst.row(l) = target.vertices.row(nose);
        else dst.row(l) = surface.closest(p).point.transpose();
      }
      const auto T = morphage::umeyamaTransform<double>(src, dst, true);
      Mesh aligned = templ;
      aligned.vertices = T.apply(templ.vertices);
      const double lmRms = std::sqrt((T.apply(src) - dst).rowwise().squaredNorm().mean());

      std::vector<morphage::PointLandmark> landmarks;
      for (Eigen::Index l = 0; l < L; ++l)
        landmarks.push_back({std::int64_t(lmVertices[std::size_t(l)]), dst.row(l).transpose(), 1.0});
      morphage::NonRigidICP<Mesh> nicp(aligned);
      nicp.setLandmarks(landmarks);
      const auto result = nicp.compute(target);
      Mesh registered = aligned;
      registered.vertices = result.vertices;

      // Distances of the registered vertices to the head surface, flipped triangles.
      const auto cps = morphage::closestPoints(target, registered.vertices);
      std::vector<double> distMM(cps.size());
      Eigen::VectorXd dist(Eigen::Index(cps.size()));
      for (std::size_t i = 0; i < cps.size(); ++i) {
        distMM[i] = 1000.0 * std::sqrt(cps[i].squaredDistance);
        dist(Eigen::Index(i)) = distMM[i];
      }
      double mean = 0;
      for (double d : distMM) mean += d;
      mean /= double(distMM.size());
      int flipped = 0;
      for (Eigen::Index f = 0; f < registered.faces.rows(); ++f)
        if (faceNormal(aligned.vertices, aligned.faces, f).dot(faceNormal(registered.vertices, registered.faces, f)) <= 0) ++flipped;

      // Pictures: one camera per head, framing the head from the front-right.
      morphage::Camera camera;
      camera.width = 512;
      camera.height = 512;
      camera.fovY = 25;
      camera = camera.fitToBox(morphage::boundingBox(target), Eigen::Vector3d(-0.35, -0.2, -1.0), 0.04);
      morphage::RenderOptions options;
      options.supersampling = 3;
      options.background = Eigen::Vector3d(1, 1, 1);
      options.baseColor = Eigen::Vector3d(0.85, 0.78, 0.72);
      morphage::Image<std::uint8_t> texture;
      const std::string texPath = "tests/data/cyberware/" + head + ".png";
      if (exists(texPath)) texture = morphage::readImage(texPath);
      const auto headLook = morphage::appearanceOf(target, texture.empty() ? morphage::ImageView<const std::uint8_t>() : texture.view());
      const morphage::Rasterizer raster(camera, options);
      const auto headImg = raster.render(target, headLook);
      morphage::RenderOptions blue = options;
      blue.colorSource = morphage::ColorSource::Uniform;
      blue.baseColor = Eigen::Vector3d(0.25, 0.45, 0.95);
      const auto tmplImg = morphage::Rasterizer(camera, blue).render(aligned);
      // Side by side; the right half shows the template wherever it is in front of the head
      // (the depth buffers are per pixel centre; the supersampled colours are mixed as is).
      morphage::Image<std::uint8_t> before(2 * camera.width, camera.height, 3, 255);
      for (std::size_t y = 0; y < std::size_t(camera.height); ++y)
        for (std::size_t x = 0; x < std::size_t(camera.width); ++x) {
          const bool tmplFront = tmplImg.depth(x, y) < headImg.depth(x, y);
          for (std::size_t c = 0; c < 3; ++c) {
            before(x, y, c) = headImg.image(x, y, c);
            before(x + std::size_t(camera.width), y, c) = tmplFront ? tmplImg.image(x, y, c) : headImg.image(x, y, c);
          }
        }
      morphage::writePNG(outDir + "/register_" + head + "_before.png", before.view());
      // The registered template alone: frame it instead of the whole scan.
      const morphage::Rasterizer faceRaster(
          camera.fitToBox(morphage::boundingBox(registered), Eigen::Vector3d(-0.35, -0.2, -1.0), 0.04), options);
      const auto after = faceRaster.render(registered);
      morphage::writePNG(outDir + "/register_" + head + "_after.png", after.image.view());
      const double rangeMM = 5.0;
      const auto distImg = faceRaster.renderScalarField(registered, dist, 0.0, rangeMM);
      morphage::writePNG(outDir + "/register_" + head + "_distance.png", distImg.image.view());
      morphage::writeMesh(outDir + "/register_" + head + ".obj", registered);

      std::printf("%s: nose tip vertex %lld, landmark rms after similarity %.1f mm, scale %.4f (cm->m 0.01)\n", head.c_str(),
                  static_cast<long long>(nose), 1000 * lmRms, T.scale);
      std::printf("%s: %d ICP iterations in %.1f s; distance to the head: mean %.2f mm, 95th percentile %.2f mm, "
                  "max %.2f mm; %d of %zu triangles flipped; distance picture range [0, %.0f] mm\n",
                  head.c_str(), result.report.iterations, result.report.seconds, mean, percentile(distMM, 0.95),
                  *std::max_element(distMM.begin(), distMM.end()), flipped, registered.numFaces(), rangeMM);
      // The scans are cut flat at the top and bottom; template parts beyond a cut have no data to
      // fit and stay off the surface (yellow in the distance picture) without the fit failing.
      const auto far = std::count_if(distMM.begin(), distMM.end(), [&](double d) { return d > rangeMM; });
      std::printf("%s: %.1f%% of the vertices farther than %.0f mm (template beyond the scan's cut edges)\n", head.c_str(),
                  100.0 * double(far) / double(distMM.size()), rangeMM);
    }
    std::printf("wrote %s/register_{josie,paul,rikk}{_before,_after,_distance}.png and .obj\n", outDir.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_030_register_heads: %s\n", e.what());
    return 1;
  }
}
