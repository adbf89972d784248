/// \file age_progression.hpp
/// Age progression of a 3D face (thesis 6.1, 6.4): shape and colour aging by attribute fitting,
/// plus wrinkles sampled once for the oldest age and shown as an age-dependent nested subset,
/// drawn into the texture (shading) and into three displacement maps with fine structure,
/// turned into per-channel normal maps (eq. 5.16) and rendered textured and shading-only with
/// the same camera and lights at every age.
///
/// For each target age a:
///  1. shape: alpha_a = argmin of the AttributeFitter energy with age = a and every other
///     attribute held at its value for the input face, plus the identity term (4.2); the SVR
///     models (or the linear ones, `linear`). Attribute residuals are measured in percent of the
///     attribute's training range; when the result misses the age by more than `ageTolerance`
///     years or moves a held attribute by more than `keepTolerance` of its range, the weight of
///     the missed term is raised tenfold and the fit repeated (up to 6 times); a fit that still
///     misses throws NumericalError. The output mesh is the input plus the model change
///     U diag(sigma) (alpha_a - alpha_org), so detail the model cannot represent is kept.
///  2. colour: the same fit on the colour model's coefficients of the (downsampled) texture;
///     the change of the colour instance is upsampled and added to the full-resolution texture.
///  3. wrinkles: RejectionWrinkleSampler::sampleNested for all ages with one seed; the face's
///     count quantile z is a low-discrepancy function of the seed, z = Phi^-1(frac(0.5 + seed
///     (sqrt(5) - 1) / 2)), so consecutive seeds cover the count distribution evenly (a batch of
///     faces has the count model's mean count at every age). Per wrinkle a strength
///     max(0, 1 + sigma z_k) (the thesis's randomness sigma on the wrinkle coefficients).
///  4. maps: the template is rasterised once into an S x S texture (triangle ids,
///     barycentrics); the aged positions and normals are interpolated per age, the
///     displacement D_c (wrinkle/wrinkle_appearance.hpp) applied along the normal and the
///     normal map of each displaced geometry map computed by eq. 5.16; texels without a normal
///     take their nearest defined texel's, so texture filtering at seams sees no zeros.
/// Frames: the input face may come in any frame and units. Before projection it is aligned to the
/// model's mean shape by the least-squares similarity (rotation, uniform scale, translation;
/// Umeyama) over all vertices; the projection, the fits, the maps and the renders happen in the
/// model's frame (so renders do not depend on the input's frame), and every mesh, normal map and
/// displacement map goes back to the input's frame and units. A face that does not fit is
/// refused (ImplausibleFace) unless `force`: an aligned RMS distance to the mean above
/// `maxAlignmentRms` of the mean shape's bounding-box diagonal (a face not in correspondence, or
/// not a face), or a Mahalanobis distance of its standardised shape coefficients above the
/// square root of the chi-square quantile `plausibilityQuantile` with k (the number of
/// components) degrees of freedom (Wilson-Hilferty approximation).
/// Deterministic for a seed at any thread count.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "morphage/aging/aging_model.hpp"
#include "morphage/aging/detail/attribute_targets.hpp"
#include "morphage/capture/geometry_map.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/core/random.hpp"
#include "morphage/fitting/attribute_fitter.hpp"
#include "morphage/geometry/normals.hpp"
#include "morphage/image/image.hpp"
#include "morphage/image/image_quilting.hpp"
#include "morphage/registration/rigid_alignment.hpp"
#include "morphage/render/camera.hpp"
#include "morphage/render/scene_renderer.hpp"
#include "morphage/render/texture_sampler.hpp"
#include "morphage/wrinkle/rejection_wrinkle_sampler.hpp"
#include "morphage/wrinkle/segment_appearance_model.hpp"
#include "morphage/wrinkle/wrinkle_appearance.hpp"

namespace morphage {

/// A face the model cannot age faithfully (see the file comment): the message names the figure
/// and its limit.
class ImplausibleFace : public InvalidArgument {
public:
  using InvalidArgument::InvalidArgument;
};

/// How the input face sits against the model (see the file comment).
struct FaceAlignment {
  SimilarityTransform<double> toModel;  ///< x_model = scale R x_input + t
  double rms = 0;                       ///< RMS vertex distance to the mean after alignment, model units
  double rmsRelative = 0;               ///< rms / the mean shape's bounding-box diagonal
  double rmsLimit = 0;                  ///< the relative limit applied
  double mahalanobis = 0;               ///< norm of the standardised shape coefficients
  double mahalanobisThreshold = 0;      ///< sqrt of the chi-square quantile (k degrees of freedom)
  bool plausible = true;                ///< both within their limits

  /// x_input = R^T (x_model - t) / scale, for every row.
  PointMatrix<double> toInput(const PointMatrix<double>& P) const {
    PointMatrix<double> out(P.rows(), 3);
    const Eigen::Matrix3d Rt = toModel.rotation.transpose();
    for (Eigen::Index i = 0; i < P.rows(); ++i)
      out.row(i) = (Rt * (Eigen::Vector3d(P.row(i).transpose()) - toModel.translation) / toModel.scale).transpose();
    return out;
  }
};

/// One aged face.
struct AgeFrame {
  double target = 0;                        ///< requested age (after clamping)
  double predicted = 0;                     ///< the age SVR on the output shape
  std::map<std::string, double> attributes; ///< every attribute's SVR prediction on the output
  std::map<std::string, double> colorAttributes;  ///< colour-model predictions (when present)
  TriangleMesh<double> mesh;                ///< aged shape in the input's frame and units, template faces and UVs
  Image<std::uint8_t> texture;              ///< S x S RGB, sRGB
  Image<float> displacement;                ///< S x S x 3 (r, g, b), the input's units
  std::array<Image<float>, 3> normals;      ///< S x S x 3 each: the r, g, b object-space normal maps, input frame
  Image<std::uint8_t> render, shading;      ///< renderSize^2 RGB, sRGB
  std::vector<int> wrinkleIds;              ///< indices into the oldest constellation
  double expectedWrinkles = 0;              ///< the count model's mean m(a)
  int fitRounds = 0;                        ///< attribute-fit rounds (weights raised per round)
  double seconds = 0;
  std::map<std::string, double> stageSeconds;  ///< fit, colour, wrinkles, normals, render
};

struct AgeProgressionOptions {
  bool linear = false;            ///< attribute vectors (linear regressors) instead of the SVRs
  bool wrinkles = true;           ///< synthesize wrinkles (needs a wrinkle model)
  bool clampAges = false;         ///< clamp targets outside the training range (warning) instead of failing
  int mapSize = 1024;             ///< S: texture, displacement and normal maps are S x S
  int renderSize = 1024;          ///< renders are renderSize x renderSize
  double sigma = 0.01;            ///< randomness of the wrinkle strengths
  std::uint64_t seed = 0;
  double identityWeight = 0.1;    ///< lambda_id on the standardised coefficients
  double ageTolerance = 0.3;      ///< years
  double keepTolerance = 0.005;   ///< fraction of an attribute's range
  double maxAlignmentRms = 0.05;        ///< refuse above this aligned RMS / diagonal of the mean shape
  double plausibilityQuantile = 0.9999; ///< refuse a Mahalanobis distance above this chi-square quantile
  bool force = false;                   ///< run an implausible face anyway (a warning instead)
  ProgressCallback progress;
  /// When set (not owned): wrinkles are drawn with this learned segment appearance (thesis
  /// 5.5.4-5.5.5, `wrinkles appearance`) instead of the model's parametric groove: its shape
  /// model gives the displacement, its shading ratio multiplies the texture, its coefficients
  /// vary by N(0, sigma) (eq. 5.15; `sigma` above, in the model's standard deviations) from
  /// `seed`, the same for every age so a wrinkle keeps its look as it deepens. It must be
  /// trained in the aging model's texture (UV) layout, at any square size.
  const SegmentAppearanceModel* learnedAppearance = nullptr;
  double learnedBandWidth = 0;  ///< its wrinkle band width, in its texture pixels (appearance.json band_width)
  /// Called with each finished frame, in target order, before the next age starts. It may move
  /// out or clear the frame's big members (maps, mesh): what it leaves is what run() returns,
  /// so a consumer that writes each frame at once keeps memory at one frame's worth.
  std::function<void(AgeFrame&)> onFrame;

  void validate() const {
    if (mapSize < 16 || mapSize > 8192) throw InvalidArgument("AgeProgression: map size must be in 16..8192, got " + std::to_string(mapSize));
    if (renderSize < 16 || renderSize > 8192)
      throw InvalidArgument("AgeProgression: render size must be in 16..8192, got " + std::to_string(renderSize));
    if (!(sigma >= 0 && sigma <= 1)) throw InvalidArgument("AgeProgression: sigma must be in [0, 1], got " + std::to_string(sigma));
    if (!(identityWeight >= 0 && std::isfinite(identityWeight))) throw InvalidArgument("AgeProgression: identity weight must be >= 0");
    if (!(ageTolerance > 0 && keepTolerance > 0)) throw InvalidArgument("AgeProgression: tolerances must be > 0");
    if (!(maxAlignmentRms > 0 && maxAlignmentRms <= 1))
      throw InvalidArgument("AgeProgression: the alignment limit must be in (0, 1], got " + std::to_string(maxAlignmentRms));
    if (!(plausibilityQuantile > 0.5 && plausibilityQuantile < 1))
      throw InvalidArgument("AgeProgression: the plausibility quantile must be in (0.5, 1), got " + std::to_string(plausibilityQuantile));
    if (learnedAppearance) {
      if (learnedAppearance->textureWidth() != learnedAppearance->textureHeight())
        throw InvalidArgument("AgeProgression: the learned appearance was trained on " + std::to_string(learnedAppearance->textureWidth()) +
                              " x " + std::to_string(learnedAppearance->textureHeight()) + " textures; the maps are square");
      if (!(learnedBandWidth > 0 && learnedBandWidth < double(learnedAppearance->textureWidth())))
        throw InvalidArgument("AgeProgression: the learned appearance's band width must be in (0, texture width), got " +
                              std::to_string(learnedBandWidth));
    }
  }
};


/// The whole progression.
struct AgeProgressionResult {
  double startAge = 0;
  bool startAgeEstimated = false;
  std::map<std::string, double> startAttributes;  ///< SVR predictions on the input face
  std::vector<AgeFrame> frames;                   ///< in the order of the targets
  std::vector<std::string> warnings;
  int sampledWrinkles = 0;                        ///< size of the oldest constellation
  FaceAlignment alignment;                        ///< the input's frame against the model's
};

/// Age progression with a loaded AgingModel (see the file comment).
class AgeProgression {
 public:
  AgeProgression(const AgingModel& model, AgeProgressionOptions options) : model_(model), opt_(std::move(options)) {
    opt_.validate();
  }

  /// Checks a face and target ages without doing the work (for all-or-nothing commands).
  /// Returns the targets as they will be used (clamped under clampAges) and fills warnings.
  /// `alignment`, when given, receives alignFace(face).
  std::vector<double> checkInputs(const TriangleMesh<double>& face, const std::vector<double>& targets,
                                  std::vector<std::string>* warnings = nullptr, FaceAlignment* alignment = nullptr) const {
    const FaceAlignment fa = alignFace(face);
    if (alignment) *alignment = fa;
    if (!fa.plausible) {
      std::string why;
      if (fa.rmsRelative > fa.rmsLimit)
        why = "after the best similarity alignment its vertices lie " + fmt(100 * fa.rmsRelative) + "% of the mean face's diagonal from the mean (RMS; limit " +
              fmt(100 * fa.rmsLimit) + "%): it is not in correspondence with the template (register it first, morphage nicp)";
      else
        why = "its shape coefficients lie at Mahalanobis distance " + fmt(fa.mahalanobis) + " from the mean (limit " + fmt(fa.mahalanobisThreshold) +
              ", the chi-square " + fmt(opt_.plausibilityQuantile) + " quantile with " + std::to_string(model_.shape.numComponents()) +
              " degrees of freedom): the model cannot represent this face";
      if (!opt_.force) throw ImplausibleFace("face does not fit the model: " + why + " (--force runs it anyway)");
      if (warnings) warnings->push_back("forced: " + why);
    }
    if (targets.empty()) throw InvalidArgument("no target ages");
    const AgingAttribute& age = model_.attribute("age");
    std::vector<double> out;
    for (double a : targets) {
      if (!std::isfinite(a)) throw InvalidArgument("target age is not finite");
      if (a < age.min || a > age.max) {
        if (!opt_.clampAges)
          throw InvalidArgument("target age " + fmt(a) + " is outside the model's training range [" + fmt(age.min) + ", " +
                                fmt(age.max) + "] (--clamp-ages clamps with a warning)");
        const double c = std::clamp(a, age.min, age.max);
        if (warnings) warnings->push_back("target age " + fmt(a) + " clamped to " + fmt(c));
        a = c;
      }
      out.push_back(a);
    }
    if (opt_.wrinkles && !model_.hasWrinkles) throw InvalidArgument("the model has no wrinkle model (use --no-wrinkles)");
    return out;
  }

  /// The similarity that maps `face` (in the model's correspondence, any frame and units) onto
  /// the model's mean shape, with its residual and the face's Mahalanobis distance.
  FaceAlignment alignFace(const TriangleMesh<double>& face) const {
    const Eigen::Index nv = model_.numVertices();
    if (face.vertices.rows() != nv)
      throw InvalidArgument("face has " + std::to_string(face.vertices.rows()) + " vertices, the model's template has " +
                            std::to_string(nv) + ": register the face onto the template first (morphage nicp)");
    requireFinite(face.vertices, "face vertices");
    const PointMatrix<double> mean = unflatten(model_.shape.mean().template cast<double>());
    FaceAlignment fa;
    fa.toModel = umeyamaTransform<double>(face.vertices, mean, true);
    if (!(fa.toModel.scale > 0) || !std::isfinite(fa.toModel.scale))
      throw ImplausibleFace("face: its vertices do not span a shape (all at one point?)");
    const PointMatrix<double> aligned = fa.toModel.apply(face.vertices);
    Eigen::AlignedBox3d box;
    for (Eigen::Index i = 0; i < nv; ++i) box.extend(Eigen::Vector3d(mean.row(i).transpose()));
    fa.rms = std::sqrt((aligned - mean).rowwise().squaredNorm().mean());
    fa.rmsRelative = fa.rms / std::max(box.diagonal().norm(), 1e-300);
    fa.rmsLimit = opt_.maxAlignmentRms;
    fa.mahalanobis = model_.shape.mahalanobisDistance(flatten(aligned));
    const double k = double(std::max<Eigen::Index>(1, model_.shape.numComponents()));
    const double z = inverseNormal(opt_.plausibilityQuantile), h = 2.0 / (9.0 * k);
    fa.mahalanobisThreshold = std::sqrt(k * std::pow(std::max(0.0, 1.0 - h + z * std::sqrt(h)), 3.0));
    fa.plausible = fa.rmsRelative <= fa.rmsLimit && fa.mahalanobis <= fa.mahalanobisThreshold;
    return fa;
  }

  /// The S x S start texture (sRGB) the progression ages: `texture` (in the template's UV
  /// layout) resampled, or the model's mean texture when none is given.
  Image<std::uint8_t> startTexture(const Image<std::uint8_t>* texture) const { return toBytes(baseTexture(texture, opt_.mapSize)); }

  /// The camera of the renders (the model's view direction and up), framed on `box` (model frame).
  Camera viewCamera(const Eigen::AlignedBox3d& box) const {
    const int R = opt_.renderSize;
    return Camera::lookAt(-model_.viewDirection, Eigen::Vector3d::Zero(), model_.viewUp, 25.0, R, R).fitToBox(box, model_.viewDirection, 0.04);
  }

  /// Renders any mesh given in the model's frame (a scan moved there by FaceAlignment::toModel)
  /// with the renders' lights: with `texture` (sRGB, in the mesh's UVs) when given, else its
  /// vertex colours (sRGB in [0, 1]) when it has them, else grey; its own vertex normals.
  Image<std::uint8_t> renderMesh(const TriangleMesh<double>& mesh, const Image<std::uint8_t>* texture, const Camera& cam) const {
    RenderSurface surf;
    std::optional<TextureSampler> albedo;
    if (texture && !texture->empty()) {
      if (!mesh.hasUVs()) throw InvalidArgument("AgeProgression::renderMesh: a texture needs the mesh's UVs");
      albedo.emplace(TextureSampler::fromImage(texture->view(), true));
      surf.texture = &*albedo;
      surf.uvs = mesh.uvs;
      surf.uvFaces = mesh.uvFaces;
    } else if (mesh.colors.rows() == mesh.vertices.rows() && mesh.colors.rows() > 0) {
      surf.vertexColors.resize(mesh.colors.rows(), 3);
      for (Eigen::Index i = 0; i < mesh.colors.rows(); ++i)
        for (int c = 0; c < 3; ++c) surf.vertexColors(i, c) = srgbToLinear(std::clamp(float(mesh.colors(i, c)), 0.0f, 1.0f));
    }
    Image<std::uint8_t> render;
    renderSurface(mesh.vertices, mesh.faces, surf, cam, render, nullptr);
    return render;
  }

  /// Ages `face` (in the model's correspondence, in any frame) with an optional texture in the template's UV
  /// domain (8-bit, 1, 3 or 4 channels) from `startAge` (estimated when empty) to `targets`.
  AgeProgressionResult run(const TriangleMesh<double>& face, const Image<std::uint8_t>* texture,
                           std::optional<double> startAge, const std::vector<double>& targetsIn) const {
    AgeProgressionResult res;
    const std::vector<double> targets = checkInputs(face, targetsIn, &res.warnings, &res.alignment);
    const int S = opt_.mapSize;
    const std::size_t nAges = targets.size(), stagesPerAge = 4;
    const std::size_t totalStages = 2 + nAges * stagesPerAge;
    std::size_t stage = 0;
    const auto step = [&](const std::string& what) { reportProgress(opt_.progress, what, stage++, totalStages); };
    step("prepare");

    const Eigen::Index nv = model_.numVertices();
    const FaceAlignment& fa = res.alignment;  // from checkInputs
    const Eigen::VectorXd x0 = flatten(fa.toModel.apply(face.vertices));  // in the model's frame
    const Eigen::VectorXd alphaOrg = model_.shape.coefficients(x0);
    for (const auto& a : model_.attributes) res.startAttributes[a.name] = predictShape(a, alphaOrg);
    if (startAge) {
      if (!std::isfinite(*startAge) || *startAge < 0 || *startAge > 150) throw InvalidArgument("start age must be in [0, 150]");
      res.startAge = *startAge;
    } else {
      res.startAge = res.startAttributes.at("age");
      res.startAgeEstimated = true;
    }

    // Texture at S x S (float sRGB in [0, 1]) and the colour model's coefficients.
    Image<float> tex0 = baseTexture(texture, S);
    Eigen::VectorXd betaOrg;
    // The colour model's own texture vector (as the builder made it) of the input texture.
    if (model_.hasColor)
      betaOrg = model_.color.coefficients(texture && !texture->empty() ? detail::agingTextureVector(*texture, model_.colorResolution)
                                                                       : flattenImage(resample(tex0, model_.colorResolution)));

    // Rasterise the template once.
    GeometryMapOptions gmo;
    gmo.barycentrics = true;
    TriangleMesh<double> flat = model_.templateMesh;
    const GeometryMap<float> gm = computeGeometryMap<float>(flat, S, S, gmo);
    if (gm.coveredTexels == 0) throw InvalidArgument("the template's UVs cover no texel of a " + std::to_string(S) + "^2 map");
    const std::vector<std::int32_t> fill = nearestDefined(gm.mask);

    // Wrinkles for all ages at once (nested), then scaled from the wrinkle model's texture to S.
    std::vector<std::vector<BezierBand<double>>> curves(nAges);
    std::vector<double> strengths;
    std::vector<int> counts(nAges, 0);
    if (opt_.wrinkles) {
      const WrinkleModel& wm = model_.wrinkles;
      RejectionWrinkleSampler sampler(wm.occurrence, wm.maps, wm.count);
      const double z = countQuantile(opt_.seed);
      const auto prog = sampler.sampleNested(targets, opt_.seed, z);
      res.sampledWrinkles = int(prog.oldest.wrinkles.size());
      if (!prog.oldest.report.reachedCount)  // counts below the count model's draw: say so
        res.warnings.push_back("the wrinkle sampler placed " + std::to_string(prog.oldest.report.accepted) + " of " +
                               std::to_string(prog.oldest.report.requested) + " wrinkles for the oldest age (the occurrence map is crowded)");
      Random rng(opt_.seed ^ 0x9e3779b97f4a7c15ULL);
      for (int k = 0; k < res.sampledWrinkles; ++k) strengths.push_back(std::max(0.0, 1.0 + opt_.sigma * rng.normal()));
      const double sx = double(S) / wm.maps.width, sy = double(S) / wm.maps.height;
      for (std::size_t i = 0; i < nAges; ++i) {
        counts[i] = prog.counts[i];
        for (const auto& c : prog.curves[i]) {
          typename BezierBand<double>::Points cp = c.controlPoints();
          for (auto& p : cp) p = Eigen::Vector2d(p.x() * sx, p.y() * sy);
          curves[i].emplace_back(cp, c.width() * sx);
        }
      }
    }
    Image<float> detail = skinDetail(S);
    step("wrinkles");

    // The same camera for every age, framed on the input face.
    Eigen::AlignedBox3d box;
    for (Eigen::Index i = 0; i < nv; ++i) box.extend(Eigen::Vector3d(x0.segment<3>(3 * i)));
    const Camera cam = viewCamera(box);

    const AgingAttribute& ageAttr = model_.attribute("age");
    for (std::size_t i = 0; i < nAges; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const double a = targets[i];
      AgeFrame fr;
      auto lap = t0;
      const auto stageDone = [&](const char* name) {
        const auto now = std::chrono::steady_clock::now();
        fr.stageSeconds[name] = std::chrono::duration<double>(now - lap).count();
        lap = now;
      };
      fr.target = a;
      const std::string tag = "age " + fmt(a);
      step(tag + ": attribute fit");
      // 1. shape
      int rounds = 0;
      const Eigen::VectorXd alpha = fitCoefficients(false, alphaOrg, a, rounds);
      fr.fitRounds = rounds;
      const Eigen::VectorXd x = x0 + model_.shape.instance(alpha) - model_.shape.instance(alphaOrg);
      fr.mesh = model_.templateMesh;
      fr.mesh.vertices = unflatten(x);
      fr.mesh.normals.resize(0, 3);
      fr.mesh.colors.resize(0, 3);
      fr.mesh.textureFile.clear();
      for (const auto& at : model_.attributes) fr.attributes[at.name] = predictShape(at, alpha);
      fr.predicted = fr.attributes.at(ageAttr.name);
      stageDone("shape");
      // 2. colour
      Image<float> tex = tex0;
      if (model_.hasColor) {
        int cr = 0;
        const Eigen::VectorXd beta = fitCoefficients(true, betaOrg, a, cr);
        for (const auto& at : model_.attributes)
          if (at.hasColorSvr) fr.colorAttributes[at.name] = double(at.colorSvr.predict(beta));
        const Eigen::VectorXd dc = model_.color.instance(beta) - model_.color.instance(betaOrg);
        const Image<float> delta = resample(unflattenImage(dc, model_.colorResolution), S);
        float* T = tex.data();
        const float* Dd = delta.data();
        for (std::size_t k = 0; k < tex.size(); ++k) T[k] = std::clamp(T[k] + Dd[k], 0.0f, 1.0f);
      }
      stageDone("colour");
      // 3. wrinkles into the maps
      step(tag + ": maps");
      fr.expectedWrinkles = opt_.wrinkles ? model_.wrinkles.count.mean(a) : 0.0;
      for (int k = 0; k < counts[i]; ++k) fr.wrinkleIds.push_back(k);
      std::vector<double> str(strengths.begin(), strengths.begin() + counts[i]);
      WrinkleLayers layers;
      if (opt_.learnedAppearance) {
        layers = drawLearned(curves[i], a, S, tex);
      } else {
        layers = model_.appearance.draw(curves[i], str, a, S);
        const float dark = float(model_.appearance.darkening);
        float* T = tex.data();
        const float* G = layers.groove.data();
        for (std::size_t k = 0; k < std::size_t(S) * std::size_t(S); ++k)
          for (int c = 0; c < 3; ++c) T[3 * k + std::size_t(c)] *= 1.0f - dark * G[k] * (c == 0 ? 0.85f : 1.0f);
      }
      model_.appearance.addDetail(layers.displacement, detail, a);
      fr.texture = toBytes(tex);
      fr.displacement = layers.displacement;
      stageDone("wrinkles");
      fr.normals = displacedNormals(gm, fill, fr.mesh, layers.displacement, S);
      stageDone("normals");
      // 4. renders
      step(tag + ": render");
      renderFrame(fr, tex, cam);
      toInputFrame(fr, fa);
      stageDone("render");
      fr.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (opt_.onFrame) opt_.onFrame(fr);
      res.frames.push_back(std::move(fr));
    }
    reportProgress(opt_.progress, "done", totalStages, totalStages);
    return res;
  }

  /// z = Phi^-1(frac(0.5 + seed * 0.618...)): the count quantile of the face with this seed.
  static double countQuantile(std::uint64_t seed) {
    const double g = 0.6180339887498949;
    const double u = std::fmod(0.5 + std::fmod(double(seed % 1000000007ULL) * g, 1.0), 1.0);
    return inverseNormal(std::clamp(u, 1e-9, 1 - 1e-9));
  }

  /// Acklam's rational approximation of the standard normal quantile (|error| < 1.2e-9).
  static double inverseNormal(double p) {
    static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                               1.383577518672690e+02, -3.066479806614716e+01, 2.506628277459239e+00};
    static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                               6.680131188771972e+01, -1.328068155288572e+01};
    static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                               -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00};
    static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00};
    const double lo = 0.02425;
    if (p < lo) {
      const double q = std::sqrt(-2 * std::log(p));
      return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
             ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    }
    if (p > 1 - lo) return -inverseNormal(1 - p);
    const double q = p - 0.5, r = q * q;
    return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
           (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }

 private:
  /// The learned appearance's maps for `bands` (S x S texture pixels) at age a: the displacement
  /// (3 channels; a one-channel model's copied to all three), and `tex` multiplied by the shading
  /// ratio (likewise). The groove layer stays empty: shading comes from the ratio.
  WrinkleLayers drawLearned(const std::vector<BezierBand<double>>& bands, double a, int S, Image<float>& tex) const {
    const SegmentAppearanceModel& L = *opt_.learnedAppearance;
    const double width = opt_.learnedBandWidth * double(S) / double(L.textureWidth());
    std::vector<BezierBand<double>> curves;
    curves.reserve(bands.size());
    for (const auto& b : bands) curves.emplace_back(b.controlPoints(), width);
    const SegmentAppearanceModel::Maps maps = L.synthesize(curves, a, opt_.sigma, opt_.seed, std::size_t(S), std::size_t(S));
    WrinkleLayers out;
    out.displacement = Image<float>(std::size_t(S), std::size_t(S), 3);
    const std::size_t n = std::size_t(S) * std::size_t(S), cd = maps.displacement.channels(), cs = maps.shading.channels();
    float* D = out.displacement.data();
    float* T = tex.data();
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t c = 0; c < 3; ++c) {
        D[3 * k + c] = maps.displacement.data()[cd * k + std::min(c, cd - 1)];
        T[3 * k + c] = std::clamp(T[3 * k + c] * maps.shading.data()[cs * k + std::min(c, cs - 1)], 0.0f, 1.0f);
      }
    return out;
  }

  static std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
  }

  double predictShape(const AgingAttribute& a, const Eigen::VectorXd& alpha) const {
    return double(a.shapeSvr.predict(alpha));
  }

  /// The attribute fit of step 1 (shape) or 2 (colour): age set, the others held at their
  /// value for `org` (attribute models of that space only), with the weight escalation.
  Eigen::VectorXd fitCoefficients(bool color, const Eigen::VectorXd& org, double age, int& rounds) const {
    std::vector<detail::AgingFitTerm> terms;
    bool hasAge = false;
    for (const auto& at : model_.attributes) {
      if (color && !opt_.linear && !at.hasColorSvr) continue;  // no colour SVR for it: not modelled in colour
      detail::AgingFitTerm t;
      t.name = at.name;
      t.range = at.range();
      if (opt_.linear) t.linear = color ? &at.colorLinear : &at.shapeLinear;
      else t.svr = color ? &at.colorSvr : &at.shapeSvr;
      const bool isAge = at.name == "age";
      hasAge = hasAge || isAge;
      t.target = isAge ? age : t.value(org);
      t.tolerance = isAge ? opt_.ageTolerance : opt_.keepTolerance * at.range();
      terms.push_back(t);
    }
    rounds = 0;
    if (!hasAge) return org;  // nothing models age here (e.g. no colour SVR for age)
    return detail::agingFitAttributes(terms, org, org, opt_.identityWeight, {},
                                      std::string(color ? "colour" : "shape") + " attribute fit for age " + fmt(age), rounds);
  }

  // PointMatrix is row-major: its data is the model's x0 y0 z0 x1 ... vector.
  static Eigen::VectorXd flatten(const PointMatrix<double>& V) { return Eigen::Map<const Eigen::VectorXd>(V.data(), V.size()); }
  static PointMatrix<double> unflatten(const Eigen::VectorXd& x) {
    return Eigen::Map<const PointMatrix<double>>(x.data(), x.size() / 3, 3);
  }
  static Eigen::VectorXd flattenImage(const Image<float>& im) { return detail::agingFlatten(im); }
  static Image<float> resample(const Image<float>& in, int N) { return detail::agingResample(in, N); }
  static Image<float> unflattenImage(const Eigen::VectorXd& v, int R) {
    Image<float> im{std::size_t(R), std::size_t(R), 3};
    for (std::size_t k = 0; k < im.size(); ++k) im.data()[k] = float(v(Eigen::Index(k)));
    return im;
  }

  /// The input texture as S x S float RGB, or the colour model's mean, or a flat skin tone.
  Image<float> baseTexture(const Image<std::uint8_t>* texture, int S) const {
    if (texture && !texture->empty()) return resample(detail::agingRGB(*texture), S);
    if (model_.hasColor) {
      Image<float> m = unflattenImage(model_.color.mean(), model_.colorResolution);
      Image<float> up = resample(m, S);
      for (std::size_t k = 0; k < up.size(); ++k) up.data()[k] = std::clamp(up.data()[k], 0.0f, 1.0f);
      return up;
    }
    Image<float> flat{std::size_t(S), std::size_t(S), 3};
    const float tone[3] = {0.80f, 0.62f, 0.52f};
    for (std::size_t k = 0; k < flat.size(); ++k) flat.data()[k] = tone[k % 3];
    return flat;
  }

  /// Fine structure: the model's skin patch quilted to (at most) 256^2, mirror-tiled to S,
  /// normalised to zero mean and unit maximum deviation. Same for every age and seed-driven.
  Image<float> skinDetail(int S) const {
    if (model_.skinDetail.empty()) return {};
    const std::size_t Q = std::size_t(std::min(S, 256));
    ImageQuiltingOptions qo;
    qo.seed = opt_.seed + 1;
    qo.patchSize = std::min<std::size_t>(32, std::max<std::size_t>(8, model_.skinDetail.width() / 4));
    qo.overlap = std::max<std::size_t>(2, qo.patchSize / 4);
    Image<float> patch(model_.skinDetail.width(), model_.skinDetail.height(), 1);
    for (std::size_t k = 0; k < patch.size(); ++k) patch.data()[k] = float(model_.skinDetail.data()[k]);
    const Image<float> q = imageQuilting(patch, Q, Q, qo);
    double mean = 0;
    for (std::size_t k = 0; k < q.size(); ++k) mean += q.data()[k];
    mean /= double(q.size());
    double dev = 1e-9;
    for (std::size_t k = 0; k < q.size(); ++k) dev = std::max(dev, std::abs(q.data()[k] - mean));
    Image<float> out{std::size_t(S), std::size_t(S), 1};
    parallel_for<int>(0, S, [&](int y) {
      std::size_t yy = std::size_t(y) % (2 * Q);
      if (yy >= Q) yy = 2 * Q - 1 - yy;
      for (int x = 0; x < S; ++x) {
        std::size_t xx = std::size_t(x) % (2 * Q);
        if (xx >= Q) xx = 2 * Q - 1 - xx;
        out(std::size_t(x), std::size_t(y)) = float((q(xx, yy) - mean) / dev);
      }
    });
    return out;
  }

  static Image<std::uint8_t> toBytes(const Image<float>& im) {
    Image<std::uint8_t> out(im.width(), im.height(), im.channels());
    for (std::size_t k = 0; k < im.size(); ++k)
      out.data()[k] = std::uint8_t(255.0f * std::clamp(im.data()[k], 0.0f, 1.0f) + 0.5f);
    return out;
  }

  /// For every texel the nearest (4-neighbour flood order) texel with mask != 0, itself where
  /// set, -1 when the mask is empty. Deterministic: a breadth-first sweep in texel order.
  static std::vector<std::int32_t> nearestDefined(const Image<std::uint8_t>& mask) {
    const std::size_t W = mask.width(), H = mask.height(), n = W * H;
    std::vector<std::int32_t> src(n, -1);
    std::vector<std::int32_t> queue;
    queue.reserve(n);
    for (std::size_t t = 0; t < n; ++t)
      if (mask.data()[t]) {
        src[t] = std::int32_t(t);
        queue.push_back(std::int32_t(t));
      }
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const std::size_t t = std::size_t(queue[q]), x = t % W, y = t / W;
      const std::size_t nb[4] = {x > 0 ? t - 1 : n, x + 1 < W ? t + 1 : n, y > 0 ? t - W : n, y + 1 < H ? t + W : n};
      for (std::size_t u : nb)
        if (u < n && src[u] < 0) {
          src[u] = src[t];
          queue.push_back(std::int32_t(u));
        }
    }
    return src;
  }

  /// Normal maps (r, g, b) of the aged positions displaced along the aged normals, eq. 5.16,
  /// one channel's displacement at a time. Texels without a normal take their nearest defined
  /// texel's (`fill`, from nearestDefined of the geometry map's mask), else the interpolated
  /// vertex normal, so filtering across UV seams never meets zeros.
  static std::array<Image<float>, 3> displacedNormals(const GeometryMap<float>& gm, const std::vector<std::int32_t>& fill,
                                                      const TriangleMesh<double>& mesh, const Image<float>& D, int S) {
    const PointMatrix<double> N = vertexNormals(mesh);
    const auto& F = mesh.faces;
    const std::size_t SS = std::size_t(S) * std::size_t(S);
    // Aged position and unit normal per covered texel.
    Image<float> pos{std::size_t(S), std::size_t(S), 3};
    Image<float> base{std::size_t(S), std::size_t(S), 3};
    parallel_for<int>(0, S, [&](int y) {
      for (int x = 0; x < S; ++x) {
        const std::int32_t f = gm.triangleIds(std::size_t(x), std::size_t(y));
        if (f < 0) continue;
        Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
        for (int k = 0; k < 3; ++k) {
          const double b = gm.barycentrics(std::size_t(x), std::size_t(y), std::size_t(k));
          p += b * mesh.vertices.row(F(f, k)).transpose();
          n += b * N.row(F(f, k)).transpose();
        }
        const double len = n.norm();
        if (len > 0) n /= len;
        for (int j = 0; j < 3; ++j) {
          pos(std::size_t(x), std::size_t(y), std::size_t(j)) = float(p(j));
          base(std::size_t(x), std::size_t(y), std::size_t(j)) = float(n(j));
        }
      }
    });
    std::array<Image<float>, 3> maps;
    Image<float> P{std::size_t(S), std::size_t(S), 3};
    for (int c = 0; c < 3; ++c) {
      const float* p0 = pos.data();
      const float* n0 = base.data();
      parallel_for<std::size_t>(0, SS, [&](std::size_t t) {
        const float d = D.data()[3 * t + std::size_t(c)];
        for (std::size_t j = 0; j < 3; ++j) P.data()[3 * t + j] = p0[3 * t + j] + d * n0[3 * t + j];
      }, std::size_t(1) << 14);
      MaskedMap<float> nm = normalMapFromGeometry(P, gm.mask);
      float* V = nm.values.data();
      const std::uint8_t* M = nm.mask.data();
      parallel_for<std::size_t>(0, SS, [&](std::size_t t) {
        if (M[t]) return;
        const std::int32_t s = fill[t];
        float* v = V + 3 * t;
        if (s >= 0 && M[std::size_t(s)]) {
          for (std::size_t j = 0; j < 3; ++j) v[j] = V[3 * std::size_t(s) + j];
        } else {
          const float* n = n0 + 3 * (s >= 0 ? std::size_t(s) : t);
          const bool ok = n[0] != 0 || n[1] != 0 || n[2] != 0;
          v[0] = ok ? n[0] : 0.0f;
          v[1] = ok ? n[1] : 0.0f;
          v[2] = ok ? n[2] : 1.0f;
        }
      }, std::size_t(4096));
      maps[std::size_t(c)] = std::move(nm.values);
    }
    return maps;
  }

  /// The mesh, the object-space normal maps and the displacement (a length) back in the input's
  /// frame and units.
  static void toInputFrame(AgeFrame& fr, const FaceAlignment& fa) {
    fr.mesh.vertices = fa.toInput(fr.mesh.vertices);
    const Eigen::Matrix3f Rt = fa.toModel.rotation.transpose().cast<float>();
    for (auto& n : fr.normals)
      parallel_for<std::size_t>(0, n.size() / 3, [&](std::size_t t) {
        Eigen::Map<Eigen::Vector3f> v(n.data() + 3 * t);
        v = Rt * Eigen::Vector3f(v);
      });
    const float inv = float(1.0 / fa.toModel.scale);
    for (float& d : fr.displacement.pixels()) d *= inv;
  }

  void renderFrame(AgeFrame& fr, const Image<float>& tex, const Camera& cam) const {
    const int S = opt_.mapSize;
    // Linear albedo (from the 8-bit texture that is written: a 256-entry sRGB table instead of
    // a pow per texel) and the three normal maps as samplers.
    (void)tex;
    const TextureSampler albedo = TextureSampler::fromImage(fr.texture.view(), true);
    std::vector<TextureSampler> nmaps;
    for (int c = 0; c < 3; ++c) nmaps.emplace_back(fr.normals[std::size_t(c)].data(), std::size_t(S), std::size_t(S), 3);
    RenderSurface surf;
    surf.uvs = fr.mesh.uvs;
    for (const auto& n : nmaps) surf.normalMaps.push_back(&n);
    surf.texture = &albedo;
    renderSurface(fr.mesh.vertices, fr.mesh.faces, surf, cam, fr.render, &fr.shading);
  }

  /// The model's scene: key light from the upper left (grazing enough to show grooves), a weak
  /// fill, ambient; directions relative to the view so any model orientation is lit alike.
  /// Textured and shading-only pictures (grey albedo, same normals, lights and shadows) from one
  /// pass, 2 x 2 samples where a pixel straddles a silhouette.
  void renderSurface(const PointMatrix<double>& V, const TriangleMatrix& F, const RenderSurface& surf, const Camera& cam,
                     Image<std::uint8_t>& render, Image<std::uint8_t>* shading) const {
    RenderScene scene;
    const Eigen::Vector3d back = -model_.viewDirection, up = model_.viewUp.normalized();
    const Eigen::Vector3d right = model_.viewDirection.cross(up).normalized();
    scene.lights.push_back(Light::directional(-0.55 * right + 0.65 * up + 0.75 * back, 1.05f));
    scene.lights.back().size = 3.0;
    scene.lights.push_back(Light::directional(0.8 * right + 0.1 * up + 0.6 * back, 0.28f));
    scene.lights.back().size = 8.0;
    scene.ambient = Eigen::Vector3f(0.07f, 0.07f, 0.075f);
    scene.background = Eigen::Vector3f(0.02f, 0.02f, 0.025f);
    scene.material.specular = 0.10f;
    scene.material.roughness = 0.35f;
    SceneRenderOptions ro;
    ro.shadows = ShadowMode::ShadowMap;
    ro.supersample = 2;
    ro.supersampleEdgesOnly = true;
    ro.shadingImage = shading != nullptr;
    ro.shadingAlbedo = Eigen::Vector3f(0.62f, 0.62f, 0.62f);
    const auto toSrgb = [](const Image<float>& c) {
      Image<std::uint8_t> out(c.width(), c.height(), 3);
      parallel_for<std::size_t>(0, c.size(), [&](std::size_t k) {
        out.data()[k] = std::uint8_t(255.0f * linearToSrgb(c.data()[k]) + 0.5f);
      }, std::size_t(1) << 14);
      return out;
    };
    SceneRenderer renderer(V, F, surf, scene, ro);
    SceneRenderResult out;
    renderer.render(cam, out);
    render = toSrgb(out.color);
    if (shading) *shading = toSrgb(out.shading);
  }

  const AgingModel& model_;
  AgeProgressionOptions opt_;
};

}  // namespace morphage
