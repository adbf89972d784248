// `morphage age --scan`: the scan and its registration in (read, or the template registered onto
// the scan with the landmarks, as `nicp`), the aged scan out: each age's change of the template
// carried onto the scan's own vertices (aging/scan_transfer.hpp) and texture
// (aging/scan_texture_transfer.hpp), rendered whole with the model's camera and lights.
#pragma once

#include <morphage/aging/age_progression.hpp>
#include <morphage/aging/aging_model.hpp>
#include <morphage/aging/scan_texture_transfer.hpp>
#include <morphage/aging/scan_transfer.hpp>
#include <morphage/core/output_set.hpp>
#include <morphage/geometry/closest_point.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/obj.hpp>
#include <morphage/io/png_encoder.hpp>
#include <morphage/registration/io/landmark_file.hpp>
#include <morphage/registration/non_rigid_icp.hpp>

#include <morphage/io/json.hpp>

#include <filesystem>
#include <optional>
#include <string>

#include "common.hpp"
#include "progress_bar.hpp"

namespace morphage_cli {

/// A scan, its own texture and the template registered onto it (the scan's frame).
struct ScanInput {
  std::string path;
  morphage::TriangleMesh<double> mesh;
  morphage::Image<std::uint8_t> texture;        ///< empty: none
  morphage::TriangleMesh<double> registration;  ///< the template's triangles and UVs, scan frame
  Json registrationReport;

  void stageRegistration(morphage::OutputSet& out, const std::string& dir) const {
    morphage::TriangleMesh<double> r = registration;
    r.textureFile.clear();
    out.addBytes(dir + "registration.obj", morphage::encodeOBJ(r));
    out.addBytes(dir + "registration.json", jsonText(registrationReport));
  }
};

/// Reads --scan, --scan-texture and --registration, or registers the model's template onto the
/// scan with --landmarks; every input is checked here, before anything is written.
template <class Args>
ScanInput readScanInput(const Args& a, const morphage::AgingModel& model) {
  ScanInput s;
  s.path = a.scan;
  s.mesh = morphage::readMesh<double>(a.scan);
  if (s.mesh.numFaces() == 0) throw morphage::InvalidArgument(a.scan + ": the scan has no triangles (a mesh is needed to carry the aging onto it)");
  const std::string texPath = !a.scanTexture.empty() ? a.scanTexture : s.mesh.textureFile;
  if (!texPath.empty()) {
    if (!s.mesh.hasUVs()) throw morphage::InvalidArgument(a.scan + ": a texture (" + texPath + ") needs texture coordinates, the scan has none");
    s.texture = morphage::readImage(texPath, 3);
  }
  const morphage::TriangleMesh<double>& tmpl = model.templateMesh;
  const std::size_t nv = tmpl.numVertices();
  s.registration = tmpl;
  s.registration.textureFile.clear();
  s.registration.normals.resize(0, 3);
  if (!a.registration.empty()) {
    const auto r = morphage::readMesh<double>(a.registration);
    if (r.numVertices() != nv)
      throw morphage::InvalidArgument(a.registration + ": " + std::to_string(r.numVertices()) + " vertices, the model's template has " +
                                      std::to_string(nv) + " (a registration keeps the template's vertices)");
    morphage::requireFinite(r.vertices, a.registration);
    s.registration.vertices = r.vertices;
    s.registrationReport = jsonObject({{"registration", a.registration}, {"computed", false}});
    return s;
  }
  const std::vector<morphage::PointLandmark> lms = morphage::readLandmarks(a.landmarks, nv);
  if (lms.size() < 3) throw morphage::InvalidArgument(a.landmarks + ": " + std::to_string(lms.size()) + " landmarks; the registration needs at least 3");
  {  // every landmark must lie on the scan: the scan's frame and units are the landmarks'
    const morphage::ClosestPointQuery<double> q(s.mesh.vertices, s.mesh.faces);
    Eigen::AlignedBox3d box;
    for (Eigen::Index i = 0; i < s.mesh.vertices.rows(); ++i) box.extend(Eigen::Vector3d(s.mesh.vertices.row(i).transpose()));
    const double limit = 0.05 * box.diagonal().norm();
    for (std::size_t k = 0; k < lms.size(); ++k) {
      const double d = std::sqrt(q.closest(lms[k].target).squaredDistance);
      if (!(d <= limit))
        throw morphage::InvalidArgument(a.landmarks + ": landmark " + std::to_string(k + 1) + " (template vertex " +
                                        std::to_string(lms[k].vertex) + ") lies " + std::to_string(d) + " from the scan, more than 5% of the scan's "
                                        "diagonal (" + std::to_string(limit) + "): are the landmarks in the scan's frame and units?");
    }
  }
  morphage::NonRigidICP<morphage::TriangleMesh<double>> nicp(tmpl, morphage::NonRigidICPOptions{});
  nicp.setLandmarks(lms);
  morphage::NonRigidICPResult<double> res;
  {
    ProgressBar bar("age: registration");
    res = nicp.compute(s.mesh, bar.callback());
  }
  s.registration.vertices = res.vertices;
  const auto& r = res.report;
  s.registrationReport = jsonObject({{"scan", a.scan},
                                     {"landmarks", a.landmarks},
                                     {"computed", true},
                                     {"landmark_count", lms.size()},
                                     {"iterations", r.iterations},
                                     {"mean_distance", r.meanDistance},
                                     {"converged", r.converged},
                                     {"seconds", r.seconds},
                                     {"flipped_triangles", r.flippedTriangles}});
  return s;
}

/// Per age: the aged scan (OBJ with the scan's triangles and UVs), its aged texture and its render.
class ScanOutputs {
public:
  ScanOutputs(const ScanInput& scan, const morphage::AgeProgression& job, const morphage::Image<std::uint8_t>* templateTexture)
      : scan_(scan), job_(job), transfer_(scan.registration, scan.mesh.vertices) {
    toModel_ = job.alignFace(scan.registration).toModel;
    Eigen::AlignedBox3d box;
    const morphage::PointMatrix<double> P = toModel_.apply(scan.mesh.vertices);
    for (Eigen::Index i = 0; i < P.rows(); ++i) box.extend(Eigen::Vector3d(P.row(i).transpose()));
    camera_.emplace(job.viewCamera(box));  // the whole scan in view, the same at every age
    if (!scan.texture.empty()) {
      textureTransfer_.emplace(scan.registration, scan.mesh, int(scan.texture.width()), int(scan.texture.height()));
      start_ = job.startTexture(templateTexture);
    }
  }

  /// Stages `prefix`.obj (+ .mtl and _texture.png with a texture) and `prefix`_render.png; returns the render.
  morphage::Image<std::uint8_t> stageAge(const morphage::AgeFrame& f, morphage::OutputSet& out, const std::string& prefix) {
    morphage::TriangleMesh<double> m = scan_.mesh;
    m.vertices = transfer_.apply(scan_.mesh.vertices, f.mesh.vertices - scan_.registration.vertices);
    m.normals.resize(0, 3);  // stale after the change
    m.textureFile.clear();
    const std::string name = std::filesystem::path(prefix).filename().string();
    morphage::Image<std::uint8_t> tex;
    if (textureTransfer_) {
      morphage::Image<float> delta(f.texture.width(), f.texture.height(), 3);
      for (std::size_t k = 0; k < delta.size(); ++k) delta.data()[k] = (float(f.texture.data()[k]) - float(start_.data()[k])) / 255.0f;
      tex = textureTransfer_->apply(scan_.texture, delta);
      out.stage(prefix + "_texture.png", morphage::encodePNG(tex.view()));
      out.stage(prefix + ".mtl", "# written by morphage\nnewmtl material0\nKd 1 1 1\nmap_Kd " + name + "_texture.png\n");
      out.stage(prefix + ".obj", morphage::encodeOBJ(m, {}, name + ".mtl"));
    } else {
      out.stage(prefix + ".obj", morphage::encodeOBJ(m));
    }
    morphage::TriangleMesh<double> inModel = m;
    inModel.vertices = toModel_.apply(m.vertices);
    morphage::Image<std::uint8_t> render = job_.renderMesh(inModel, tex.empty() ? nullptr : &tex, *camera_);
    out.stage(prefix + "_render.png", morphage::encodePNG(render.view()));
    return render;
  }

  Json report() const {
    const auto& o = transfer_.options();
    Json j = jsonObject({{"scan", scan_.path},
                        {"vertices", scan_.mesh.numVertices()},
                        {"faces", scan_.mesh.numFaces()},
                        {"affected_vertices", transfer_.affectedVertices()},
                        {"template_diagonal", transfer_.diagonal()},
                        {"border_band", o.borderBand},
                        {"full_distance", o.fullDistance},
                        {"fade_distance", o.fadeDistance},
                        {"bands_note", "fractions of the registered template's bounding-box diagonal: the change fades in over border_band "
                                       "from the template's open border and out between full_distance and fade_distance from the template; "
                                       "vertices beyond are unchanged bit for bit"},
                        {"texture", !scan_.texture.empty()}});
    if (textureTransfer_) j["affected_texels"] = textureTransfer_->affectedTexels();
    return j;
  }

private:
  const ScanInput& scan_;
  const morphage::AgeProgression& job_;
  morphage::ScanTransfer transfer_;
  std::optional<morphage::ScanTextureTransfer> textureTransfer_;
  morphage::SimilarityTransform<double> toModel_;
  std::optional<morphage::Camera> camera_;
  morphage::Image<std::uint8_t> start_;
};

}  // namespace morphage_cli
