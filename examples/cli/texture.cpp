// `morphage texture`: extracts a texture from calibrated photos (thesis 2.5): ray-cast
// visibility, backward projection, blend weights from the view angle and the distance to the
// visibility border, normalised blending, push-pull hole filling, per-vertex colours.
#include <morphage/capture/geometry_map.hpp>
#include <morphage/capture/io/cameras_json.hpp>
#include <morphage/capture/texture_extraction.hpp>
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/ply.hpp>
#include <morphage/io/png_encoder.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "common.hpp"
#include "progress_bar.hpp"

namespace morphage_cli {
namespace {

struct TexArgs {
  std::string mesh, cameras, out, weightsDir, vertexColors;
  std::vector<std::string> images;
  int size = 0;
  bool noFill = false, bicubic = false;
  double borderSigma = 6.0;
};

void texRun(const TexArgs& a) {
  if (a.size < 1 || a.size > 16384) throw CLI::ValidationError("--size", "must be in 1..16384, got " + std::to_string(a.size));
  morphage::OutputSet::checkWritable(a.out);
  if (lowerExtension(a.out) != ".png") throw CLI::ValidationError("--out", "the texture is written as PNG (.png), got " + a.out);
  if (!a.vertexColors.empty()) {
    morphage::OutputSet::checkWritable(a.vertexColors);
    if (lowerExtension(a.vertexColors) != ".ply") throw CLI::ValidationError("--vertex-colors", "per-vertex colours are written as PLY (.ply)");
  }
  if (!a.weightsDir.empty()) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::exists(a.weightsDir, ec) && !fs::is_directory(a.weightsDir, ec)) throw morphage::IOError(a.weightsDir, "exists and is not a directory");
  }
  const std::vector<morphage::CameraModel> cams = morphage::readCamerasJson(a.cameras);
  if (cams.size() != a.images.size())
    throw morphage::InvalidArgument(a.cameras + ": " + std::to_string(cams.size()) + " cameras, but --images gives " +
                                    std::to_string(a.images.size()) + " photos (one per camera, in the file's order)");
  morphage::TriangleMesh<double> mesh = morphage::readMesh<double>(a.mesh);
  if (!mesh.hasUVs()) throw morphage::InvalidArgument(a.mesh + ": the mesh has no texture coordinates (give it UVs, e.g. `morphage uv`)");
  const std::size_t N = std::size_t(a.size);
  requireMemory(double(N) * N * 60.0 + 0.0, "texture " + std::to_string(N) + "x" + std::to_string(N));
  std::vector<morphage::Image<std::uint16_t>> photos;
  bool sixteen = false;
  for (std::size_t k = 0; k < a.images.size(); ++k) {
    const morphage::ImageInfo info = morphage::readImageInfo(a.images[k]);
    if (int(info.width) != cams[k].width() || int(info.height) != cams[k].height())
      throw morphage::InvalidArgument(a.images[k] + ": the photo is " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                                      ", camera '" + cams[k].name() + "' of " + a.cameras + " is " + std::to_string(cams[k].width()) + "x" +
                                      std::to_string(cams[k].height()));
    sixteen = sixteen || info.bitDepth == 16;
    morphage::Image<std::uint16_t> p = morphage::readImage16(a.images[k]);
    if (p.channels() == 2 || p.channels() == 4) {  // drop alpha
      morphage::Image<std::uint16_t> q(p.width(), p.height(), p.channels() - 1);
      for (std::size_t y = 0; y < p.height(); ++y)
        for (std::size_t x = 0; x < p.width(); ++x)
          for (std::size_t c = 0; c < q.channels(); ++c) q(x, y, c) = p(x, y, c);
      p = std::move(q);
    }
    if (k > 0 && p.channels() != photos[0].channels())
      throw morphage::InvalidArgument(a.images[k] + ": " + std::to_string(p.channels()) + " channel(s), " + a.images[0] + " has " +
                                      std::to_string(photos[0].channels()));
    photos.push_back(std::move(p));
  }
  morphage::TextureExtractionOptions o;
  o.fillHoles = !a.noFill;
  o.sampling = a.bicubic ? morphage::TextureSampling::Bicubic : morphage::TextureSampling::Bilinear;
  o.borderSigma = a.borderSigma;
  morphage::TextureExtractionResult r;
  {
    ProgressBar bar("texture");
    morphage::GeometryMapOptions go;
    go.progress = bar.callback();
    const morphage::GeometryMap<float> gm = morphage::computeGeometryMap<float>(mesh, a.size, a.size, go);
    if (gm.coveredTexels == 0) throw morphage::InvalidArgument(a.mesh + ": no triangle covers a texel of the " + std::to_string(N) + "x" + std::to_string(N) + " map (UVs outside [0, 1]?)");
    std::vector<const morphage::Image<std::uint16_t>*> ph;
    for (const auto& p : photos) ph.push_back(&p);
    try {
      r = morphage::extractTexture(gm, mesh.vertices, mesh.faces, cams, ph, o, bar.callback());
    } catch (const morphage::InvalidArgument& e) {
      throw morphage::InvalidArgument(a.cameras + ": " + e.what());
    }
  }
  const std::size_t C = r.texture.channels();
  morphage::OutputSet files;
  auto quantise = [&](auto tag) {
    using T = decltype(tag);
    const double full = double(std::numeric_limits<T>::max());
    morphage::Image<T> img(N, N, C);
    for (std::size_t i = 0; i < img.size(); ++i) img.pixels()[i] = T(std::lround(std::min(1.0, std::max(0.0, double(r.texture.pixels()[i]))) * full));
    return img;
  };
  if (sixteen) files.addBytes(a.out, morphage::encodePNG(morphage::ImageView<const std::uint16_t>(quantise(std::uint16_t()).view())));
  else files.addBytes(a.out, morphage::encodePNG(morphage::ImageView<const std::uint8_t>(quantise(std::uint8_t()).view())));
  if (!a.weightsDir.empty())
    for (std::size_t k = 0; k < cams.size(); ++k) {
      morphage::Image<std::uint8_t> w(N, N, 1);
      for (std::size_t i = 0; i < w.size(); ++i) w.pixels()[i] = std::uint8_t(std::lround(std::min(1.f, r.weights[k].pixels()[i]) * 255.f));
      files.addBytes(a.weightsDir + "/weight_" + std::to_string(k) + "_" + cams[k].name() + ".png",
                     morphage::encodePNG(morphage::ImageView<const std::uint8_t>(w.view())));
    }
  if (!a.vertexColors.empty()) {
    const auto vc = morphage::vertexColorsFromTexture(mesh, r.texture);
    morphage::TriangleMesh<double> out = mesh;
    out.colors.resize(vc.rows(), 3);
    for (Eigen::Index i = 0; i < vc.rows(); ++i)
      for (Eigen::Index c = 0; c < 3; ++c) out.colors(i, c) = vc(i, C >= 3 ? c : 0);
    files.addBytes(a.vertexColors, morphage::encodePLY(out));
  }
  files.commit();
  std::string per;
  for (std::size_t k = 0; k < cams.size(); ++k) per += (k ? ", " : "") + cams[k].name() + " " + std::to_string(r.visibleTexels[k]);
  std::fprintf(stderr, "texture: %zux%zu, %zu covered texels, %zu seen (%s), %zu filled by push-pull\n", N, N, r.coveredTexels, r.seenTexels,
               per.c_str(), r.filledTexels);
}

void texSetup(CLI::App& app) {
  auto* c = app.add_subcommand("texture", "Extract a texture from calibrated photos onto a mesh's UV layout (thesis 2.5)");
  auto a = std::make_shared<TexArgs>();
  c->add_option("--mesh", a->mesh, "mesh with texture coordinates (.obj, .ply)")->required();
  c->add_option("--cameras", a->cameras, "cameras JSON {\"cameras\":[...]} (docs/capture.md)")->required();
  c->add_option("--images", a->images, "one photo per camera, in the order of the cameras file (8/16-bit PNG, JPEG)")->required()->expected(1, -1);
  c->add_option("--size", a->size, "texture size N (N x N texels)")->required();
  c->add_option("--out", a->out, "texture PNG (16-bit when any photo is 16-bit; row 0 at v = 1)")->required();
  c->add_option("--weights-dir", a->weightsDir, "also write each camera's normalised blend weight as weight_<k>_<name>.png");
  c->add_flag("--no-fill", a->noFill, "leave texels no camera sees black (no push-pull)");
  c->add_flag("--bicubic", a->bicubic, "sample the photos bicubically (Catmull-Rom) instead of bilinearly");
  c->add_option("--border-sigma", a->borderSigma, "Gaussian sigma (texels) of the weight falloff at visibility borders")->capture_default_str();
  c->add_option("--vertex-colors", a->vertexColors, "also write the mesh with per-vertex colours sampled from the texture (.ply)");
  c->callback([a] { texRun(*a); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(texSetup);

}  // namespace morphage_cli
