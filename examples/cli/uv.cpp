// `morphage uv`: texture parameterization of a disk-like mesh by least-squares conformal maps
// (thesis 2.4), falling back to the one-to-one mean-value embedding where LSCM folds, written as an OBJ with per-vertex UVs in [0, 1]^2, optionally with a picture of
// the layout coloured by conformal distortion (row 0 of the picture at v = 1).
#include <morphage/core/atomic_file.hpp>
#include <morphage/core/colour_map.hpp>
#include <morphage/geometry/parameterization.hpp>
#include <morphage/geometry/triangle_rasterizer.hpp>
#include <morphage/image/image.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/obj.hpp>
#include <morphage/io/png_encoder.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "common.hpp"
#include "progress_bar.hpp"

namespace morphage_cli {
namespace {

struct UVArgs {
  std::string mesh, out, picture;
  int pictureSize = 1024;
  std::vector<int> pin;
  std::string method = "auto";
};

// Layout picture: white background, triangles coloured by viridis over conformal distortion
// 1 (dark) to 2 and above (yellow), flipped triangles red, edges darkened.
morphage::Image<std::uint8_t> uvLayoutPicture(const morphage::TriangleMatrix& F,
                                             const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>& UV,
                                             const morphage::UVDistortion& d, int size) {
  morphage::Image<std::uint8_t> img(static_cast<std::size_t>(size), static_cast<std::size_t>(size), 3, 255);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    Eigen::Vector2d p[3];
    for (int k = 0; k < 3; ++k) p[k] = morphage::uvToRaster(UV(F(f, k), 0), UV(F(f, k), 1), size, size);
    Eigen::Vector3d c;
    if (d.orientation(f) <= 0) {
      c = Eigen::Vector3d(1, 0, 0);
    } else {
      const double t = std::min(1.0, std::max(0.0, d.conformal(f) - 1.0));
      c = morphage::viridis(t);
    }
    morphage::rasterizeTriangle(p[0], p[1], p[2], size, size, [&](int x, int y, double b0, double b1, double b2) {
      // Darken within about a pixel of an edge (barycentric distance times the edge height).
      const double edge = std::min({b0, b1, b2});
      const double shade = edge * 60.0 < 1.0 ? 0.6 : 1.0;
      for (int k = 0; k < 3; ++k)
        img(std::size_t(x), std::size_t(y), std::size_t(k)) = std::uint8_t(std::lround(255.0 * c(k) * shade));
    });
  }
  return img;
}

void runUV(const UVArgs& a) {
  if (morphage_cli::lowerExtension(a.out) != ".obj")
    throw morphage_cli::OptionError("uv: --out must be an .obj file (it keeps the per-vertex UVs), got " + a.out);
  morphage::OutputSet::checkWritable(a.out);
  if (!a.picture.empty()) {
    morphage::OutputSet::checkWritable(a.picture);
    if (morphage_cli::lowerExtension(a.picture) != ".png")
      throw morphage_cli::OptionError("uv: --picture must be a .png file, got " + a.picture);
  }
  if (a.pictureSize < 16 || a.pictureSize > 8192)
    throw morphage_cli::OptionError("uv: --picture-size must be in 16..8192, got " + std::to_string(a.pictureSize));
  if (!a.picture.empty())  // the RGB picture, its coverage and distortion buffers and the PNG
    requireMemory(double(a.pictureSize) * double(a.pictureSize) * 24.0, "uv --picture-size " + std::to_string(a.pictureSize));
  if (a.method != "auto" && a.method != "lscm" && a.method != "mean-value")
    throw morphage_cli::OptionError("uv: --method must be auto, lscm or mean-value, got '" + a.method + "'");
  if (!a.pin.empty() && a.pin.size() != 2)
    throw morphage_cli::OptionError("uv: --pin takes two vertex indices, got " + std::to_string(a.pin.size()));
  morphage::TriangleMesh<double> mesh = morphage::readMesh<double>(a.mesh);
  morphage::LSCMOptions opt;
  if (a.pin.size() == 2) opt.pinned = {{a.pin[0], a.pin[1]}};
  ProgressBar bar("uv");
  opt.progress = bar.callback();
  opt.bijectiveFallback = a.method == "auto";
  morphage::LSCMResult res;
  try {
    res = a.method == "mean-value" ? morphage::meanValueParameterization(mesh, opt)
                                   : morphage::lscmParameterization(mesh, opt);
  } catch (const morphage::InvalidArgument& e) {
    throw morphage::InvalidArgument(a.mesh + ": " + e.what());
  }
  bar.finish();
  mesh.uvs = res.uv;
  mesh.uvFaces.resize(0, 3);
  morphage::OutputSet files;
  files.addBytes(a.out, morphage::encodeOBJ(mesh));
  if (!a.picture.empty()) {
    const auto img = uvLayoutPicture(mesh.faces, res.uv, res.distortion, a.pictureSize);
    files.addBytes(a.picture, morphage::encodePNG(img.view()));
  }
  files.commit();
  std::fprintf(stderr,
               "uv: %zu vertices, %zu triangles, %zu boundary loop(s), %s -> %s\n"
               "uv: conformal distortion mean %.4f (area weighted), max %.3g; area distortion mean %.4f; "
               "%zu flipped, %zu overlapping%s\n",
               mesh.numVertices(), mesh.numFaces(), res.boundaryLoops,
               res.method == morphage::UVMethod::LSCM ? "least-squares conformal map" : "mean-value embedding",
               a.out.c_str(), res.distortion.meanConformal,
               res.distortion.maxConformal, res.distortion.meanAreaDistortion, res.distortion.flipped, res.overlapping,
               res.repairRounds > 0 ? (" (" + std::to_string(res.repairRounds) + " flip-repair rounds)").c_str() : "");
  if (a.method == "auto" && res.method == morphage::UVMethod::MeanValue)
    std::fprintf(stderr,
                 "uv: warning: LSCM folded (%zu flipped, %zu overlapping triangles: the surface folds back sharply "
                 "somewhere), so the layout is the mean-value embedding: one-to-one, but less conformal\n",
                 res.lscmFlipped, res.lscmOverlapping);
  if (res.distortion.flipped > 0 || res.overlapping > 0)
    std::fprintf(stderr,
                 "uv: warning: the layout is not one-to-one (%zu flipped, %zu overlapping triangles): the surface "
                 "folds back sharply somewhere (see the red triangles of --picture); smooth or cut the mesh there\n",
                 res.distortion.flipped, res.overlapping);
  if (res.unreferencedVertices > 0)
    std::fprintf(stderr, "uv: warning: %zu vertices are not used by any triangle (UV 0, 0)\n", res.unreferencedVertices);
}

void setup(CLI::App& app) {
  auto a = std::make_shared<UVArgs>();
  auto* uv = app.add_subcommand("uv", "Texture parameterization (least-squares conformal map) of a disk-like mesh");
  uv->add_option("--mesh", a->mesh, "disk-like mesh (.obj, .ply, .off): one component, manifold, holes allowed")
      ->required();
  uv->add_option("--out", a->out, "the mesh with per-vertex UVs in [0, 1]^2 (.obj)")->required();
  uv->add_option("--picture", a->picture, "PNG of the layout coloured by conformal distortion (1 dark .. 2+ yellow, "
                                          "flipped red)");
  uv->add_option("--picture-size", a->pictureSize, "picture width and height in pixels")->capture_default_str();
  uv->add_option("--pin", a->pin, "two vertex indices to pin (default: the two boundary vertices farthest apart)")
      ->expected(2);
  uv->add_option("--method", a->method,
                 "auto (LSCM; the mean-value embedding where LSCM folds), lscm (keep LSCM even if it folds) or "
                 "mean-value (Floater's embedding, boundary on a circle: always one-to-one)")
      ->capture_default_str();
  uv->callback([a] { runUV(*a); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
