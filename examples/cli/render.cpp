// `morphage render`: the thesis renderer (5.7) on a mesh: texture, one or three object-space
// normal maps, Lambert / Blinn-Phong / Torrance-Sparrow, lights and soft shadows from a scene
// file (or a default portrait light), an equirectangular environment, supersampling; writes
// 8-bit sRGB PNG and optionally the linear float image (.npy H x W x 3 float32, or .hdr) and the
// depth, normal and albedo buffers (.npy).
// Cameras: the scene's look_at, an entry of the cameras JSON (OpenCV or Tsai, lens distortion
// applied by resampling an undistorted pinhole render), or framing the mesh from +z.
#include <morphage/capture/camera_model.hpp>
#include <morphage/capture/io/cameras_json.hpp>
#include <morphage/core/atomic_file.hpp>
#include <morphage/geometry/bvh.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/io/png_encoder.hpp>
#include <morphage/render/io/radiance_hdr.hpp>
#include <morphage/render/io/scene_json.hpp>
#include <morphage/render/scene_renderer.hpp>

#include <chrono>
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

struct RenderArgs {
  std::string mesh, texture, normalMap, scene, brdf, env, size, out, outFloat, outDepth, outNormals, outAlbedo;
  std::vector<std::string> normalMaps;
  bool shadows = false, rayShadows = false, png16 = false;
  int supersample = 1;
};

/// A pinhole RenderCamera in a camera frame with x right, y down, z forward (OpenCV's):
/// pixel = (fx X/Z + ox, fy Y/Z + oy) with our pixel-centre convention (centres at i + 0.5).
struct RenderPinhole {
  int width = 0, height = 0;
  double nearPlane = 1e-3, farPlane = 1e6;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double fx = 1, fy = 1, ox = 0, oy = 0;
  bool isPerspective() const { return true; }
  Eigen::Vector3d project(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = R * p + t;
    return {fx * q.x() / q.z() + ox, fy * q.y() / q.z() + oy, q.z()};
  }
  std::pair<Eigen::Vector3d, Eigen::Vector3d> pixelRay(double x, double y) const {
    const Eigen::Vector3d c = -(R.transpose() * t);
    return {c, (R.transpose() * Eigen::Vector3d((x - ox) / fx, (y - oy) / fy, 1.0)).normalized()};
  }
};

std::string renderLower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Normal map from an .npy of shape H x W x 3 (float32 or float64).
morphage::TextureSampler renderReadNormalMap(const std::string& path) {
  const morphage::NpyArray a = morphage::readNpy(path);
  if (a.shape.size() != 3 || a.shape[2] != 3)
    throw morphage::InvalidArgument(path + ": a normal map is an H x W x 3 array, got shape with " +
                                    std::to_string(a.shape.size()) + " dimensions" +
                                    (a.shape.size() == 3 ? " and " + std::to_string(a.shape[2]) + " channels" : ""));
  if (a.type != morphage::NpyType::Float32 && a.type != morphage::NpyType::Float64)
    throw morphage::InvalidArgument(path + ": a normal map must hold float32 or float64 values");
  const std::vector<float> v = a.toVector<float>();
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw morphage::InvalidArgument(path + ": element " + std::to_string(i) + " is not finite");
  std::size_t defined = 0;  // texels with a direction (zero marks an undefined texel)
  for (std::size_t t = 0; t + 2 < v.size(); t += 3) defined += v[t] != 0 || v[t + 1] != 0 || v[t + 2] != 0;
  if (defined == 0)
    throw morphage::InvalidArgument(path + ": every normal is zero: the map defines no direction (was it written by a failed run?)");
  return morphage::TextureSampler(v.data(), a.shape[1], a.shape[0], 3);
}

/// Near and far planes enclosing `box` for a camera at `centre` looking along `axis`.
void renderDepthRange(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& centre, const Eigen::Vector3d& axis,
                      double& nearPlane, double& farPlane) {
  const double r = std::max(0.5 * box.diagonal().norm(), 1e-9);
  double lo = 1e300, hi = -1e300;
  for (int k = 0; k < 8; ++k) {
    const double d = axis.dot(box.corner(Eigen::AlignedBox3d::CornerType(k)) - centre);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  if (!(hi > 0)) throw morphage::InvalidArgument("render: the mesh is behind the camera");
  nearPlane = std::max(1e-4 * r, 0.95 * lo);
  farPlane = 1.05 * hi + 1e-6 * r;
}

/// True when `p` lies inside the (closed part of the) mesh: rays along the six axis directions
/// all cross the surface an odd number of times.
bool renderInsideMesh(const morphage::BVH<double>& bvh, const Eigen::Vector3d& p, double radius) {
  const Eigen::Vector3d dirs[6] = {{1, 0.0123, 0.0071}, {-1, 0.0093, -0.011}, {0.0107, 1, 0.0061},
                                   {-0.0089, -1, 0.0131}, {0.0077, 0.0113, 1}, {-0.0101, 0.0067, -1}};
  for (const auto& d0 : dirs) {
    const Eigen::Vector3d d = d0.normalized();
    int hits = 0;
    double t0 = 0;
    for (int guard = 0; guard < 10000; ++guard) {
      morphage::Ray<double> ray;
      ray.origin = p;
      ray.direction = d;
      ray.tMin = t0;
      const auto h = bvh.intersect(ray);
      if (!h.hit()) break;
      ++hits;
      t0 = h.t + 1e-9 * radius;
    }
    if (hits % 2 == 0) return false;
  }
  return true;
}

void runRender(const RenderArgs& a) {
  // Options and outputs first.
  morphage::OutputSet outputs;
  if (renderLower(morphage_cli::lowerExtension(a.out)) != ".png")
    throw morphage_cli::OptionError("render: --out must be a .png file, got '" + a.out + "'");
  morphage::OutputSet::checkWritable(a.out);
  std::string floatExt;
  if (!a.outFloat.empty()) {
    floatExt = lowerExtension(a.outFloat);
    if (floatExt != ".npy" && floatExt != ".hdr")
      throw morphage_cli::OptionError("render: --out-float must be a .npy or .hdr file, got '" + a.outFloat + "'");
    morphage::OutputSet::checkWritable(a.outFloat);
  }
  for (const auto* b : {&a.outDepth, &a.outNormals, &a.outAlbedo})
    if (!b->empty()) {
      if (lowerExtension(*b) != ".npy")
        throw morphage::InvalidArgument("render: the depth, normal and albedo buffers are written as .npy, got '" + *b + "'");
      morphage::OutputSet::checkWritable(*b);
    }
  const bool wantBuffers = !a.outDepth.empty() || !a.outNormals.empty() || !a.outAlbedo.empty();
  if (a.supersample < 1 || a.supersample > 8)
    throw morphage_cli::OptionError("render: --supersample must be in 1..8, got " + std::to_string(a.supersample));
  if (!a.normalMaps.empty() && a.normalMaps.size() != 3)
    throw morphage_cli::OptionError("render: --normal-maps takes three files (red, green, blue), got " +
                                    std::to_string(a.normalMaps.size()));
  std::vector<int> size;
  if (!a.size.empty()) {
    size = parseSize(a.size, 2, "--size");
    if (size[0] > 16384 || size[1] > 16384) throw morphage_cli::OptionError("render: --size is limited to 16384x16384");
  }
  // Without a scene file: the portrait scene, or, with --env, the environment alone (its light
  // replaces the portrait lights and ambient). A scene file starts from the neutral scene.
  morphage::SceneDescription desc = a.scene.empty() ? morphage::defaultPortraitScene() : morphage::readSceneJson(a.scene);
  if (a.scene.empty() && !a.env.empty()) {
    desc.scene.lights.clear();
    desc.scene.ambient.setZero();
  }
  if (!a.brdf.empty()) desc.scene.material.brdf = morphage::parseBRDF(a.brdf);
  if (a.shadows) desc.shadows = morphage::ShadowMode::ShadowMap;
  if (a.rayShadows) desc.shadows = morphage::ShadowMode::RayCast;

  // Inputs.
  const auto mesh = morphage::readMesh<double>(a.mesh);
  const morphage::PointMatrix<double> V = morphage::validatedVertices(mesh, a.mesh);
  const morphage::TriangleMatrix F = morphage::validatedFaces(mesh, std::size_t(V.rows()), a.mesh);
  if (F.rows() == 0) throw morphage::InvalidArgument(a.mesh + ": no triangles to render");
  morphage::RenderSurface surface;
  if (mesh.hasNormals()) surface.normals = mesh.normals;
  if (mesh.hasUVs()) {
    surface.uvs = mesh.uvs;
    surface.uvFaces = mesh.uvFaces;
  }
  std::string texPath = a.texture;
  if (texPath.empty() && !mesh.textureFile.empty()) {
    namespace fs = std::filesystem;
    // The OBJ reader already resolves the material's map against the OBJ's folder; a bare name
    // from another reader is taken relative to the mesh file.
    fs::path p(mesh.textureFile);
    if (!fs::exists(p) && p.is_relative()) p = fs::path(a.mesh).parent_path() / p;
    texPath = p.string();
    if (!fs::exists(texPath))
      throw morphage::InvalidArgument(a.mesh + ": its texture '" + mesh.textureFile + "' does not exist (looked for " +
                                      texPath + "); give one with --texture");
  }
  morphage::TextureSampler texture;
  if (!texPath.empty()) {
    if (!std::filesystem::exists(texPath)) throw morphage::IOError(texPath, "texture file does not exist");
    if (!mesh.hasUVs()) throw morphage::InvalidArgument(a.mesh + ": a texture needs texture coordinates, the mesh has none");
    const auto img = morphage::readImage(texPath);
    texture = morphage::TextureSampler::fromImage(img.view(), desc.textureSrgb);
    surface.texture = &texture;
  }
  if (mesh.hasColors()) {
    surface.vertexColors = mesh.colors.cast<float>();
    if (desc.textureSrgb)
      for (Eigen::Index i = 0; i < surface.vertexColors.size(); ++i)
        surface.vertexColors.data()[i] = morphage::srgbToLinear(surface.vertexColors.data()[i]);
  }
  std::vector<morphage::TextureSampler> normalMaps;
  std::vector<std::string> nmPaths = a.normalMaps;
  if (!a.normalMap.empty()) nmPaths = {a.normalMap};
  for (const auto& p : nmPaths) {
    normalMaps.push_back(renderReadNormalMap(p));
    const auto& m = normalMaps.back();
    if (!texPath.empty() && (m.width() != texture.width() || m.height() != texture.height()))
      throw morphage::InvalidArgument(p + ": normal map is " + std::to_string(m.width()) + "x" + std::to_string(m.height()) +
                                      ", the texture " + texPath + " is " + std::to_string(texture.width()) + "x" +
                                      std::to_string(texture.height()) + " (normal maps live in the texture domain)");
    if (normalMaps.size() > 1 && (m.width() != normalMaps[0].width() || m.height() != normalMaps[0].height()))
      throw morphage::InvalidArgument(p + ": normal map is " + std::to_string(m.width()) + "x" + std::to_string(m.height()) +
                                      ", " + nmPaths[0] + " is " + std::to_string(normalMaps[0].width()) + "x" +
                                      std::to_string(normalMaps[0].height()));
  }
  if (!normalMaps.empty() && !mesh.hasUVs())
    throw morphage::InvalidArgument(a.mesh + ": normal maps need texture coordinates, the mesh has none");
  for (const auto& m : normalMaps) surface.normalMaps.push_back(&m);
  if (!a.env.empty()) {
    const std::string ext = lowerExtension(a.env);
    if (ext != ".hdr")
      throw morphage_cli::OptionError("render: --env must be a Radiance .hdr file (OpenEXR is not supported), got '" +
                                      a.env + "'");
    const auto map = morphage::readRadianceHDR(a.env);
    desc.scene.environment = std::make_shared<morphage::EnvironmentLight>(map.view(), desc.environmentScale);
  }

  Eigen::AlignedBox3d box;
  box.setEmpty();
  for (Eigen::Index i = 0; i < V.rows(); ++i) box.extend(Eigen::Vector3d(V.row(i).transpose()));
  const double radius = std::max(0.5 * box.diagonal().norm(), 1e-9);
  const morphage::BVH<double> bvh(V, F);

  morphage::SceneRenderOptions opt;
  opt.shadows = desc.shadows;
  opt.shadowMap.resolution = desc.shadowMapSize;
  opt.supersample = a.supersample;
  opt.buffers = wantBuffers;
  ProgressBar bar("render");
  opt.progress = bar.callback();
  const int W = size.empty() ? 1024 : size[0], H = size.empty() ? 1024 : size[1];
  requireMemory(double(W) * H * a.supersample * a.supersample * 16.0 + double(W) * H * 40.0, "render " + std::to_string(W) +
                "x" + std::to_string(H));

  const auto t0 = std::chrono::steady_clock::now();
  morphage::Image<float> color, depth, normal, albedo;
  std::string cameraText;
  const auto takeBuffers = [&](morphage::SceneRenderResult& r) {
    depth = std::move(r.depth);
    normal = std::move(r.normal);
    albedo = std::move(r.albedo);
  };
  const auto checkEye = [&](const Eigen::Vector3d& eye) {
    if (renderInsideMesh(bvh, eye, radius))
      throw morphage::InvalidArgument("render: the camera (eye at " + std::to_string(eye.x()) + ", " +
                                      std::to_string(eye.y()) + ", " + std::to_string(eye.z()) + ") is inside the mesh");
  };
  if (desc.hasCameraEntry) {
    const morphage::CameraModel cam = morphage::detail::cameraFromJsonEntry(desc.cameraEntry);
    const int CW = size.empty() ? cam.width() : W, CH = size.empty() ? cam.height() : H;
    if (CW != cam.width() || CH != cam.height())
      throw morphage_cli::OptionError("render: --size " + a.size + " differs from the camera's " +
                                      std::to_string(cam.width()) + "x" + std::to_string(cam.height()) +
                                      " (a calibrated camera renders at its own size)");
    checkEye(cam.center());
    RenderPinhole pin;
    pin.R = cam.rotation();  // camera frame x right, y down, z forward (both models)
    pin.t = cam.translation();
    renderDepthRange(box, cam.center(), cam.viewDirection(), pin.nearPlane, pin.farPlane);
    bool direct = false;
    if (cam.kind() == morphage::CameraModelKind::OpenCV) {
      const auto& p = cam.opencvParameters();
      direct = p.dist[0] == 0 && p.dist[1] == 0 && p.dist[2] == 0 && p.dist[3] == 0 && p.dist[4] == 0;
      if (direct) {
        pin.width = CW;
        pin.height = CH;
        pin.fx = p.fx;
        pin.fy = p.fy;
        pin.ox = p.cx + 0.5;  // OpenCV pixel centres at integers, ours at i + 0.5
        pin.oy = p.cy + 0.5;
      }
    }
    const morphage::SceneRenderer renderer(V, F, surface, desc.scene, opt);
    if (direct) {
      auto r = renderer.render(pin);
      color = std::move(r.color);
      takeBuffers(r);
      cameraText = "camera '" + cam.name() + "' (opencv, no distortion)";
    } else {
      // Distortion (or the Tsai model): render an undistorted pinhole image over the normalised
      // coordinates every output pixel's ray reaches, then resample it along those rays.
      std::vector<Eigen::Vector2d> nc(std::size_t(CW) * std::size_t(CH));
      double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
      for (int y = 0; y < CH; ++y)
        for (int x = 0; x < CW; ++x) {
          const morphage::CameraRay r = cam.ray(Eigen::Vector2d(x, y));  // throws when undistortion fails
          const Eigen::Vector3d d = pin.R * r.direction;
          if (!(d.z() > 1e-6))
            throw morphage::InvalidArgument("render: camera '" + cam.name() + "': pixel (" + std::to_string(x) + ", " +
                                            std::to_string(y) + ") looks sideways or backwards (field of view >= 180 degrees)");
          const Eigen::Vector2d n(d.x() / d.z(), d.y() / d.z());
          nc[std::size_t(y) * std::size_t(CW) + std::size_t(x)] = n;
          amin = std::min(amin, n.x());
          amax = std::max(amax, n.x());
          bmin = std::min(bmin, n.y());
          bmax = std::max(bmax, n.y());
        }
      // Pixel density of the output at its centre, in pixels per normalised unit.
      const int cx = CW / 2, cy = CH / 2;
      const auto& n0 = nc[std::size_t(cy) * std::size_t(CW) + std::size_t(cx)];
      const auto& n1 = nc[std::size_t(cy) * std::size_t(CW) + std::size_t(std::min(cx + 1, CW - 1))];
      const auto& n2 = nc[std::size_t(std::min(cy + 1, CH - 1)) * std::size_t(CW) + std::size_t(cx)];
      double f = 1.0 / std::max({std::abs(n1.x() - n0.x()), std::abs(n2.y() - n0.y()), 1e-12});
      const double maxSide = 2.0 * std::max(CW, CH);
      f = std::min({f, maxSide / std::max(amax - amin, 1e-12), maxSide / std::max(bmax - bmin, 1e-12)});
      pin.fx = pin.fy = f;
      pin.width = int(std::ceil((amax - amin) * f)) + 4;
      pin.height = int(std::ceil((bmax - bmin) * f)) + 4;
      pin.ox = 2.0 - amin * f;
      pin.oy = 2.0 - bmin * f;
      auto canvasResult = renderer.render(pin);
      const morphage::Image<float>& canvas = canvasResult.color;
      color = morphage::Image<float>(std::size_t(CW), std::size_t(CH), 3);
      if (wantBuffers) {
        // Buffers are resampled nearest (no blend across silhouettes). The pinhole canvas shares
        // the camera's centre and axes, so its depth is the same forward distance.
        depth = morphage::Image<float>(std::size_t(CW), std::size_t(CH), 1);
        normal = morphage::Image<float>(std::size_t(CW), std::size_t(CH), 3);
        albedo = morphage::Image<float>(std::size_t(CW), std::size_t(CH), 3);
      }
      morphage::parallel_for(0, CH, [&](int y) {
        for (int x = 0; x < CW; ++x) {
          const Eigen::Vector2d& n = nc[std::size_t(y) * std::size_t(CW) + std::size_t(x)];
          const double fx = f * n.x() + pin.ox - 0.5, fy = f * n.y() + pin.oy - 0.5;
          const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
          const double ax = fx - x0, ay = fy - y0;
          for (int c = 0; c < 3; ++c) {
            double s = 0;
            for (int j = 0; j < 2; ++j)
              for (int i = 0; i < 2; ++i) {
                const int xi = std::min(std::max(x0 + i, 0), pin.width - 1), yj = std::min(std::max(y0 + j, 0), pin.height - 1);
                s += (i ? ax : 1 - ax) * (j ? ay : 1 - ay) * canvas(std::size_t(xi), std::size_t(yj), std::size_t(c));
              }
            color(std::size_t(x), std::size_t(y), std::size_t(c)) = float(s);
          }
          if (wantBuffers) {
            const std::size_t xi = std::size_t(std::min(std::max(int(std::floor(fx + 0.5)), 0), pin.width - 1));
            const std::size_t yi = std::size_t(std::min(std::max(int(std::floor(fy + 0.5)), 0), pin.height - 1));
            depth(std::size_t(x), std::size_t(y)) = canvasResult.depth(xi, yi);
            for (std::size_t c = 0; c < 3; ++c) {
              normal(std::size_t(x), std::size_t(y), c) = canvasResult.normal(xi, yi, c);
              albedo(std::size_t(x), std::size_t(y), c) = canvasResult.albedo(xi, yi, c);
            }
          }
        }
      });
      cameraText = "camera '" + cam.name() + "' (" +
                   (cam.kind() == morphage::CameraModelKind::OpenCV ? "opencv" : "tsai") +
                   ", distortion resampled from a " + std::to_string(pin.width) + "x" + std::to_string(pin.height) +
                   " pinhole render)";
    }
  } else {
    morphage::Camera cam;
    if (desc.hasLookAt) {
      cam = morphage::Camera::lookAt(desc.lookAt.eye, desc.lookAt.target, desc.lookAt.up, desc.lookAt.fovYDegrees, W, H);
      renderDepthRange(box, cam.eye, cam.forward(), cam.nearPlane, cam.farPlane);
      cameraText = "look_at camera";
    } else {
      cam = morphage::Camera::lookAt({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 25.0, W, H).fitToBox(box, {0, 0, -1}, 0.05);
      cameraText = "default camera (framing the mesh from +z)";
    }
    checkEye(cam.eye);
    const morphage::SceneRenderer renderer(V, F, surface, desc.scene, opt);
    auto r = renderer.render(cam);
    color = std::move(r.color);
    takeBuffers(r);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bar.finish();

  // Tone mapping: clamp to [0, 1], sRGB encode, 8 (or with --png16 16) bits.
  const std::size_t OW = color.width(), OH = color.height();
  for (std::size_t k = 0; k < color.size(); ++k)
    if (!std::isfinite(color.data()[k])) throw morphage::NumericalError("render: non-finite pixel value");
  if (a.png16) {
    morphage::Image<std::uint16_t> png(OW, OH, 3);
    for (std::size_t k = 0; k < color.size(); ++k)
      png.data()[k] = std::uint16_t(std::lround(65535.0f * morphage::linearToSrgb(color.data()[k])));
    outputs.addBytes(a.out, morphage::encodePNG(morphage::ImageView<const std::uint16_t>(png.view())));
  } else {
    morphage::Image<std::uint8_t> png(OW, OH, 3);
    for (std::size_t k = 0; k < color.size(); ++k)
      png.data()[k] = std::uint8_t(std::lround(255.0f * morphage::linearToSrgb(color.data()[k])));
    outputs.addBytes(a.out, morphage::encodePNG(png.view()));
  }
  if (!a.outFloat.empty()) {
    if (floatExt == ".npy") outputs.addBytes(a.outFloat, morphage::encodeNpy(color.data(), {OH, OW, 3}));
    else {
      morphage::Image<float> clamped = color;
      for (float& v : clamped.pixels()) v = std::max(0.0f, v);
      outputs.addBytes(a.outFloat, morphage::encodeRadianceHDR(clamped.view()));
    }
  }
  if (!a.outDepth.empty()) outputs.addBytes(a.outDepth, morphage::encodeNpy(depth.data(), {OH, OW}));
  if (!a.outNormals.empty()) outputs.addBytes(a.outNormals, morphage::encodeNpy(normal.data(), {OH, OW, 3}));
  if (!a.outAlbedo.empty()) outputs.addBytes(a.outAlbedo, morphage::encodeNpy(albedo.data(), {OH, OW, 3}));
  outputs.commit();
  std::fprintf(stderr, "render: %zu vertices, %zu faces -> %zux%zu (%s, %s, %zu lights, shadows %s, k=%d) in %.3f s\n",
               std::size_t(V.rows()), std::size_t(F.rows()), OW, OH, cameraText.c_str(),
               morphage::brdfName(desc.scene.material.brdf), desc.scene.lights.size(),
               desc.shadows == morphage::ShadowMode::None ? "off"
               : desc.shadows == morphage::ShadowMode::ShadowMap ? "map" : "ray",
               a.supersample, secs);
}

void setupRender(CLI::App& app) {
  auto* c = app.add_subcommand("render", "Render a mesh with the thesis renderer (texture, normal maps, BRDFs, soft shadows)");
  auto a = std::make_shared<RenderArgs>();
  c->add_option("--mesh", a->mesh, "mesh (OBJ, PLY, OFF)")->required();
  c->add_option("--texture", a->texture, "albedo texture (PNG/JPEG, sRGB); default: the mesh's own map_Kd");
  auto* nm = c->add_option("--normal-map", a->normalMap, "object-space normal map for all channels (.npy H x W x 3)");
  auto* nms = c->add_option("--normal-maps", a->normalMaps, "three normal maps, for red, green and blue (.npy H x W x 3)")
                  ->expected(3);
  nm->excludes(nms);
  c->add_option("--scene", a->scene, "scene JSON (camera, lights, ambient, background, material; docs/render.md)");
  c->add_option("--brdf", a->brdf, "lambert, phong or torrance-sparrow (overrides the scene)");
  auto* sh = c->add_flag("--shadows", a->shadows, "shadow maps with soft shadows from the lights' sizes");
  auto* rs = c->add_flag("--ray-shadows", a->rayShadows, "ray-cast shadows through the BVH (reference)");
  sh->excludes(rs);
  c->add_option("--env", a->env, "equirectangular environment map (Radiance .hdr)");
  c->add_option("--size", a->size, "image size WxH (default 1024x1024, or the calibrated camera's)");
  c->add_option("--supersample", a->supersample, "k x k samples per pixel (1..8)")->capture_default_str();
  c->add_option("--out", a->out, "output PNG (8-bit sRGB; 16-bit with --png16)")->required();
  c->add_flag("--png16", a->png16, "write the PNG with 16 bits per channel (sRGB)");
  c->add_option("--out-float", a->outFloat, "linear float image before tone mapping (.npy H x W x 3 float32, or .hdr)");
  c->add_option("--out-depth", a->outDepth, "depth buffer of the centre samples (.npy H x W float32): distance along the view axis, inf for background");
  c->add_option("--out-normals", a->outNormals, "normal buffer (.npy H x W x 3 float32): world-space shading normal, 0 for background");
  c->add_option("--out-albedo", a->outAlbedo, "albedo buffer (.npy H x W x 3 float32): linear surface albedo, 0 for background");
  c->callback([a] { runRender(*a); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setupRender);

}  // namespace morphage_cli
