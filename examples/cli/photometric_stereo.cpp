// `morphage photometric-stereo`: per-channel normal maps and albedo from texture-space radiance
// maps under three or more lights (thesis 2.7), optionally refined into one geometry per channel
// (Algorithm 2). Two entry points:
//   texture space: --images L0.png L1.png L2.png [L3.png ...] --lights L.json --positions P.npy
//   whole chain:   --mesh M.obj --cameras C.json --lights L.json --photos-dir D --size N
#include <morphage/capture/geometry_map.hpp>
#include <morphage/capture/io/cameras_json.hpp>
#include <morphage/capture/io/lights_json.hpp>
#include <morphage/capture/texture_extraction.hpp>
#include <morphage/geometry/bvh.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/capture/photometric_stereo.hpp>
#include <morphage/capture/surface_refinement.hpp>
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/npy.hpp>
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

struct PsOptions {
  double shadowThreshold = 0.02, lowpassSigma = 16.0, borderSigma = 4.0;
  int refine = 0;
};

struct PsArgs {
  std::vector<std::string> images;
  std::string lights, positions, vertexNormals, mask, outDir;
  std::string mesh, cameras, photosDir;
  int size = 0;
  int camerasPerLight = 1;
  int refine = 0;
  double shadowThreshold = 0.02;
  double lowpassSigma = 16.0;
  double borderSigma = 4.0;
};

/// A radiance map read as floats in [0, 1] (8/16-bit PNG, JPEG) or as they are (.npy H x W or
/// H x W x C); alpha is dropped. `sixteen` tells whether the file was a 16-bit PNG.
morphage::Image<float> psReadMap(const std::string& path, bool& sixteen) {
  if (lowerExtension(path) == ".npy") {
    const morphage::NpyArray a = morphage::readNpy(path);
    if (a.shape.size() != 2 && a.shape.size() != 3)
      throw morphage::InvalidArgument(path + ": expected an H x W or H x W x C array, got shape " + a.shapeString());
    const std::size_t H = a.shape[0], W = a.shape[1], C = a.shape.size() == 3 ? a.shape[2] : 1;
    if (C < 1 || C > 4) throw morphage::InvalidArgument(path + ": expected 1 to 4 channels, got " + std::to_string(C));
    const std::vector<float> v = a.toVector<float>();
    morphage::Image<float> img(W, H, C);
    std::copy(v.begin(), v.end(), img.pixels().begin());
    return img;
  }
  const morphage::ImageInfo info = morphage::readImageInfo(path);
  sixteen = info.bitDepth == 16;
  morphage::Image<std::uint16_t> raw = morphage::readImage16(path);
  std::size_t C = raw.channels();
  if (C == 2 || C == 4) --C;  // drop alpha
  morphage::Image<float> img(raw.width(), raw.height(), C);
  for (std::size_t y = 0; y < raw.height(); ++y)
    for (std::size_t x = 0; x < raw.width(); ++x)
      for (std::size_t c = 0; c < C; ++c) img(x, y, c) = float(raw(x, y, c)) / 65535.f;
  return img;
}

/// An H x W x 3 .npy (float or double) as an image; `what` names it in messages.
morphage::Image<double> psReadMap3(const std::string& path, const char* what) {
  const morphage::NpyArray a = morphage::readNpy(path);
  if (a.shape.size() != 3 || a.shape[2] != 3)
    throw morphage::InvalidArgument(path + ": " + what + " must be an H x W x 3 array, got shape " + a.shapeString());
  const std::vector<double> v = a.toVector<double>();
  morphage::Image<double> img(a.shape[1], a.shape[0], 3);
  std::copy(v.begin(), v.end(), img.pixels().begin());
  return img;
}

std::string psNpyBytes(const morphage::Image<float>& img, const std::vector<std::size_t>& shape) {
  return morphage::encodeNpy(img.data(), shape);
}

/// Normal preview: (n + 1) / 2 as RGB of channel `ch` (0 where undefined).
morphage::Image<std::uint8_t> psNormalPreview(const morphage::Image<float>& n, std::size_t ch) {
  morphage::Image<std::uint8_t> out(n.width(), n.height(), 3, 0);
  for (std::size_t y = 0; y < n.height(); ++y)
    for (std::size_t x = 0; x < n.width(); ++x) {
      const float a = n(x, y, 3 * ch), b = n(x, y, 3 * ch + 1), c = n(x, y, 3 * ch + 2);
      if (a == 0 && b == 0 && c == 0) continue;
      const float v[3] = {a, b, c};
      for (std::size_t q = 0; q < 3; ++q)
        out(x, y, q) = std::uint8_t(std::lround(std::min(1.f, std::max(0.f, 0.5f * (v[q] + 1.f))) * 255.f));
    }
  return out;
}

template <class T>
morphage::Image<T> psValuePreview(const morphage::Image<float>& a, double lo, double hi) {
  const double full = double(std::numeric_limits<T>::max());
  morphage::Image<T> out(a.width(), a.height(), a.channels() == 2 ? 1 : a.channels(), 0);
  for (std::size_t y = 0; y < a.height(); ++y)
    for (std::size_t x = 0; x < a.width(); ++x)
      for (std::size_t c = 0; c < out.channels(); ++c) {
        const double v = (double(a(x, y, c)) - lo) / (hi - lo);
        out(x, y, c) = T(std::lround(std::min(1.0, std::max(0.0, v)) * full));
      }
  return out;
}

void psCheckOutDir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw morphage::IOError(dir, "exists and is not a directory");
  const fs::path parent = fs::path(dir).lexically_normal().has_parent_path() ? fs::path(dir).lexically_normal().parent_path() : fs::path(".");
  if (!fs::exists(dir, ec) && !fs::is_directory(parent, ec))
    throw morphage::IOError(dir, "the folder " + parent.string() + " does not exist");
}

/// Runs photometric stereo (and, if asked, the refinement) on texture-space inputs and writes
/// every output into `outDir` as one unit. Shared by both entry points.
void runPhotometricStereoTextureSpace(const std::vector<morphage::Image<float>>& maps, const std::vector<std::string>& mapNames,
                                      bool sixteen, const std::vector<morphage::PhotometricLight>& lights, const std::string& lightsName,
                                      std::size_t camerasPerLight, const morphage::Image<double>& P, const std::string& positionsName,
                                      const morphage::Image<std::uint8_t>& mask, const morphage::Image<double>* vertexNormals,
                                      const std::vector<morphage::Image<std::uint8_t>>* visibility,
                                      const std::vector<morphage::Image<std::uint8_t>>* shadows, const PsOptions& o,
                                      const std::string& outDir) {
  const std::size_t W = P.width(), H = P.height();
  const std::size_t C = maps.front().channels();
  morphage::PhotometricStereoOptions po;
  po.shadowThreshold = o.shadowThreshold;
  po.lowpassSigma = o.lowpassSigma;
  po.borderSigma = o.borderSigma;
  morphage::PhotometricStereo<morphage::Image<float>> ps(po);
  ps.setGeometryMap(morphage::ImageView<const double>(P.view()), morphage::ImageView<const std::uint8_t>(mask.view()));
  if (vertexNormals) ps.setVertexNormals(morphage::ImageView<const double>(vertexNormals->view()));
  for (std::size_t j = 0; j < lights.size(); ++j) {
    ps.addLight(lights[j]);
    for (std::size_t k = 0; k < camerasPerLight; ++k) ps.addRadianceMap(j, k, maps[j * camerasPerLight + k]);
    if (shadows) ps.setShadowMap(j, morphage::ImageView<const std::uint8_t>((*shadows)[j].view()));
  }
  if (visibility)
    for (std::size_t k = 0; k < visibility->size(); ++k) ps.setCameraVisibility(k, morphage::ImageView<const std::uint8_t>((*visibility)[k].view()));
  for (std::size_t j : ps.lightsBehindEveryTexel()) {
    const auto& L = lights[j];
    const Eigen::Vector3d v = L.directional ? L.direction : L.position;
    throw morphage::InvalidArgument(lightsName + ": light " + std::to_string(j) + " (" + (L.directional ? "direction " : "position ") +
                                    std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) +
                                    ") is behind every texel of " + positionsName + " (its images: " +
                                    mapNames[j * camerasPerLight] + (camerasPerLight > 1 ? ", ..." : "") + ")");
  }
  morphage::PhotometricStereoResult r;
  morphage::SurfaceRefinementResult ref;
  {
    ProgressBar bar("photometric-stereo");
    r = ps.compute(bar.callback());
    if (r.normalTexels == 0 && r.vertexNormalTexels == 0)
      throw morphage::NumericalError("photometric-stereo: no texel has a normal: the lights reach no texel from three independent "
                                     "directions (are they coplanar with the surface, or on it?) and no --vertex-normals were given; "
                                     "nothing written");
    if (o.refine > 0) {
      morphage::Image<double> axes;
      if (vertexNormals) {
        axes = *vertexNormals;
      } else {
        morphage::MaskedMap<double> fd = morphage::normalMapFromGeometry(P, mask);
        axes = std::move(fd.values);
        for (std::size_t t = 0; t < W * H; ++t)
          if (!fd.mask.pixels()[t]) axes.pixels()[3 * t + 2] = 1.0;  // any axis where undefined: the texel is outside or isolated
      }
      morphage::Image<std::uint8_t> refMask(W, H, 1, 0);
      for (std::size_t t = 0; t < W * H; ++t) refMask.pixels()[t] = mask.pixels()[t] ? 1 : 0;
      morphage::SurfaceRefinementOptions so;
      so.iterations = o.refine;
      ref = morphage::refineSurface(morphage::ImageView<const double>(P.view()), morphage::ImageView<const double>(axes.view()),
                                    morphage::ImageView<const float>(r.normals.view()), morphage::ImageView<const std::uint8_t>(refMask.view()),
                                    so, bar.callback());
    }
  }
  // outputs, as one unit
  morphage::OutputSet files;
  const std::string d = outDir + "/";
  files.addBytes(d + "normals.npy", psNpyBytes(r.normals, {H, W, C, 3}));
  files.addBytes(d + "albedo.npy", psNpyBytes(r.albedo, {H, W, C}));
  files.addBytes(d + "lights_used.png", morphage::encodePNG(morphage::ImageView<const std::uint8_t>(r.lightsUsed.view())));
  files.addBytes(d + "normals.png", morphage::encodePNG(morphage::ImageView<const std::uint8_t>(psNormalPreview(r.normals, C > 1 ? 1 : 0).view())));
  if (sixteen)
    files.addBytes(d + "albedo.png", morphage::encodePNG(morphage::ImageView<const std::uint16_t>(psValuePreview<std::uint16_t>(r.albedo, 0, 1).view())));
  else
    files.addBytes(d + "albedo.png", morphage::encodePNG(morphage::ImageView<const std::uint8_t>(psValuePreview<std::uint8_t>(r.albedo, 0, 1).view())));
  if (o.refine > 0) {
    files.addBytes(d + "positions_refined.npy", psNpyBytes(ref.positions, {H, W, C, 3}));
    files.addBytes(d + "displacement.npy", psNpyBytes(ref.displacement, {H, W, C}));
    files.addBytes(d + "normals_refined.png", morphage::encodePNG(morphage::ImageView<const std::uint8_t>(psNormalPreview(ref.normals, C > 1 ? 1 : 0).view())));
    float lo = 0, hi = 0;
    for (float v : ref.displacement.pixels()) lo = std::min(lo, v), hi = std::max(hi, v);
    const float m = std::max(std::abs(lo), std::abs(hi));
    files.addBytes(d + "displacement.png", morphage::encodePNG(morphage::ImageView<const std::uint8_t>(
                                               psValuePreview<std::uint8_t>(ref.displacement, -double(m), m > 0 ? double(m) : 1.0).view())));
  }
  files.commit();
  std::size_t hist[5] = {0};
  for (auto v : r.lightsUsed.pixels()) ++hist[std::min<int>(v, 4)];
  std::fprintf(stderr, "photometric-stereo: %zux%zu, %zu channel(s), %zu lights x %zu camera(s): %zu texels with a photometric normal "
               "(%zu areas), %zu with the vertex normal, albedo grown into %zu; lights used 0/1/2/3/4+: %zu/%zu/%zu/%zu/%zu%s\n",
               W, H, C, lights.size(), camerasPerLight, r.normalTexels, r.areas, r.vertexNormalTexels, r.albedoGrownTexels, hist[0],
               hist[1], hist[2], hist[3], hist[4], o.refine > 0 ? (", refined " + std::to_string(o.refine) + " iterations").c_str() : "");
}

/// The whole chain: geometry map of the mesh, per camera and light the texture-space radiance
/// map (texture extraction without blending), shadow rays towards every light, then the
/// texture-space photometric stereo with the mesh's interpolated vertex normals.
void runPhotometricStereoFromPhotos(const std::string& meshPath, const std::string& camerasPath, const std::string& lightsPath,
                                    const std::string& photosDir, int size, const PsOptions& o, const std::string& outDir) {
  if (size < 1 || size > 16384) throw CLI::ValidationError("--size", "must be in 1..16384, got " + std::to_string(size));
  const std::vector<morphage::CameraModel> cams = morphage::readCamerasJson(camerasPath);
  const std::vector<morphage::PhotometricLight> lights = morphage::readLightsJson(lightsPath);
  if (lights.size() < 3) throw morphage::InvalidArgument(lightsPath + ": photometric stereo needs at least 3 lights, got " + std::to_string(lights.size()));
  morphage::TriangleMesh<double> mesh = morphage::readMesh<double>(meshPath);
  if (!mesh.hasUVs()) throw morphage::InvalidArgument(meshPath + ": the mesh has no texture coordinates (give it UVs, e.g. `morphage uv`)");
  const std::size_t N = std::size_t(size), K = cams.size(), J = lights.size();
  requireMemory(double(N) * N * (4.0 * 3 * K * J + 120.0), "photometric-stereo " + std::to_string(N) + "x" + std::to_string(N));
  // the photos: all present, sized as their camera, same channels
  std::vector<std::string> names;
  for (std::size_t j = 0; j < J; ++j)
    for (std::size_t k = 0; k < K; ++k) {
      const std::string p = photosDir + "/cam" + std::to_string(k) + "_light" + std::to_string(j) + ".png";
      if (!std::filesystem::exists(p))
        throw morphage::IOError(p, "missing: " + photosDir + " needs cam<c>_light<j>.png for the " + std::to_string(K) + " camera(s) of " +
                                       camerasPath + " and the " + std::to_string(J) + " lights of " + lightsPath);
      const morphage::ImageInfo info = morphage::readImageInfo(p);
      if (int(info.width) != cams[k].width() || int(info.height) != cams[k].height())
        throw morphage::InvalidArgument(p + ": the photo is " + std::to_string(info.width) + "x" + std::to_string(info.height) + ", camera '" +
                                        cams[k].name() + "' of " + camerasPath + " is " + std::to_string(cams[k].width()) + "x" +
                                        std::to_string(cams[k].height()));
      names.push_back(p);
    }
  std::vector<morphage::Image<float>> maps(J * K);
  std::vector<morphage::Image<std::uint8_t>> visibility(K), shadows(J);
  morphage::Image<double> P(N, N, 3), Nv(N, N, 3);
  morphage::Image<std::uint8_t> mask(N, N, 1, 0);
  bool sixteen = false;
  {
    ProgressBar bar("photometric-stereo: radiance maps");
    morphage::GeometryMapOptions go;
    const morphage::GeometryMap<float> gm = morphage::computeGeometryMap<float>(mesh, size, size, go);
    if (gm.coveredTexels == 0) throw morphage::InvalidArgument(meshPath + ": no triangle covers a texel (UVs outside [0, 1]?)");
    for (std::size_t t = 0; t < N * N; ++t) {
      mask.pixels()[t] = gm.mask.pixels()[t] ? 255 : 0;
      for (std::size_t q = 0; q < 3; ++q) {
        P.pixels()[3 * t + q] = double(gm.positions.pixels()[3 * t + q]);
        Nv.pixels()[3 * t + q] = gm.mask.pixels()[t] ? double(gm.normals.pixels()[3 * t + q]) : (q == 2 ? 1.0 : 0.0);
      }
    }
    const morphage::BVH<double> bvh(mesh.vertices, mesh.faces);
    morphage::TextureExtractionOptions to;
    to.fillHoles = false;
    std::size_t C = 0;
    for (std::size_t j = 0; j < J; ++j)
      for (std::size_t k = 0; k < K; ++k) {
        const std::string& p = names[j * K + k];
        sixteen = sixteen || morphage::readImageInfo(p).bitDepth == 16;
        morphage::Image<std::uint16_t> photo = morphage::readImage16(p);
        if (photo.channels() == 2 || photo.channels() == 4) {
          morphage::Image<std::uint16_t> q(photo.width(), photo.height(), photo.channels() - 1);
          for (std::size_t y = 0; y < photo.height(); ++y)
            for (std::size_t x = 0; x < photo.width(); ++x)
              for (std::size_t c = 0; c < q.channels(); ++c) q(x, y, c) = photo(x, y, c);
          photo = std::move(q);
        }
        if (C == 0) C = photo.channels();
        if (photo.channels() != C)
          throw morphage::InvalidArgument(p + ": " + std::to_string(photo.channels()) + " channel(s), " + names[0] + " has " + std::to_string(C));
        morphage::CameraTexture ct = morphage::cameraTexture(gm, mesh.vertices, mesh.faces, bvh, cams[k], photo, to, bar.callback());
        maps[j * K + k] = std::move(ct.color);
        if (j == 0) visibility[k] = std::move(ct.visible);
      }
    bool anySeen = false;
    for (const auto& v : visibility)
      for (auto b : v.pixels()) anySeen = anySeen || b;
    if (!anySeen) throw morphage::InvalidArgument(camerasPath + ": no camera sees any texel of " + meshPath);
    // shadow rays towards every light (cast shadows) and attached shadows
    const Eigen::AlignedBox<double, 3> box = bvh.bounds();
    const double eps = 1e-4 * (box.max() - box.min()).norm();
    for (std::size_t j = 0; j < J; ++j) {
      shadows[j] = morphage::Image<std::uint8_t>(N, N, 1, 0);
      const auto& L = lights[j];
      morphage::parallel_for<std::size_t>(0, N, [&](std::size_t y) {
        for (std::size_t x = 0; x < N; ++x) {
          if (!gm.mask(x, y)) continue;
          const Eigen::Vector3d p(P(x, y, 0), P(x, y, 1), P(x, y, 2)), n(Nv(x, y, 0), Nv(x, y, 1), Nv(x, y, 2));
          Eigen::Vector3d d = L.directional ? L.direction : Eigen::Vector3d(L.position - p);
          const double dist = L.directional ? std::numeric_limits<double>::infinity() : d.norm();
          d.normalize();
          if (!(d.dot(n) > 0)) continue;
          morphage::Ray<double> ray;
          ray.origin = p + eps * d, ray.direction = d, ray.tMax = dist - 2 * eps;
          shadows[j](x, y) = bvh.occluded(ray) ? 0 : 1;
        }
      });
    }
  }
  runPhotometricStereoTextureSpace(maps, names, sixteen, lights, lightsPath, K, P, meshPath + " (geometry map)", mask, &Nv, &visibility,
                                   &shadows, o, outDir);
}

void runTextureSpace(const PsArgs& a) {
  if (a.images.size() < 3) throw morphage_cli::OptionError("--images: need at least 3 radiance maps, got " + std::to_string(a.images.size()));
  if (a.camerasPerLight < 1) throw morphage_cli::OptionError("--cameras-per-light must be >= 1, got " + std::to_string(a.camerasPerLight));
  const std::size_t K = std::size_t(a.camerasPerLight);
  if (a.images.size() % K != 0)
    throw morphage_cli::OptionError("--images: " + std::to_string(a.images.size()) + " maps are not a multiple of --cameras-per-light " + std::to_string(K));
  const std::vector<morphage::PhotometricLight> lights = morphage::readLightsJson(a.lights);
  if (lights.size() * K != a.images.size())
    throw morphage::InvalidArgument(a.lights + ": " + std::to_string(lights.size()) + " lights x " + std::to_string(K) +
                                    " camera(s) per light need " + std::to_string(lights.size() * K) + " images, --images gives " +
                                    std::to_string(a.images.size()));
  if (lights.size() < 3) throw morphage::InvalidArgument(a.lights + ": photometric stereo needs at least 3 lights, got " + std::to_string(lights.size()));
  const morphage::Image<double> P = psReadMap3(a.positions, "the geometry map (positions)");
  const std::size_t W = P.width(), H = P.height();
  requireMemory(double(W) * H * (8.0 * 3 + 4.0 * 3 * 8 + 4.0 * a.images.size() * 3), "photometric-stereo " + std::to_string(W) + "x" + std::to_string(H));
  morphage::validateGeometryMap(P, a.positions);
  morphage::Image<std::uint8_t> mask(W, H, 1, 255);
  if (!a.mask.empty()) {
    const morphage::Image<std::uint8_t> m = morphage::readImage(a.mask);
    if (m.width() != W || m.height() != H)
      throw morphage::InvalidArgument(a.mask + ": the mask is " + std::to_string(m.width()) + "x" + std::to_string(m.height()) +
                                      ", the geometry map " + a.positions + " is " + std::to_string(W) + "x" + std::to_string(H));
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x) mask(x, y) = m(x, y, 0) ? 255 : 0;
  }
  std::unique_ptr<morphage::Image<double>> Nv;
  if (!a.vertexNormals.empty()) {
    Nv = std::make_unique<morphage::Image<double>>(psReadMap3(a.vertexNormals, "the vertex-normal map"));
    if (Nv->width() != W || Nv->height() != H)
      throw morphage::InvalidArgument(a.vertexNormals + ": the vertex-normal map is " + std::to_string(Nv->width()) + "x" +
                                      std::to_string(Nv->height()) + ", the geometry map " + a.positions + " is " +
                                      std::to_string(W) + "x" + std::to_string(H));
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x) {
        if (!mask(x, y)) continue;
        const double n0 = (*Nv)(x, y, 0), n1 = (*Nv)(x, y, 1), n2 = (*Nv)(x, y, 2);
        if (!std::isfinite(n0 + n1 + n2) || n0 * n0 + n1 * n1 + n2 * n2 == 0)
          throw morphage::InvalidArgument(a.vertexNormals + ": zero or non-finite normal at texel (x " + std::to_string(x) + ", y " +
                                          std::to_string(y) + ") inside the mask");
      }
  }
  std::vector<morphage::Image<float>> maps;
  bool sixteen = false;
  for (std::size_t i = 0; i < a.images.size(); ++i) {
    bool s16 = false;
    maps.push_back(psReadMap(a.images[i], s16));
    sixteen = sixteen || s16;
    const auto& m = maps.back();
    if (m.width() != W || m.height() != H)
      throw morphage::InvalidArgument(a.images[i] + ": the radiance map is " + std::to_string(m.width()) + "x" + std::to_string(m.height()) +
                                      ", the geometry map " + a.positions + " is " + std::to_string(W) + "x" + std::to_string(H));
    if (m.channels() != maps.front().channels())
      throw morphage::InvalidArgument(a.images[i] + ": " + std::to_string(m.channels()) + " channel(s), " + a.images[0] + " has " +
                                      std::to_string(maps.front().channels()));
    for (std::size_t t = 0; t < m.size(); ++t)
      if (!std::isfinite(m.pixels()[t]))
        throw morphage::InvalidArgument(a.images[i] + ": non-finite radiance at texel (x " + std::to_string((t / m.channels()) % W) +
                                        ", y " + std::to_string(t / m.channels() / W) + ")");
  }
  PsOptions o;
  o.shadowThreshold = a.shadowThreshold, o.lowpassSigma = a.lowpassSigma, o.borderSigma = a.borderSigma, o.refine = a.refine;
  runPhotometricStereoTextureSpace(maps, a.images, sixteen, lights, a.lights, K, P, a.positions, mask, Nv.get(), nullptr, nullptr, o, a.outDir);
}

void run(const PsArgs& a) {
  psCheckOutDir(a.outDir);
  if (a.refine < 0 || a.refine > 10000) throw morphage_cli::OptionError("--refine must be in 0..10000, got " + std::to_string(a.refine));
  if (!(a.shadowThreshold >= 0 && a.shadowThreshold < 1))
    throw morphage_cli::OptionError("--shadow-threshold must be in [0, 1), got " + std::to_string(a.shadowThreshold));
  if (!(a.lowpassSigma >= 0 && a.lowpassSigma < 1e6))
    throw morphage_cli::OptionError("--lowpass-sigma must be >= 0, got " + std::to_string(a.lowpassSigma));
  const bool textureSpace = !a.images.empty() || !a.positions.empty();
  const bool meshMode = !a.mesh.empty() || !a.cameras.empty() || !a.photosDir.empty();
  if (textureSpace == meshMode)
    throw CLI::ValidationError("photometric-stereo", "give either --images and --positions (texture space) or --mesh, --cameras, "
                                                     "--photos-dir and --size (whole chain)");
  if (textureSpace) {
    if (a.images.empty() || a.positions.empty()) throw CLI::ValidationError("photometric-stereo", "texture space needs --images and --positions");
    runTextureSpace(a);
    return;
  }
  if (a.mesh.empty() || a.cameras.empty() || a.photosDir.empty() || a.size <= 0)
    throw CLI::ValidationError("photometric-stereo", "the whole chain needs --mesh, --cameras, --photos-dir and --size");
  PsOptions o;
  o.shadowThreshold = a.shadowThreshold, o.lowpassSigma = a.lowpassSigma, o.borderSigma = a.borderSigma, o.refine = a.refine;
  runPhotometricStereoFromPhotos(a.mesh, a.cameras, a.lights, a.photosDir, a.size, o, a.outDir);
}

void setup(CLI::App& app) {
  auto* c = app.add_subcommand("photometric-stereo",
                               "Per-channel normal maps and albedo from radiance maps under >= 3 lights (thesis 2.7), optionally "
                               "refined into one geometry per channel (Algorithm 2)");
  auto a = std::make_shared<PsArgs>();
  c->add_option("--images", a->images, "texture-space radiance maps (PNG 8/16-bit, JPEG or .npy), grouped by light: "
                                       "K per light with --cameras-per-light K");
  c->add_option("--lights", a->lights, "lights JSON {\"lights\":[{\"position\":[x,y,z]} | {\"direction\":[x,y,z]}, \"intensity\": 1]}")->required();
  c->add_option("--positions", a->positions, "geometry map, H x W x 3 .npy (float32/64, finite everywhere)");
  c->add_option("--cameras-per-light", a->camerasPerLight, "radiance maps per light (cameras that saw each light)")->capture_default_str();
  c->add_option("--vertex-normals", a->vertexNormals, "interpolated vertex normals, H x W x 3 .npy: enables the low-pass correction");
  c->add_option("--mask", a->mask, "coverage mask PNG (nonzero = on the surface)");
  c->add_option("--refine", a->refine, "iterations of the geometry refinement (0 = none; the thesis uses 20-50)")->capture_default_str();
  c->add_option("--shadow-threshold", a->shadowThreshold,
                "a texel counts as unlit by a light where its radiance (mean over channels, fraction of full scale) is at or below this")
      ->capture_default_str();
  c->add_option("--lowpass-sigma", a->lowpassSigma, "Gaussian sigma (texels) of the low-pass correction")->capture_default_str();
  c->add_option("--border-sigma", a->borderSigma, "Gaussian sigma (texels) of the camera border weights (specularity reduction)")->capture_default_str();
  c->add_option("--mesh", a->mesh, "whole chain: the mesh (OBJ with texture coordinates)");
  c->add_option("--cameras", a->cameras, "whole chain: cameras JSON");
  c->add_option("--photos-dir", a->photosDir, "whole chain: folder with cam<c>_light<j>.png (c, j from 0, cameras in the order of --cameras)");
  c->add_option("--size", a->size, "whole chain: texture size N (N x N maps)");
  c->add_option("--out-dir", a->outDir, "output folder: normals.npy (H x W x C x 3), albedo.npy (H x W x C), lights_used.png, "
                                        "previews; with --refine positions_refined.npy and displacement.npy")->required();
  c->callback([a] { run(*a); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
