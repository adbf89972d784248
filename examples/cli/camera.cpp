// `morphage camera project` and `morphage camera rays`: calibrated cameras of a capture rig
// (thesis Appendix A Tsai cameras and OpenCV pinhole + Brown-Conrady cameras, from a cameras JSON
// file). Pixel coordinates follow OpenCV: the centre of the top-left pixel is (0, 0).
#include <morphage/capture/camera_model.hpp>
#include <morphage/capture/io/cameras_json.hpp>
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/npy.hpp>

#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "common.hpp"

namespace morphage_cli {
namespace {

struct CameraArgs {
  std::string cameras, camera, input, out;
};

Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> cameraReadRows(const std::string& path,
                                                                                     Eigen::Index cols,
                                                                                     const char* what) {
  const auto header = morphage::readNpyHeader(path);
  if (header.shape.size() != 2 || header.shape[1] != std::size_t(cols))
    throw morphage::InvalidArgument(path + ": expected an N x " + std::to_string(cols) + " array of " + what +
                                    ", got shape " + [&] {
                                      std::string s = "(";
                                      for (std::size_t i = 0; i < header.shape.size(); ++i)
                                        s += (i ? ", " : "") + std::to_string(header.shape[i]);
                                      return s + ")";
                                    }());
  auto X = morphage::readNpyMatrix<double>(path);
  morphage::requireFinite(X, path);
  return X;
}

void runProject(const CameraArgs& a) {
  morphage::OutputSet::checkWritable(a.out);
  const auto cams = morphage::readCamerasJson(a.cameras);
  const morphage::CameraModel& cam = morphage::selectCamera(cams, a.camera, a.cameras);
  const auto X = cameraReadRows(a.input, 3, "world points (x, y, z)");
  std::size_t behind = 0;
  const auto uv = cam.projectPoints(X, &behind);
  std::size_t outside = 0;
  for (Eigen::Index i = 0; i < uv.rows(); ++i)
    if (std::isfinite(uv(i, 0)) && !cam.inImage(uv.row(i).transpose())) ++outside;
  morphage::OutputSet files;
  files.addBytes(a.out, morphage::encodeNpy(uv.data(), {std::size_t(uv.rows()), 2}));
  files.commit();
  if (behind > 0)
    std::fprintf(stderr,
                 "camera project: %zu of %zu points cannot be projected by camera '%s' (behind it, or beyond the "
                 "radius its distortion reaches): NaN rows\n",
                 behind, std::size_t(X.rows()), cam.name().c_str());
  std::fprintf(stderr, "camera project: %zu points -> %s (camera '%s', %zu outside the %dx%d image)\n",
               std::size_t(X.rows()), a.out.c_str(), cam.name().c_str(), outside, cam.width(), cam.height());
}

void runRays(const CameraArgs& a) {
  morphage::OutputSet::checkWritable(a.out);
  const auto cams = morphage::readCamerasJson(a.cameras);
  const morphage::CameraModel& cam = morphage::selectCamera(cams, a.camera, a.cameras);
  const auto P = cameraReadRows(a.input, 2, "pixels (x, y)");
  std::size_t bad = 0;
  const auto R = cam.rays(P, &bad);
  morphage::OutputSet files;
  files.addBytes(a.out, morphage::encodeNpy(R.data(), {std::size_t(R.rows()), 6}));
  files.commit();
  if (bad > 0)
    std::fprintf(stderr, "camera rays: the undistortion of %zu of %zu pixels did not converge (camera '%s'): NaN rows\n",
                 bad, std::size_t(P.rows()), cam.name().c_str());
  std::fprintf(stderr, "camera rays: %zu pixels -> %s (camera '%s')\n", std::size_t(P.rows()), a.out.c_str(),
               cam.name().c_str());
}

void setup(CLI::App& app) {
  auto* cam = app.add_subcommand("camera", "Calibrated cameras (Tsai, thesis Appendix A; OpenCV pinhole + Brown-Conrady)");
  cam->require_subcommand(1);
  auto pa = std::make_shared<CameraArgs>();
  auto* pr = cam->add_subcommand("project", "world points (N x 3 .npy) to pixels (N x 2 .npy, OpenCV convention)");
  pr->add_option("--cameras", pa->cameras, "cameras JSON file {\"cameras\": [...]}")->required();
  pr->add_option("--camera", pa->camera, "camera name (required when the file lists several)");
  pr->add_option("--points", pa->input, "N x 3 world points (.npy)")->required();
  pr->add_option("--out", pa->out, "N x 2 float64 pixels (.npy); NaN rows for points behind the camera")->required();
  pr->callback([pa] { runProject(*pa); });
  auto ra = std::make_shared<CameraArgs>();
  auto* rr = cam->add_subcommand("rays", "pixels (N x 2 .npy) to world rays (N x 6 .npy: origin, unit direction)");
  rr->add_option("--cameras", ra->cameras, "cameras JSON file {\"cameras\": [...]}")->required();
  rr->add_option("--camera", ra->camera, "camera name (required when the file lists several)");
  rr->add_option("--pixels", ra->input, "N x 2 pixel coordinates (.npy, OpenCV convention)")->required();
  rr->add_option("--out", ra->out, "N x 6 float64 rays (.npy); NaN rows where the undistortion does not converge")
      ->required();
  rr->callback([ra] { runRays(*ra); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
