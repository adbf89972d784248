/// \file aging_model_builder.hpp
/// Trains an aging model directory (aging/aging_model.hpp) from a population folder:
///
///   population.json  {"template": "template.obj", "attributes": "attributes.csv",
///                     "curves": "curves.json" (optional), "skin_detail": "skin.png" (optional),
///                     "synthetic": false, "generator": "...",
///                     "faces": [{"id": "p000", "mesh": "meshes/p000.obj",
///                                "texture": "textures/p000.png" (optional)}, ...]}
///   attributes.csv   header "id,<name>,<name>...", one row per face, numbers; must have "age"
///
/// Meshes must be registered onto the template (same vertex count and order, rigidly aligned,
/// e.g. by `morphage nicp`); textures in the template's UV domain. Steps: shape PCA
/// (components up to `varianceFraction` of the variance), colour PCA of the textures at
/// `colorResolution`^2 (when every face has one), per attribute a nu-SVR on the standardised
/// shape coefficients (and for age on the colour coefficients) with C and gamma chosen by 5-fold
/// cross-validation, the wrinkle model from the curves (when given), default appearance
/// parameters scaled to the template's size, and with "skull_template" and a "skull" per face
/// (meshes in one skull correspondence) a skull PCA with ridge maps skull <-> face coefficients
/// for face from skull (4.2.3, 6.2). The directory is written as a unit.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "morphage/aging/aging_model.hpp"
#include "morphage/core/atomic_file.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/io/image_io.hpp"
#include "morphage/io/json.hpp"
#include "morphage/io/npy.hpp"
#include "morphage/io/obj.hpp"
#include "morphage/learn/grid_search.hpp"
#include "morphage/learn/libsvm_format.hpp"
#include "morphage/learn/nu_svr.hpp"
#include "morphage/model/io/statismo_hdf5.hpp"
#include "morphage/model/pca_model.hpp"
#include "morphage/model/ridge_map.hpp"
#include "morphage/registration/rigid_alignment.hpp"
#include "morphage/wrinkle/io/labeled_curves_json.hpp"
#include "morphage/wrinkle/io/wrinkle_model_io.hpp"
#include "morphage/wrinkle/wrinkle_appearance.hpp"
#include "morphage/wrinkle/wrinkle_model.hpp"

namespace morphage {

/// Settings of buildAgingModel.
struct AgingModelBuildOptions {
  double varianceFraction = 0.995;  ///< shape and colour PCA: keep this fraction of the variance
  int colorResolution = 128;        ///< colour model texture side
  int wrinkleResolution = 512;      ///< curves are rescaled to this texture side for the wrinkle model
  int wrinkleAngles = 18;           ///< A of the occurrence map
  double wrinkleSigmaS = 8.0, wrinkleSigmaPhi = 1.5;
  std::uint64_t seed = 1;           ///< cross-validation folds
  ProgressCallback progress;
};

/// What was built (for the command's summary).
struct AgingModelBuildReport {
  std::size_t faces = 0, vertices = 0;
  long shapeComponents = 0, colorComponents = 0;
  std::map<std::string, double> cvCorrelation;  ///< squared correlation of the chosen SVR per attribute
  std::size_t curves = 0;
  bool synthetic = false;
  long skullComponents = 0;  ///< 0: no skulls in the population
};

namespace detail {

/// attributes.csv: id -> values, in the header's column order.
inline std::map<std::string, std::vector<double>> readAttributeCsv(const std::string& path, std::vector<std::string>& names) {
  std::ifstream in(path);
  if (!in) throw IOError(path, "cannot open the attributes CSV");
  std::string line;
  if (!std::getline(in, line)) throw ParseError(path, 1, -1, "empty file, expected a header id,<attribute>,...");
  const auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string tok;
    while (std::getline(ss, tok, ',')) {
      while (!tok.empty() && (tok.back() == '\r' || tok.back() == ' ')) tok.pop_back();
      while (!tok.empty() && tok.front() == ' ') tok.erase(tok.begin());
      out.push_back(tok);
    }
    return out;
  };
  const std::vector<std::string> head = split(line);
  if (head.size() < 2 || head[0] != "id") throw ParseError(path, 1, -1, "header must start with id and name at least one attribute");
  names.assign(head.begin() + 1, head.end());
  std::map<std::string, std::vector<double>> rows;
  int ln = 1;
  while (std::getline(in, line)) {
    ++ln;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> f = split(line);
    if (f.size() != head.size())
      throw ParseError(path, ln, -1, std::to_string(f.size()) + " fields, the header has " + std::to_string(head.size()));
    std::vector<double> v;
    for (std::size_t i = 1; i < f.size(); ++i) {
      char* end = nullptr;
      const double d = std::strtod(f[i].c_str(), &end);
      if (f[i].empty() || end != f[i].c_str() + f[i].size() || !std::isfinite(d))
        throw ParseError(path, ln, -1, "'" + f[i] + "' (" + head[i] + ") is not a number");
      v.push_back(d);
    }
    if (!rows.emplace(f[0], v).second) throw ParseError(path, ln, -1, "id '" + f[0] + "' appears twice");
  }
  return rows;
}

/// nu-SVR with C and gamma chosen by 5-fold cross-validation.
/// Generalised Procrustes analysis of the rows of X (one face per row, x y z per vertex): each
/// face is aligned by the least-squares similarity (Umeyama, with scale) onto the mean, the
/// mean recomputed, `iterations` times; the mean is held in the frame and size of the faces'
/// plain average, so the model stays in the population's units. AgeProgression aligns a face
/// to the model's mean the same way, so training and use see faces in one frame.
inline std::vector<SimilarityTransform<double>> agingProcrustesAlign(Eigen::MatrixXd& X, int iterations = 4) {
  using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  const Eigen::Index n = X.rows(), nv = X.cols() / 3;
  const auto face = [&](Eigen::Index i) {  // X is column-major: copy the row out first
    const Eigen::RowVectorXd r = X.row(i);
    return Rows3(Eigen::Map<const Rows3>(r.data(), nv, 3));
  };
  const auto put = [&](Eigen::Index i, const Rows3& P) { X.row(i) = Eigen::Map<const Eigen::RowVectorXd>(P.data(), 3 * nv); };
  const auto meanOf = [&] {
    const Eigen::RowVectorXd m = X.colwise().mean();
    return Rows3(Eigen::Map<const Rows3>(m.data(), nv, 3));
  };
  std::vector<SimilarityTransform<double>> total(static_cast<std::size_t>(n));
  const Rows3 reference = meanOf();
  for (int it = 0; it < iterations; ++it) {
    const Rows3 mean = meanOf();
    std::vector<SimilarityTransform<double>> step(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) step[std::size_t(i)] = umeyamaTransform<double>(face(i), mean, true);
    for (Eigen::Index i = 0; i < n; ++i) put(i, step[std::size_t(i)].apply(face(i)));
    // Hold the mean where the plain average was (GPA alone lets it drift and shrink).
    const SimilarityTransform<double> back = umeyamaTransform<double>(meanOf(), reference, true);
    for (Eigen::Index i = 0; i < n; ++i) {
      put(i, back.apply(face(i)));
      total[std::size_t(i)] = back.compose(step[std::size_t(i)].compose(total[std::size_t(i)]));
    }
  }
  return total;
}

/// Applies each row's transform to the rows of Y (a second surface of the same faces: skulls).
inline void agingApplyTransforms(Eigen::MatrixXd& Y, const std::vector<SimilarityTransform<double>>& T) {
  using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  const Eigen::Index nv = Y.cols() / 3;
  for (Eigen::Index i = 0; i < Y.rows(); ++i) {
    const Eigen::RowVectorXd r = Y.row(i);
    const Rows3 P = T[std::size_t(i)].apply(Rows3(Eigen::Map<const Rows3>(r.data(), nv, 3)));
    Y.row(i) = Eigen::Map<const Eigen::RowVectorXd>(P.data(), 3 * nv);
  }
}

inline SVRModel<double> agingTrainSvr(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, std::uint64_t seed, double& r2) {
  // gamma around 1 / (2 d): standardised coefficients have unit variance per feature.
  const double g0 = std::log2(1.0 / (2.0 * double(X.cols())));
  std::vector<double> lg, lc = {0, 2, 4, 6, 8, 10};
  for (double d = -4; d <= 2; d += 1) lg.push_back(g0 + d);
  const int folds = int(std::min<Eigen::Index>(5, X.rows()));
  const GridSearchResult gs = gridSearchNuSVR(X, y, lc, lg, {0.5}, folds, seed);
  const GridCell& best = gs.cells[gs.best];
  r2 = best.squaredCorrelation;
  NuSVRParams p;
  p.C = best.C;
  p.gamma = best.gamma;
  p.nu = best.nu;
  return trainNuSVR(X, y, p);
}

}  // namespace detail

/// Trains the model from `populationDir` and writes it to `outDir` as a unit (see the file comment).
inline AgingModelBuildReport buildAgingModel(const std::string& populationDir, const std::string& outDir,
                                             const AgingModelBuildOptions& opt = {}) {
  namespace fs = std::filesystem;
  AgingModelBuildReport rep;
  const std::string popPath = populationDir + "/population.json";
  if (!fs::exists(popPath)) throw IOError(popPath, "missing: a population folder needs population.json");
  const JsonValue pop = readJsonFile(popPath);
  if (!pop.isObject()) throw ParseError(popPath, 1, -1, "expected a JSON object");
  requireKnownMembers(pop, {"format", "version", "synthetic", "generator", "seed", "note", "units", "template", "skull_template",
                            "texture_size", "attributes", "curves", "skin_detail", "faces", "demo_face"});
  if (pop.find("format") || pop.find("version")) {
    if (!pop.find("format")) throw ParseError(popPath, pop.at("version").line(), -1, "has a \"version\" but no \"format\" (\"morphage-population\")");
    requireFormatVersion(pop, "morphage-population", {1});
  }
  const auto file = [&](const JsonValue& obj, const std::string& key) {
    const JsonValue* v = obj.find(key);
    if (!v) throw ParseError(popPath, -1, -1, obj.where() + " names no \"" + key + "\"");
    const std::string p = populationDir + "/" + v->asString();
    if (!fs::exists(p)) throw IOError(p, "missing (named by " + popPath + " \"" + key + "\")");
    return p;
  };
  if (opt.colorResolution < 4 || opt.colorResolution > 1024) throw InvalidArgument("colour resolution must be in 4..1024");
  rep.synthetic = pop.getBool("synthetic", false);
  const std::size_t steps = 6;
  reportProgress(opt.progress, "read population", 0, steps);
  TriangleMesh<double> tmpl = readOBJ<double>(file(pop, "template"));
  const Eigen::Index nv = tmpl.vertices.rows();
  if (tmpl.uvs.rows() != nv || tmpl.uvFaces.rows() != 0)
    throw InvalidArgument(file(pop, "template") + ": the template needs one texture coordinate per vertex (vt index = v index)");
  std::vector<std::string> names;
  const auto attrs = detail::readAttributeCsv(file(pop, "attributes"), names);
  if (std::find(names.begin(), names.end(), "age") == names.end())
    throw InvalidArgument(file(pop, "attributes") + ": no \"age\" column");
  const JsonValue& faces = pop.at("faces");
  const std::size_t N = faces.size();
  if (N < 5) throw InvalidArgument(popPath + ": need at least 5 faces, got " + std::to_string(N));
  Eigen::MatrixXd X(Eigen::Index(N), 3 * nv), Y(Eigen::Index(N), Eigen::Index(names.size()));
  bool allTextures = true, allSkulls = pop.find("skull_template") != nullptr;
  for (std::size_t i = 0; i < N; ++i) allTextures = allTextures && faces.at(i).find("texture");
  for (std::size_t i = 0; i < N; ++i) allSkulls = allSkulls && faces.at(i).find("skull");
  TriangleMesh<double> skullTmpl;
  Eigen::MatrixXd K;  // skulls, one per row
  if (allSkulls) {
    skullTmpl = readOBJ<double>(file(pop, "skull_template"));
    K.resize(Eigen::Index(N), 3 * skullTmpl.vertices.rows());
  }
  Eigen::MatrixXd T;
  if (allTextures) T.resize(Eigen::Index(N), 3 * opt.colorResolution * opt.colorResolution);
  std::map<std::string, std::size_t> seenIds;
  for (std::size_t i = 0; i < N; ++i) {
    const JsonValue& f = faces.at(i);
    requireKnownMembers(f, {"id", "mesh", "texture", "skull"});
    const std::string id = f.at("id").asString();
    if (!seenIds.emplace(id, i).second)
      throw ParseError(popPath, f.line(), -1, "faces[" + std::to_string(i) + "] repeats the id '" + id + "' of faces[" +
                                                  std::to_string(seenIds[id]) + "]: every face needs its own id");
    const std::string mp = file(f, "mesh");
    const TriangleMesh<double> m = readOBJ<double>(mp);
    if (m.vertices.rows() != nv)
      throw InvalidArgument(mp + ": " + std::to_string(m.vertices.rows()) + " vertices, the template has " + std::to_string(nv) +
                            " (meshes must be registered onto the template)");
    requireFinite(m.vertices, mp);
    for (Eigen::Index v = 0; v < nv; ++v)
      for (int c = 0; c < 3; ++c) X(Eigen::Index(i), 3 * v + c) = m.vertices(v, c);
    const auto row = attrs.find(id);
    if (row == attrs.end()) throw InvalidArgument(file(pop, "attributes") + ": no row for face '" + id + "'");
    for (std::size_t a = 0; a < names.size(); ++a) Y(Eigen::Index(i), Eigen::Index(a)) = row->second[a];
    if (allSkulls) {
      const std::string sp = file(f, "skull");
      const TriangleMesh<double> k = readOBJ<double>(sp);
      if (k.vertices.rows() != skullTmpl.vertices.rows())
        throw InvalidArgument(sp + ": " + std::to_string(k.vertices.rows()) + " vertices, the skull template has " +
                              std::to_string(skullTmpl.vertices.rows()));
      requireFinite(k.vertices, sp);
      for (Eigen::Index v = 0; v < k.vertices.rows(); ++v)
        for (int c = 0; c < 3; ++c) K(Eigen::Index(i), 3 * v + c) = k.vertices(v, c);
    }
    if (allTextures) T.row(Eigen::Index(i)) = detail::agingTextureVector(readImage(file(f, "texture"), 3), opt.colorResolution).transpose();
    reportProgress(opt.progress, "read population", 0, steps);
  }
  rep.faces = N;
  rep.vertices = std::size_t(nv);
  // An attribute that never varies gives no direction to age along (its regressor would be a
  // constant): refuse it rather than build a model that silently cannot change it.
  for (std::size_t a = 0; a < names.size(); ++a) {
    const auto col = Y.col(Eigen::Index(a));
    if (!(col.maxCoeff() > col.minCoeff()))
      throw InvalidArgument(file(pop, "attributes") + ": the attribute \"" + names[a] + "\" is " + std::to_string(col.minCoeff()) +
                            " for all " + std::to_string(N) + " faces; an aging model needs values that vary");
    requireFinite(col, file(pop, "attributes") + " column " + names[a]);
  }

  reportProgress(opt.progress, "shape model", 1, steps);
  PCABuildOptions po;
  po.varianceFraction = opt.varianceFraction;
  // The frame AgeProgression aligns faces into; each skull moves with its face.
  const std::vector<SimilarityTransform<double>> toModelFrame = detail::agingProcrustesAlign(X);
  if (allSkulls) detail::agingApplyTransforms(K, toModelFrame);
  const PCAModel<double> shape = PCAModel<double>::build(X, po);
  const Eigen::MatrixXd SC = shape.coefficientsOfRows(X);
  rep.shapeComponents = long(shape.numComponents());
  PCAModel<double> color;
  Eigen::MatrixXd CC;
  if (allTextures) {
    reportProgress(opt.progress, "colour model", 2, steps);
    color = PCAModel<double>::build(T, po);
    CC = color.coefficientsOfRows(T);
    rep.colorComponents = long(color.numComponents());
  }
  // Face from skull (4.2.3, 6.2): skull PCA and ridge maps between the coefficient spaces.
  PCAModel<double> skull;
  RidgeMap<double> skullToFace, faceToSkull;
  if (allSkulls) {
    skull = PCAModel<double>::build(K, po);
    const Eigen::MatrixXd A = skull.coefficientsOfRows(K).transpose(), B = SC.transpose();
    skullToFace = RidgeMap<double>::fitAuto(A, B);
    faceToSkull = RidgeMap<double>::fitAuto(B, A);
    rep.skullComponents = long(skull.numComponents());
  }
  reportProgress(opt.progress, "attribute SVRs", 3, steps);
  std::vector<SVRModel<double>> shapeSvr, colorSvr;
  for (std::size_t a = 0; a < names.size(); ++a) {
    double r2 = 0;
    shapeSvr.push_back(detail::agingTrainSvr(SC, Y.col(Eigen::Index(a)), opt.seed, r2));
    rep.cvCorrelation[names[a]] = r2;
    if (allTextures && names[a] == "age") {
      double r2c = 0;
      colorSvr.push_back(detail::agingTrainSvr(CC, Y.col(Eigen::Index(a)), opt.seed, r2c));
      rep.cvCorrelation["color_age"] = r2c;
    }
  }
  reportProgress(opt.progress, "wrinkle model", 4, steps);
  bool hasWrinkles = false;
  WrinkleModel wm;
  if (pop.find("curves")) {
    LabeledCurveSet set = readLabeledCurves(file(pop, "curves"));
    const double sx = double(opt.wrinkleResolution) / set.width, sy = double(opt.wrinkleResolution) / set.height;
    set.width = set.height = opt.wrinkleResolution;
    for (auto& f : set.faces)
      for (auto& w : f.wrinkles)
        for (auto& p : w.controlPoints) p = Eigen::Vector2d(p.x() * sx, p.y() * sy);
    rep.curves = set.numWrinkles();
    if (rep.curves > 0) {
      WrinkleModel::Options wo;
      wo.angles = opt.wrinkleAngles;
      wo.sigmaS = opt.wrinkleSigmaS;
      wo.sigmaPhi = opt.wrinkleSigmaPhi;
      wm = WrinkleModel::train(set, wo);
      hasWrinkles = true;
    }
  }
  Image<std::uint8_t> skin;
  if (pop.find("skin_detail")) skin = readImage(file(pop, "skin_detail"), 1);

  // Appearance defaults scaled to the template (a 20 cm face: 0.5 mm grooves).
  Eigen::AlignedBox3d box;
  for (Eigen::Index v = 0; v < nv; ++v) box.extend(Eigen::Vector3d(tmpl.vertices.row(v).transpose()));
  WrinkleAppearance app;
  const double diag = box.diagonal().norm();
  app.depth = 0.006 * diag;
  app.detailDepth = 0.06 * app.depth;

  reportProgress(opt.progress, "write", 5, steps);
  writeDirectoryFiles(outDir, [&](const std::string& dir) {
    fs::create_directories(dir + "/svr");
    JsonValue meta = JsonValue::object();
    meta.set("format", "morphage-aging-model");
    meta.set("version", 1);
    meta.set("synthetic", rep.synthetic);
    meta.set("note", rep.synthetic ? "SYNTHETIC: built from generated faces (" + pop.getString("generator", "") + "), not measured data"
                                   : pop.getString("note", ""));
    meta.set("units", pop.getString("units", ""));
    TriangleMesh<double> t = tmpl;
    t.textureFile.clear();
    writeOBJ(dir + "/template.obj", t);
    meta.set("template", "template.obj");
    StatismoModel<double> sm;
    sm.model = shape;
    sm.points = tmpl.vertices;
    sm.cells = tmpl.faces.cast<std::int32_t>();
    writeStatismoModel(dir + "/shape.h5", sm, "shape");
    meta.set("shape", "shape.h5");
    JsonValue coeffs = JsonValue::object();
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> SCr = SC;
    writeNpy(dir + "/shape_coefficients.npy", SCr.data(), {std::size_t(SCr.rows()), std::size_t(SCr.cols())});
    coeffs.set("shape", "shape_coefficients.npy");
    if (allTextures) {
      StatismoModel<double> cm;
      cm.model = color;
      writeStatismoModel(dir + "/color.h5", cm, "color");
      meta.set("color", "color.h5");
      meta.set("color_resolution", opt.colorResolution);
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> CCr = CC;
      writeNpy(dir + "/color_coefficients.npy", CCr.data(), {std::size_t(CCr.rows()), std::size_t(CCr.cols())});
      coeffs.set("color", "color_coefficients.npy");
    }
    meta.set("coefficients", coeffs);
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Yr = Y;
    writeNpy(dir + "/attributes.npy", Yr.data(), {std::size_t(Yr.rows()), std::size_t(Yr.cols())});
    meta.set("attribute_values", "attributes.npy");
    JsonValue alist = JsonValue::array();
    std::size_t ci = 0;
    for (std::size_t a = 0; a < names.size(); ++a) {
      JsonValue e = JsonValue::object();
      e.set("name", names[a]);
      e.set("min", Y.col(Eigen::Index(a)).minCoeff());
      e.set("max", Y.col(Eigen::Index(a)).maxCoeff());
      writeLibsvmModel(dir + "/svr/shape_" + names[a] + ".model", shapeSvr[a]);
      e.set("shape_svr", "svr/shape_" + names[a] + ".model");
      e.set("cv_squared_correlation", rep.cvCorrelation[names[a]]);
      if (allTextures && names[a] == "age") {
        writeLibsvmModel(dir + "/svr/color_" + names[a] + ".model", colorSvr[ci++]);
        e.set("color_svr", "svr/color_" + names[a] + ".model");
      }
      alist.push_back(e);
    }
    meta.set("attributes", alist);
    if (hasWrinkles) {
      JsonValue extra = JsonValue::object();
      extra.set("synthetic", rep.synthetic);
      saveWrinkleModel(dir + "/wrinkles", wm, extra);
      meta.set("wrinkles", "wrinkles");
    }
    if (allSkulls) {
      TriangleMesh<double> st = skullTmpl;
      st.textureFile.clear();
      writeOBJ(dir + "/skull_template.obj", st);
      StatismoModel<double> km;
      km.model = skull;
      km.points = skullTmpl.vertices;
      km.cells = skullTmpl.faces.cast<std::int32_t>();
      writeStatismoModel(dir + "/skull.h5", km, "skull");
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> s2f = skullToFace.matrix(), f2s = faceToSkull.matrix();
      writeNpy(dir + "/skull_to_face.npy", s2f.data(), {std::size_t(s2f.rows()), std::size_t(s2f.cols())});
      writeNpy(dir + "/face_to_skull.npy", f2s.data(), {std::size_t(f2s.rows()), std::size_t(f2s.cols())});
      JsonValue sk = JsonValue::object();
      sk.set("template", "skull_template.obj");
      sk.set("model", "skull.h5");
      sk.set("to_face", "skull_to_face.npy");
      sk.set("from_face", "face_to_skull.npy");
      sk.set("note", rep.synthetic ? "SYNTHETIC bone-surface proxy, not real skulls" : "");
      meta.set("skull", sk);
    }
    meta.set("appearance", app.toJson());
    if (!skin.empty()) {
      writePNG(dir + "/skin_detail.png", skin.view());
      meta.set("skin_detail", "skin_detail.png");
    }
    writeJsonFile(dir + "/model.json", meta);
  });
  reportProgress(opt.progress, "write", steps, steps);
  return rep;
}

}  // namespace morphage
