// 010_pca_model: PCA face models (thesis chapter 3) and the picture of their first modes
// (thesis Figure 3.3: mean and +-3 sigma of the first principal components, shaded).
//
//   example_010_pca_model [out_dir] [data_dir]
//
// Two models:
//  1. From the three real Cyberware heads (tests/data/cyberware/{josie,paul,rikk}.obj, one 40x40
//     grid in correspondence): 3 samples give 2 components. Written to pca_cyberware.png.
//  2. From a SYNTHETIC population of 200 faces on the canonical MediaPipe face mesh
//     (tests/data/canonical_face.obj). It is generated, not measured: each face is the canonical
//     mesh deformed by smooth fields with random weights: overall width, face height, nose
//     protrusion, jaw width, cheek fullness, chin length, brow height, plus 6 random smooth
//     Gaussian bumps (radius 2 cm, amplitude 0.15 cm). Written to pca_synthetic.png.
// Each picture has one row per mode: -3 sigma, mean, +3 sigma.
#include <morphage/core/random.hpp>
#include <morphage/geometry/triangle_mesh.hpp>
#include <morphage/image/image.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/model/morphable_model.hpp>
#include <morphage/model/pca_model.hpp>
#include <morphage/render/camera.hpp>
#include <morphage/render/rasterizer.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <filesystem>
#include <vector>

namespace {

using Mesh = morphage::TriangleMesh<double>;

bool exists(const std::string& p) {
  return std::filesystem::exists(p);
}

/// Renders mean and +-3 sigma of the first `modes` components in a grid (rows = modes).
morphage::Image<std::uint8_t> modeGrid(const morphage::MorphableModel<double>& mm, int modes, const Eigen::Vector3d& view,
                                       const Eigen::Vector3d& up, int tile) {
  const auto& pca = mm.shape();
  modes = std::min<int>(modes, int(pca.numComponents()));
  // One camera for all tiles, framing the mean.
  const Mesh mean = mm.mean();
  Eigen::AlignedBox<double, 3> box;
  for (Eigen::Index v = 0; v < mean.vertices.rows(); ++v) box.extend(mean.vertices.row(v).transpose());
  // Leave room for +-3 sigma.
  const Eigen::Vector3d grow = 0.15 * box.diagonal();
  box.extend(box.min() - grow);
  box.extend(box.max() + grow);
  morphage::Camera cam = morphage::Camera::lookAt(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::Zero(), up, 25.0, tile, tile);
  cam = cam.fitToBox(box, view, 0.02);
  morphage::RenderOptions ro;
  ro.colorSource = mm.hasColor() ? morphage::ColorSource::VertexColors : morphage::ColorSource::Uniform;
  ro.supersampling = 2;
  ro.visibilityBuffers = false;
  morphage::Image<std::uint8_t> grid(std::size_t(3 * tile), std::size_t(modes * tile), 3, 255);
  for (int m = 0; m < modes; ++m)
    for (int c = 0; c < 3; ++c) {
      Eigen::VectorXd a = Eigen::VectorXd::Zero(pca.numComponents());
      a(m) = 3.0 * (c - 1);  // -3, 0, +3 standard deviations (alpha is in units of sigma)
      const Mesh mesh = mm.instance(a);
      morphage::MeshAppearance app;
      if (mm.hasColor()) app.vertexColors = mesh.colors.cwiseMax(0.0).cwiseMin(1.0);
      const auto r = morphage::renderMesh(mesh, cam, ro, app);
      for (int y = 0; y < tile; ++y)
        for (int x = 0; x < tile; ++x)
          for (int ch = 0; ch < 3; ++ch)
            grid(std::size_t(c * tile + x), std::size_t(m * tile + y), std::size_t(ch)) =
                r.image(std::size_t(x), std::size_t(y), std::size_t(ch));
    }
  return grid;
}

/// The documented synthetic population (see the file comment). Canonical mesh in cm, +y up,
/// +z towards the viewer.
std::vector<Mesh> syntheticPopulation(const Mesh& base, int count, std::uint64_t seed) {
  morphage::Random rng(seed);
  Eigen::AlignedBox<double, 3> box;
  for (Eigen::Index v = 0; v < base.vertices.rows(); ++v) box.extend(base.vertices.row(v).transpose());
  const Eigen::Vector3d c = box.center(), ext = box.diagonal();
  // Nose tip: the vertex with the largest z.
  Eigen::Index tip = 0;
  base.vertices.col(2).maxCoeff(&tip);
  const Eigen::Vector3d nose = base.vertices.row(tip).transpose();
  auto bump = [](const Eigen::Vector3d& p, const Eigen::Vector3d& q, double r) {
    return std::exp(-(p - q).squaredNorm() / (2 * r * r));
  };
  std::vector<Mesh> out;
  for (int s = 0; s < count; ++s) {
    const double width = 0.05 * rng.normal(), height = 0.04 * rng.normal(), noseOut = 0.4 * rng.normal(),
                 jaw = 0.3 * rng.normal(), cheek = 0.25 * rng.normal(), chin = 0.3 * rng.normal(), brow = 0.2 * rng.normal();
    std::vector<std::pair<Eigen::Vector3d, double>> bumps;
    for (int b = 0; b < 6; ++b) {
      const Eigen::Vector3d q(rng.uniform(box.min().x(), box.max().x()), rng.uniform(box.min().y(), box.max().y()), 0);
      bumps.emplace_back(q, 0.15 * rng.normal());
    }
    Mesh m = base;
    for (Eigen::Index v = 0; v < m.vertices.rows(); ++v) {
      const Eigen::Vector3d p = base.vertices.row(v).transpose();
      const double yn = (p.y() - c.y()) / (0.5 * ext.y());  // -1 chin .. +1 forehead
      const double xn = (p.x() - c.x()) / (0.5 * ext.x());
      Eigen::Vector3d q = p;
      q.x() = c.x() + (p.x() - c.x()) * (1 + width + jaw * 0.1 * std::max(0.0, -yn));
      q.y() = c.y() + (p.y() - c.y()) * (1 + height) - chin * std::max(0.0, -yn - 0.5);
      q.z() += noseOut * bump(p, nose, 1.5);
      q.z() += cheek * std::exp(-((std::abs(xn) - 0.55) * (std::abs(xn) - 0.55) + yn * yn) / 0.08);
      q.y() += brow * std::exp(-((yn - 0.45) * (yn - 0.45)) / 0.02) * std::exp(-xn * xn / 0.3);
      for (const auto& b : bumps) {
        Eigen::Vector3d p2 = p;
        p2.z() = 0;
        q.z() += b.second * bump(p2, b.first, 2.0);
      }
      m.vertices.row(v) = q.transpose();
    }
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string outDir = argc > 1 ? argv[1] : "out";
  // Default data: tests/data of the source tree this file belongs to.
  std::string src = __FILE__;
  for (int up = 0; up < 3 && src.find('/') != std::string::npos; ++up) src = src.substr(0, src.rfind('/'));
  const std::string dataDir = argc > 2 ? argv[2] : (exists("tests/data") ? std::string("tests/data") : src + "/tests/data");
  std::filesystem::create_directories(outDir);
  try {
    // 1. Real scans.
    std::vector<Mesh> heads;
    for (const char* name : {"josie", "paul", "rikk"}) {
      const std::string p = dataDir + "/cyberware/" + name + ".obj";
      if (exists(p)) heads.push_back(morphage::readMesh<double>(p));
    }
    if (heads.size() == 3) {
      const auto mm = morphage::MorphableModel<double>::build(heads);
      std::cout << "cyberware: " << mm.numVertices() << " vertices, " << mm.shape().numComponents()
                << " shape components, stddev (m):";
      for (Eigen::Index i = 0; i < mm.shape().numComponents(); ++i) std::cout << " " << mm.shape().stddev()(i);
      std::cout << "\n";
      // The heads look along +z? Use the mean's principal direction of depth: view from +z.
      const auto img = modeGrid(mm, 2, Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0, 1, 0), 256);
      morphage::writePNG(outDir + "/pca_cyberware.png", img.view());
      std::cout << "wrote " << outDir << "/pca_cyberware.png\n";
    } else {
      std::cout << "cyberware heads not found under " << dataDir << "/cyberware (skipped)\n";
    }
    // 2. Synthetic population on the canonical face mesh.
    const std::string canon = dataDir + "/canonical_face.obj";
    if (exists(canon)) {
      Mesh base = morphage::readMesh<double>(canon);
      base.colors.resize(0, 3);
      const auto pop = syntheticPopulation(base, 200, 2024);
      morphage::PCABuildOptions opt;
      opt.varianceFraction = 0.999;
      const auto mm = morphage::MorphableModel<double>::build(pop, opt);
      const Eigen::VectorXd ev = mm.shape().explainedVariance();
      std::cout << "synthetic: " << mm.numVertices() << " vertices, " << mm.shape().numComponents()
                << " components; explained variance of the first three:";
      for (int i = 0; i < 3 && i < ev.size(); ++i) std::cout << " " << ev(i);
      std::cout << "\n";
      const auto img = modeGrid(mm, 3, Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0, 1, 0), 256);
      morphage::writePNG(outDir + "/pca_synthetic.png", img.view());
      std::cout << "wrote " << outDir << "/pca_synthetic.png\n";
    } else {
      std::cout << "canonical face mesh not found at " << canon << " (skipped)\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "example_010_pca_model: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
