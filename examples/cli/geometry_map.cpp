// `morphage geometry-map`: a mesh with texture coordinates rasterised into its UV domain (thesis
// 2.5, Figure 2.13b): per-texel position, interpolated vertex normal, triangle id and coverage
// mask, optionally the finite-difference normal map of eq. 5.16. Texture-space maps store row 0
// at v = 1; NPY arrays are H x W x C (C order), uncovered texels hold 0 (never NaN).
#include <morphage/capture/geometry_map.hpp>
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/npy.hpp>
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

struct GeometryMapArgs {
  std::string mesh, size, outDir;
  bool fdNormals = false, previews = false;
};

std::string geometryMapSave(const morphage::Image<float>& img) {
  return morphage::encodeNpy(img.data(), {img.height(), img.width(), img.channels()});
}

morphage::Image<std::uint8_t> geometryMapNormalPreview(const morphage::Image<float>& n,
                                                       const morphage::Image<std::uint8_t>& mask) {
  morphage::Image<std::uint8_t> img(n.width(), n.height(), 3, 0);
  for (std::size_t y = 0; y < n.height(); ++y)
    for (std::size_t x = 0; x < n.width(); ++x)
      if (mask(x, y))
        for (std::size_t c = 0; c < 3; ++c)
          img(x, y, c) = std::uint8_t(std::lround(127.5 * (std::max(-1.0f, std::min(1.0f, n(x, y, c))) + 1.0)));
  return img;
}

void runGeometryMap(const GeometryMapArgs& a) {
  int W = 0, H = 0;
  if (a.size.find('x') != std::string::npos) {
    const auto s = parseSize(a.size, 2, "--size");
    W = s[0];
    H = s[1];
  } else {
    const auto s = parseSize(a.size + "x" + a.size, 2, "--size");
    W = s[0];
    H = s[1];
  }
  if (W > 16384 || H > 16384)
    throw morphage_cli::OptionError("--size: at most 16384 texels a side, got " + std::to_string(W) + "x" + std::to_string(H));
  requireMemory(double(W) * double(H) * (a.fdNormals ? 64.0 : 44.0), "geometry-map " + a.size);
  if (morphage_cli::isDirectory(a.outDir) == false) {
    const std::string parent = std::filesystem::path(a.outDir).lexically_normal().parent_path().string();
    if (!parent.empty() && !morphage_cli::isDirectory(parent))
      throw morphage::IOError(a.outDir, "the folder " + parent + " does not exist");
  }
  const auto mesh = morphage::readMesh<double>(a.mesh);
  if (!mesh.hasUVs())
    throw morphage::InvalidArgument(a.mesh + ": the mesh has no texture coordinates (vt); give it UVs first, e.g. "
                                    "with `morphage uv`");
  ProgressBar bar("geometry-map");
  morphage::GeometryMapOptions opt;
  opt.progress = bar.callback();
  const auto g = morphage::computeGeometryMap<float>(mesh, W, H, opt);
  morphage::MaskedMap<float> fd;
  if (a.fdNormals) fd = morphage::normalMapFromGeometry(g.positions, g.mask);
  bar.finish();
  if (g.coveredTexels == 0)
    throw morphage::InvalidArgument(a.mesh + ": no texel centre is covered by a triangle at " + std::to_string(W) + "x" +
                                    std::to_string(H) + " (are the UVs inside [0, 1]^2?)");
  {
    const std::string& dir = a.outDir;
    morphage::OutputSet files;
    files.addBytes(dir + "/positions.npy", geometryMapSave(g.positions));
    files.addBytes(dir + "/normals.npy", geometryMapSave(g.normals));
    files.addBytes(dir + "/triangle_ids.npy",
                   morphage::encodeNpy(g.triangleIds.data(), {g.triangleIds.height(), g.triangleIds.width()}));
    files.addBytes(dir + "/mask.png", morphage::encodePNG(g.mask.view()));
    if (a.fdNormals) {
      files.addBytes(dir + "/normals_fd.npy", geometryMapSave(fd.values));
      files.addBytes(dir + "/mask_fd.png", morphage::encodePNG(fd.mask.view()));
    }
    if (a.previews) {
      files.addBytes(dir + "/normals.png", morphage::encodePNG(geometryMapNormalPreview(g.normals, g.mask).view()));
      if (a.fdNormals)
        files.addBytes(dir + "/normals_fd.png", morphage::encodePNG(geometryMapNormalPreview(fd.values, fd.mask).view()));
    }
    files.commit();
  }
  std::fprintf(stderr, "geometry-map: %s at %dx%d: %zu of %zu texels covered (%.1f%%)%s -> %s\n", a.mesh.c_str(), W, H,
               g.coveredTexels, std::size_t(W) * std::size_t(H), 100.0 * double(g.coveredTexels) / (double(W) * H),
               g.overlappingTexels ? (", " + std::to_string(g.overlappingTexels) + " covered twice (overlapping UVs)").c_str()
                                   : "",
               a.outDir.c_str());
}

void setup(CLI::App& app) {
  auto a = std::make_shared<GeometryMapArgs>();
  auto* gm = app.add_subcommand("geometry-map", "Rasterise a mesh into its UV domain: positions, normals, mask");
  gm->add_option("--mesh", a->mesh, "mesh with texture coordinates (.obj with vt, .ply with u v)")->required();
  gm->add_option("--size", a->size, "N (N x N texels) or WxH")->required();
  gm->add_option("--out-dir", a->outDir,
                 "output folder, written as a unit: positions.npy, normals.npy (H x W x 3 float32), "
                 "triangle_ids.npy (H x W int32, -1 uncovered), mask.png")
      ->required();
  gm->add_flag("--fd-normals", a->fdNormals, "also normals_fd.npy and mask_fd.png: the normal map by finite differences "
                                             "of the positions (eq. 5.16)");
  gm->add_flag("--previews", a->previews, "also normals.png (and normals_fd.png): normals as RGB = (n + 1) / 2");
  gm->callback([a] { runGeometryMap(*a); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
