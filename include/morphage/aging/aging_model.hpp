/// \file aging_model.hpp
/// The aging model directory (thesis 6.1, 6.4): everything `morphage age` needs, named by one
/// `model.json`. Every path in it is relative to the directory:
///
///   {"format": "morphage-aging-model", "version": 1, "synthetic": false, "units": "cm",
///    "note": "...",
///    "template": "template.obj",          template mesh with per-vertex UVs (the correspondence)
///    "shape": "shape.h5",                 statismo HDF5, group "shape": the shape PCA model
///    "color": "color.h5",                 statismo HDF5, group "color": PCA of the textures at
///                                         color_resolution^2 (RGB in [0, 1], row 0 = v = 1); optional
///    "color_resolution": 128,
///    "coefficients": {"shape": "shape_coefficients.npy", "color": "color_coefficients.npy"},
///                                         the training faces' standardised coefficients (N x k)
///    "attributes": [{"name": "age", "min": 20, "max": 85, "values": "attributes.npy" column,
///                    "shape_svr": "svr/shape_age.model", "color_svr": "svr/color_age.model"}, ...],
///    "attribute_values": "attributes.npy",  N x (number of attributes), the training values
///    "wrinkles": "wrinkles",              a wrinkle model directory (morphage wrinkles train); optional
///    "appearance": {...},                 WrinkleAppearance parameters (wrinkle/wrinkle_appearance.hpp)
///    "skin_detail": "skin_detail.png",    grey patch of fine skin structure for quilting; optional
///    "view": {"direction": [0, 0, -1], "up": [0, 1, 0]},  the render camera's axis; optional
///    "skull": {"template": "skull_template.obj", "model": "skull.h5" (group "skull"),
///              "to_face": "skull_to_face.npy", "from_face": "face_to_skull.npy"}}
///                                         face from skull (4.2.3, 6.2): skull PCA and the ridge
///                                         maps between skull and shape coefficients; optional
///
/// SVR files are LIBSVM nu-SVR models whose features are the standardised coefficients. The
/// linear attribute regressors of `--linear` (attribute vectors, thesis 4.1) are fitted on load
/// from the coefficients and attribute values. An age model (an attribute named "age") is required.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/image/image.hpp"
#include "morphage/io/image_io.hpp"
#include "morphage/io/json.hpp"
#include "morphage/io/npy.hpp"
#include "morphage/io/obj.hpp"
#include "morphage/learn/libsvm_format.hpp"
#include "morphage/learn/linear_regression.hpp"
#include "morphage/learn/svr_model.hpp"
#include "morphage/model/io/statismo_hdf5.hpp"
#include "morphage/model/pca_model.hpp"
#include "morphage/wrinkle/io/wrinkle_model_io.hpp"
#include "morphage/wrinkle/wrinkle_appearance.hpp"
#include "morphage/wrinkle/wrinkle_model.hpp"

namespace morphage {

namespace detail {

/// Area-weighted resampling of a 3-channel image to N x N (box footprint when shrinking,
/// bilinear when enlarging).
inline Image<float> agingResample(const Image<float>& in, int N) {
  const std::size_t W = in.width(), H = in.height(), C = in.channels();
  Image<float> out{std::size_t(N), std::size_t(N), C};
  const double fx = double(W) / N, fy = double(H) / N;
  parallel_for<int>(0, N, [&](int y) {
    for (int x = 0; x < N; ++x) {
      float* o = &out(std::size_t(x), std::size_t(y), 0);
      if (fx > 1 || fy > 1) {
        const int x0 = int(std::floor(x * fx)), x1 = std::max(x0 + 1, int(std::floor((x + 1) * fx)));
        const int y0 = int(std::floor(y * fy)), y1 = std::max(y0 + 1, int(std::floor((y + 1) * fy)));
        double acc[4] = {0, 0, 0, 0};
        int n = 0;
        for (int yy = y0; yy < std::min<int>(y1, int(H)); ++yy)
          for (int xx = x0; xx < std::min<int>(x1, int(W)); ++xx, ++n)
            for (std::size_t c = 0; c < C; ++c) acc[c] += in(std::size_t(xx), std::size_t(yy), c);
        for (std::size_t c = 0; c < C; ++c) o[c] = float(acc[c] / std::max(n, 1));
      } else {
        const double sx = std::clamp((x + 0.5) * fx - 0.5, 0.0, double(W - 1)), sy = std::clamp((y + 0.5) * fy - 0.5, 0.0, double(H - 1));
        const std::size_t ix = std::size_t(sx), iy = std::size_t(sy);
        const std::size_t jx = std::min(ix + 1, W - 1), jy = std::min(iy + 1, H - 1);
        const double tx = sx - double(ix), ty = sy - double(iy);
        for (std::size_t c = 0; c < C; ++c)
          o[c] = float((1 - ty) * ((1 - tx) * in(ix, iy, c) + tx * in(jx, iy, c)) + ty * ((1 - tx) * in(ix, jy, c) + tx * in(jx, jy, c)));
      }
    }
  });
  return out;
}

/// An 8-bit texture (1, 3 or 4 channels) as float RGB in [0, 1].
inline Image<float> agingRGB(const Image<std::uint8_t>& t) {
  const std::size_t C = t.channels();
  if (C != 1 && C != 3 && C != 4) throw InvalidArgument("texture must have 1, 3 or 4 channels, got " + std::to_string(C));
  Image<float> rgb(t.width(), t.height(), 3);
  for (std::size_t y = 0; y < t.height(); ++y)
    for (std::size_t x = 0; x < t.width(); ++x)
      for (std::size_t c = 0; c < 3; ++c) rgb(x, y, c) = float(t(x, y, C == 1 ? 0 : c)) / 255.0f;
  return rgb;
}

inline Eigen::VectorXd agingFlatten(const Image<float>& im) {
  Eigen::VectorXd v(Eigen::Index(im.size()));
  for (std::size_t k = 0; k < im.size(); ++k) v(Eigen::Index(k)) = im.data()[k];
  return v;
}

/// The colour model's data vector of a texture: box-filtered to R x R, RGB in [0, 1], (y, x, c).
/// The builder and AgeProgression both use it, so a face is projected as the training faces were.
inline Eigen::VectorXd agingTextureVector(const Image<std::uint8_t>& t, int R) { return agingFlatten(agingResample(agingRGB(t), R)); }

}  // namespace detail

/// One modelled attribute: its training range, its SVR on the shape (and colour) coefficients
/// and the linear regressors for `--linear`.
struct AgingAttribute {
  std::string name;
  double min = 0, max = 0;                 ///< range of the training values
  SVRModel<double> shapeSvr;               ///< features: standardised shape coefficients
  bool hasColorSvr = false;
  SVRModel<double> colorSvr;               ///< features: standardised colour coefficients
  LinearRegression<double> shapeLinear, colorLinear;
  double range() const { return max - min; }
};

/// A loaded aging model directory (see the file comment for the layout).
class AgingModel {
 public:
  std::string directory;
  bool synthetic = false;
  std::string units, note;
  TriangleMesh<double> templateMesh;          ///< faces and per-vertex UVs of the correspondence
  PCAModel<double> shape;
  bool hasColor = false;
  PCAModel<double> color;
  int colorResolution = 0;
  std::vector<AgingAttribute> attributes;
  bool hasWrinkles = false;
  WrinkleModel wrinkles;
  WrinkleAppearance appearance;
  Image<std::uint8_t> skinDetail;             ///< empty when the model has none
  bool hasSkull = false;                      ///< face from skull parts present ("skull")
  TriangleMesh<double> skullTemplate;
  PCAModel<double> skull;
  Eigen::MatrixXd skullToFace, faceToSkull;   ///< ridge maps between the coefficient spaces
  Eigen::Vector3d viewDirection{0, 0, -1};    ///< render camera looks along this ("view": {"direction"})
  Eigen::Vector3d viewUp{0, 1, 0};            ///< and has this up ("view": {"up"})

  /// Loads `dir`/model.json and every part it names. Throws IOError / ParseError /
  /// InvalidArgument naming the part (its model.json key and file) that is missing or wrong.
  static AgingModel load(const std::string& dir) {
    AgingModel m;
    m.directory = dir;
    if (!std::filesystem::is_directory(dir)) throw IOError(dir, "not an aging model directory (morphage aging build-model)");
    const std::string metaPath = dir + "/model.json";
    if (!std::filesystem::exists(metaPath)) throw IOError(metaPath, "missing: an aging model directory needs model.json");
    const JsonValue meta = readJsonFile(metaPath);
    requireFormatVersion(meta, "morphage-aging-model", {1});
    requireKnownMembers(meta, {"format", "version", "synthetic", "note", "units", "template", "shape", "color", "color_resolution",
                               "coefficients", "attributes", "attribute_values", "wrinkles", "appearance", "view", "skull",
                               "skin_detail"});
    m.synthetic = meta.getBool("synthetic", false);
    m.units = meta.getString("units", "");
    m.note = meta.getString("note", "");
    const auto part = [&](const std::string& key) {
      const JsonValue* v = meta.find(key);
      if (!v) throw ParseError(metaPath, -1, -1, "names no \"" + key + "\" part");
      const std::string p = dir + "/" + v->asString();
      if (!std::filesystem::exists(p)) throw IOError(p, "missing model part \"" + key + "\" (named in " + metaPath + ")");
      return p;
    };
    m.templateMesh = readOBJ<double>(part("template"));
    const Eigen::Index nv = m.templateMesh.vertices.rows();
    if (m.templateMesh.uvs.rows() != nv || m.templateMesh.uvFaces.rows() != 0)
      throw InvalidArgument(part("template") + ": the template needs one texture coordinate per vertex (vt index = v index)");
    m.shape = readStatismoModel<double>(part("shape"), "shape").model;
    if (m.shape.dimension() != 3 * nv)
      throw InvalidArgument(part("shape") + ": shape model has dimension " + std::to_string(m.shape.dimension()) +
                            ", the template has " + std::to_string(nv) + " vertices (expected " + std::to_string(3 * nv) + ")");
    if (meta.find("color")) {
      m.hasColor = true;
      m.color = readStatismoModel<double>(part("color"), "color").model;
      m.colorResolution = int(meta.getDouble("color_resolution", 0));
      if (m.colorResolution < 1 || m.color.dimension() != 3 * Eigen::Index(m.colorResolution) * m.colorResolution)
        throw InvalidArgument(part("color") + ": colour model dimension " + std::to_string(m.color.dimension()) +
                              " does not match color_resolution " + std::to_string(m.colorResolution) + " (3 R^2)");
    }
    // Training coefficients and attribute values, for the linear regressors.
    const JsonValue& coeffs = meta.at("coefficients");
    const auto sub = [&](const JsonValue& obj, const std::string& key, const std::string& what) {
      const std::string p = dir + "/" + obj.at(key).asString();
      if (!std::filesystem::exists(p)) throw IOError(p, "missing model part \"" + what + "\" (named in " + metaPath + ")");
      return p;
    };
    const Eigen::MatrixXd shapeC = readNpyMatrix<double>(sub(coeffs, "shape", "coefficients.shape"));
    Eigen::MatrixXd colorC;
    if (m.hasColor) colorC = readNpyMatrix<double>(sub(coeffs, "color", "coefficients.color"));
    const Eigen::MatrixXd values = readNpyMatrix<double>(part("attribute_values"));
    if (shapeC.cols() != m.shape.numComponents() || shapeC.rows() != values.rows())
      throw InvalidArgument(metaPath + ": shape coefficients are " + std::to_string(shapeC.rows()) + " x " +
                            std::to_string(shapeC.cols()) + ", expected " + std::to_string(values.rows()) + " x " +
                            std::to_string(m.shape.numComponents()));
    if (m.hasColor && (colorC.cols() != m.color.numComponents() || colorC.rows() != values.rows()))
      throw InvalidArgument(metaPath + ": colour coefficients do not match the colour model and the attribute values");
    const JsonValue& attrs = meta.at("attributes");
    if (std::size_t(values.cols()) != attrs.size())
      throw InvalidArgument(metaPath + ": " + std::to_string(attrs.size()) + " attributes but attribute_values has " +
                            std::to_string(values.cols()) + " columns");
    for (std::size_t i = 0; i < attrs.size(); ++i) {
      const JsonValue& a = attrs.at(i);
      AgingAttribute at;
      at.name = a.at("name").asString();
      at.min = a.at("min").asDouble();
      at.max = a.at("max").asDouble();
      if (!(at.max > at.min)) throw InvalidArgument(a.where() + ": attribute \"" + at.name + "\" needs min < max");
      at.shapeSvr = readLibsvmModel<double>(sub(a, "shape_svr", "attributes." + at.name + ".shape_svr"));
      if (at.shapeSvr.dimension() > m.shape.numComponents())
        throw InvalidArgument(sub(a, "shape_svr", "") + ": SVR has " + std::to_string(at.shapeSvr.dimension()) +
                              " features, the shape model " + std::to_string(m.shape.numComponents()) + " components");
      if (m.hasColor && a.find("color_svr")) {
        at.hasColorSvr = true;
        at.colorSvr = readLibsvmModel<double>(sub(a, "color_svr", "attributes." + at.name + ".color_svr"));
      }
      const Eigen::VectorXd y = values.col(Eigen::Index(i));
      at.shapeLinear = LinearRegression<double>::fit(shapeC, y, 1e-3);
      if (m.hasColor) at.colorLinear = LinearRegression<double>::fit(colorC, y, 1e-3);
      m.attributes.push_back(std::move(at));
    }
    if (!m.findAttribute("age")) throw InvalidArgument(metaPath + ": the model has no attribute named \"age\"");
    if (meta.find("wrinkles")) {
      m.hasWrinkles = true;
      m.wrinkles = loadWrinkleModel(part("wrinkles"));
    }
    if (const JsonValue* ap = meta.find("appearance")) m.appearance = WrinkleAppearance::fromJson(*ap);
    if (const JsonValue* view = meta.find("view")) {
      if (const JsonValue* d = view->find("direction")) { const auto v = d->asDoubles(3); m.viewDirection = Eigen::Vector3d(v[0], v[1], v[2]); }
      if (const JsonValue* u = view->find("up")) { const auto v = u->asDoubles(3); m.viewUp = Eigen::Vector3d(v[0], v[1], v[2]); }
      if (!(m.viewDirection.norm() > 0) || !(m.viewDirection.cross(m.viewUp).norm() > 1e-6 * m.viewUp.norm() * m.viewDirection.norm()))
        throw InvalidArgument(view->where() + ": view direction must be non-zero and not parallel to up");
      m.viewDirection.normalize();
    }
    if (const JsonValue* sk = meta.find("skull")) {
      m.hasSkull = true;
      m.skullTemplate = readOBJ<double>(sub(*sk, "template", "skull.template"));
      m.skull = readStatismoModel<double>(sub(*sk, "model", "skull.model"), "skull").model;
      m.skullToFace = readNpyMatrix<double>(sub(*sk, "to_face", "skull.to_face"));
      m.faceToSkull = readNpyMatrix<double>(sub(*sk, "from_face", "skull.from_face"));
      const Eigen::Index ks = m.skull.numComponents(), kf = m.shape.numComponents();
      if (m.skull.dimension() != 3 * m.skullTemplate.vertices.rows() || m.skullToFace.rows() != kf || m.skullToFace.cols() != ks ||
          m.faceToSkull.rows() != ks || m.faceToSkull.cols() != kf)
        throw InvalidArgument(metaPath + ": skull parts disagree: skull model dimension " + std::to_string(m.skull.dimension()) +
                              ", template " + std::to_string(m.skullTemplate.vertices.rows()) + " vertices, maps " +
                              std::to_string(m.skullToFace.rows()) + "x" + std::to_string(m.skullToFace.cols()) + " and " +
                              std::to_string(m.faceToSkull.rows()) + "x" + std::to_string(m.faceToSkull.cols()) +
                              " (expected " + std::to_string(kf) + "x" + std::to_string(ks) + " and " + std::to_string(ks) + "x" +
                              std::to_string(kf) + ")");
    }
    if (meta.find("skin_detail")) m.skinDetail = readImage(part("skin_detail"), 1);
    return m;
  }

  const AgingAttribute* findAttribute(const std::string& name) const {
    for (const auto& a : attributes)
      if (a.name == name) return &a;
    return nullptr;
  }
  const AgingAttribute& attribute(const std::string& name) const {
    if (const AgingAttribute* a = findAttribute(name)) return *a;
    throw InvalidArgument("aging model " + directory + ": no attribute named \"" + name + "\"");
  }
  Eigen::Index numVertices() const { return templateMesh.vertices.rows(); }
};

}  // namespace morphage
