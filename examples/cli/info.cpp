// `morphage info FILE`: what a mesh (OBJ/PLY/OFF), a NumPy array (.npy), an image (PNG/JPEG), a
// statismo model file (.h5) or a model directory (PCA or wrinkle model) holds. Plain "key: value" lines (stable, e.g. `vertices: 468`, `triangles: 898`), or JSON.
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/model/io/eos_model.hpp>
#include <morphage/model/io/pca_model_dir.hpp>
#include <morphage/model/pca_model.hpp>
#include <morphage/wrinkle/io/wrinkle_model_io.hpp>
#if MORPHAGE_HAVE_HDF5
#include <morphage/model/io/statismo_hdf5.hpp>
#endif

#include <morphage/io/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>

#include "command.hpp"
#include "common.hpp"

namespace {

using namespace morphage_cli;  // common.hpp helpers

enum class Kind { Mesh, Npy, Image, Statismo, ModelDir, Eos };

Kind detectKind(const std::string& path) {
  if (isDirectory(path)) {
    if (std::filesystem::exists(path + "/mean.npy") || std::filesystem::exists(path + "/meta.json")) return Kind::ModelDir;
    throw morphage::InvalidArgument("info: " + path + " is a folder but neither a PCA model directory (mean.npy) nor a "
                                    "wrinkle model directory (meta.json)");
  }
  if (morphage::isMeshPath(path)) return Kind::Mesh;
  const std::string ext = lowerExtension(path);
  if (ext == ".npy") return Kind::Npy;
  if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") return Kind::Image;
  if (ext == ".h5" || ext == ".hdf5" || ext == ".hdf") return Kind::Statismo;
  if (ext == ".bin") return Kind::Eos;  // eos / Surrey model (cereal binary)
  // Unknown extension: look at the first bytes.
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw morphage::IOError(path, "cannot open for reading");
  unsigned char head[8] = {0};
  const std::size_t n = std::fread(head, 1, sizeof head, f);
  std::fclose(f);
  if (n >= 6 && std::string(reinterpret_cast<char*>(head), 6) == "\x93NUMPY") return Kind::Npy;
  if ((n >= 4 && head[0] == 0x89 && head[1] == 'P') || (n >= 2 && head[0] == 0xFF && head[1] == 0xD8)) return Kind::Image;
  throw morphage::InvalidArgument("info: cannot tell what " + path +
                                  " is (expected .obj, .ply, .off, .npy, .png, .jpg or .jpeg)");
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

void infoMesh(const std::string& path, bool json) {
  const auto m = morphage::readMesh<double>(path);
  const std::string ext = lowerExtension(path).substr(1);
  std::string uvs = "none";
  if (m.hasUVs()) uvs = m.uvFaces.rows() > 0 ? "per-corner (" + std::to_string(m.uvs.rows()) + ")" : "per-vertex";
  Eigen::RowVector3d lo = Eigen::RowVector3d::Zero(), hi = Eigen::RowVector3d::Zero();
  if (m.vertices.rows() > 0) {
    lo = m.vertices.colwise().minCoeff();
    hi = m.vertices.colwise().maxCoeff();
  }
  if (json) {
    Json j;
    j["file"] = path;
    j["kind"] = "mesh";
    j["format"] = ext;
    j["vertices"] = m.numVertices();
    j["triangles"] = m.numFaces();
    j["uvs"] = m.hasUVs() ? (m.uvFaces.rows() > 0 ? "per-corner" : "per-vertex") : "none";
    j["normals"] = m.hasNormals();
    j["colors"] = m.hasColors();
    j["texture"] = m.textureFile;
    j["bbox_min"] = jsonArray({lo(0), lo(1), lo(2)});
    j["bbox_max"] = jsonArray({hi(0), hi(1), hi(2)});
    std::cout << morphage::toJson(j, 2) << "\n";
    return;
  }
  std::cout << "file: " << path << "\n"
            << "kind: mesh\n"
            << "format: " << ext << "\n"
            << "vertices: " << m.numVertices() << "\n"
            << "triangles: " << m.numFaces() << "\n"
            << "uvs: " << uvs << "\n"
            << "normals: " << (m.hasNormals() ? "yes" : "no") << "\n"
            << "colors: " << (m.hasColors() ? "yes" : "no") << "\n";
  if (!m.textureFile.empty()) std::cout << "texture: " << m.textureFile << "\n";
  std::cout << "bounding box min: " << fmt(lo(0)) << " " << fmt(lo(1)) << " " << fmt(lo(2)) << "\n"
            << "bounding box max: " << fmt(hi(0)) << " " << fmt(hi(1)) << " " << fmt(hi(2)) << "\n"
            << "bounding box size: " << fmt(hi(0) - lo(0)) << " " << fmt(hi(1) - lo(1)) << " " << fmt(hi(2) - lo(2))
            << "\n";
}

void infoNpy(const std::string& path, bool json) {
  const auto a = morphage::readNpy(path);
  if (json) {
    Json j;
    j["file"] = path;
    j["kind"] = "npy";
    j["dtype"] = morphage::npyTypeName(a.type);
    j["shape"] = jsonArray(a.shape);
    j["order"] = a.fortranOrder ? "F" : "C";
    j["elements"] = a.numElements();
    std::cout << morphage::toJson(j, 2) << "\n";
    return;
  }
  std::cout << "file: " << path << "\n"
            << "kind: npy\n"
            << "dtype: " << morphage::npyTypeName(a.type) << "\n"
            << "shape: " << a.shapeString() << "\n"
            << "order: " << (a.fortranOrder ? "F (Fortran, column-major)" : "C (row-major)") << "\n"
            << "elements: " << a.numElements() << "\n";
}

void infoImage(const std::string& path, bool json) {
  const auto info = morphage::readImageInfo(path);
  // Decoding proves the pixel data is intact, not only the header.
  if (info.bitDepth == 16) (void)morphage::readImage16(path);
  else (void)morphage::readImage(path);
  if (json) {
    Json j;
    j["file"] = path;
    j["kind"] = "image";
    j["format"] = info.format;
    j["width"] = info.width;
    j["height"] = info.height;
    j["channels"] = info.channels;
    j["bit_depth"] = info.bitDepth;
    std::cout << morphage::toJson(j, 2) << "\n";
    return;
  }
  std::cout << "file: " << path << "\n"
            << "kind: image\n"
            << "format: " << info.format << "\n"
            << "width: " << info.width << "\n"
            << "height: " << info.height << "\n"
            << "channels: " << info.channels << "\n"
            << "bit depth: " << info.bitDepth << "\n";
}

/// Components, dimension and variance of a PCA model (statismo group or model directory).
Json modelSummary(const morphage::PCAModel<double>& m) {
  Json j;
  j["dimension"] = m.dimension();
  j["components"] = m.numComponents();
  j["noise_variance"] = double(m.noiseVariance());
  const double kept = double(m.stddev().squaredNorm());
  j["kept_variance"] = kept;
  j["largest_stddev"] = m.numComponents() ? double(m.stddev()(0)) : 0.0;
  return j;
}

void printJsonOrLines(const Json& j, bool json) {
  if (json) {
    std::cout << morphage::toJson(j, 2) << "\n";
    return;
  }
  for (const auto& kv : j.asObject())
    std::cout << kv.first << ": " << (kv.second.isString() ? kv.second.asString() : morphage::toJson(kv.second, -1)) << "\n";
}

void infoStatismo(const std::string& path, bool json) {
#if MORPHAGE_HAVE_HDF5
  Json j;
  j["file"] = path;
  j["kind"] = "statismo";
  Json models = Json::object();
  for (const auto& g : morphage::statismoGroups(path)) {
    const auto sm = morphage::readStatismoModel<double>(path, g);
    Json mj = modelSummary(sm.model);
    mj["points"] = sm.points.rows();
    mj["triangles"] = sm.cells.rows();
    models[g.empty() ? "/" : g] = mj;
  }
  if (models.size() == 0) throw morphage::ParseError(path, -1, -1, "an HDF5 file without a statismo model");
  j["models"] = models;
  printJsonOrLines(j, json);
#else
  (void)json;
  throw morphage::InvalidArgument(path + ": this morphage was built without HDF5 support");
#endif
}

void infoModelDir(const std::string& path, bool json) {
  Json j;
  j["file"] = path;
  if (std::filesystem::exists(path + "/meta.json")) {
    const auto m = morphage::loadWrinkleModel(path);
    j["kind"] = "wrinkle model";
    j["size"] = jsonArray(std::vector<std::size_t>{std::size_t(m.occurrence.width()), std::size_t(m.occurrence.height()),
                                                   std::size_t(m.occurrence.angles())});
    j["sigma_s"] = m.occurrence.sigmaS();
    j["sigma_phi"] = m.occurrence.sigmaPhi();
    j["regions"] = jsonArray(m.maps.regionNames);
    j["count_mean_at_40_60_80"] = jsonArray({m.count.mean(40), m.count.mean(60), m.count.mean(80)});
  } else {
    const morphage::PCAModel<double> m = morphage::loadPCAModelDir(path);
    j["kind"] = "pca model";
    for (const auto& kv : modelSummary(m).asObject()) j[kv.first] = kv.second;
  }
  printJsonOrLines(j, json);
}

/// An eos model file: its parts, without importing it (morphage model import converts it).
void infoEos(const std::string& path, bool json) {
  const morphage::EosModel m = morphage::readEosModel(path);
  Json j;
  j["file"] = path;
  j["kind"] = "eos model";
  j["version"] = m.version;
  j["vertices"] = m.shape.dimension() / 3;
  j["triangles"] = m.triangles.rows();
  j["shape"] = modelSummary(m.shape);
  if (m.color) j["color"] = modelSummary(*m.color);
  if (m.expression) j["expression"] = modelSummary(*m.expression);
  if (m.blendshapes) j["blendshapes"] = jsonArray(m.blendshapes->names);
  j["texture_coordinates"] = m.textureCoordinates.rows();
  j["landmarks"] = m.landmarks.size();
  printJsonOrLines(j, json);
}

void setupInfo(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "Print what a mesh (.obj .ply .off), NumPy array (.npy), image (.png .jpg), statismo model (.h5) or model directory holds");
  auto file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("FILE", *file, "mesh, .npy, image, .h5 file or model directory")->required();
  cmd->add_flag("--json", *json, "print JSON instead of key: value lines");
  cmd->callback([file, json] {
    switch (detectKind(*file)) {
      case Kind::Mesh: infoMesh(*file, *json); break;
      case Kind::Npy: infoNpy(*file, *json); break;
      case Kind::Image: infoImage(*file, *json); break;
      case Kind::Statismo: infoStatismo(*file, *json); break;
      case Kind::ModelDir: infoModelDir(*file, *json); break;
      case Kind::Eos: infoEos(*file, *json); break;
    }
  });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setupInfo);
