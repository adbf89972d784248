// AgeProgression end to end on a small population built here with known age and weight effects
// (canonical face template): age reached by the SVR within tolerance, held attributes kept,
// nested wrinkle sets, the count model's mean over seeds, determinism across thread counts,
// renders that change where the face ages, and every bad input rejected before any work.
#include <morphage/aging/age_progression.hpp>
#include <morphage/aging/aging_model_builder.hpp>
#include <morphage/synth/synthetic_curves.hpp>
#include <morphage/wrinkle/io/labeled_curves_json.hpp>

#if defined(_OPENMP)
#include <omp.h>
#endif

#include <numeric>
#include <algorithm>
#include <functional>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "support/aging_population.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using namespace morphage_test;
namespace fs = std::filesystem;

namespace {

const AgingModel& agingTestModel() {
  static const AgingModel model = [] {
    const std::string pop = writeAgingPopulation(dataPath("canonical_face.obj"), tmpPath("aging_pop"), 40);
    AgingModelBuildOptions o;
    o.colorResolution = 16;
    o.wrinkleResolution = 128;
    o.wrinkleAngles = 12;
    o.wrinkleSigmaS = 4;
    buildAgingModel(pop, tmpPath("aging_model"), o);
    return AgingModel::load(tmpPath("aging_model"));
  }();
  return model;
}

AgeProgressionOptions agingSmallOptions() {
  AgeProgressionOptions o;
  o.mapSize = 128;
  o.renderSize = 64;
  o.seed = 5;
  return o;
}

}  // namespace

TEST_CASE("buildAgingModel writes a loadable model directory", "[aging]") {
  const AgingModel& m = agingTestModel();
  CHECK(m.synthetic);
  CHECK(m.numVertices() == 468);
  CHECK(m.shape.numComponents() >= 3);
  CHECK(m.hasColor);
  CHECK(m.colorResolution == 16);
  REQUIRE(m.hasWrinkles);
  CHECK(m.wrinkles.maps.width == 128);
  CHECK_FALSE(m.skinDetail.empty());
  const AgingAttribute& age = m.attribute("age");
  CHECK(age.min == Approx(20 + 65.0 * 0.5 / 40));
  CHECK(age.max == Approx(20 + 65.0 * 39.5 / 40));
  CHECK(age.hasColorSvr);
  CHECK(m.findAttribute("weight"));
  CHECK_FALSE(m.findAttribute("height"));
  CHECK(m.appearance.depth > 0);
  // The age SVR explains the training ages (the effect is strong and smooth).
  const Eigen::MatrixXd C = readNpyMatrix<double>(tmpPath("aging_model/shape_coefficients.npy"));
  const Eigen::MatrixXd Y = readNpyMatrix<double>(tmpPath("aging_model/attributes.npy"));
  double err = 0;
  for (Eigen::Index i = 0; i < C.rows(); ++i) err += std::abs(double(age.shapeSvr.predict(C.row(i).transpose())) - Y(i, 0));
  CHECK(err / double(C.rows()) < 3.0);
}

TEST_CASE("AgeProgression reaches the target ages, keeps weight and nests the wrinkles", "[aging]") {
  const AgingModel& m = agingTestModel();
  const TriangleMesh<double> face = readOBJ<double>(tmpPath("aging_pop/meshes/p005.obj"));
  const AgeProgression job(m, agingSmallOptions());
  const std::vector<double> targets = {45, 60, 75};
  const AgeProgressionResult r = job.run(face, nullptr, std::nullopt, targets);
  REQUIRE(r.frames.size() == 3);
  CHECK(r.startAgeEstimated);
  const double wRange = m.attribute("weight").range();
  for (std::size_t i = 0; i < 3; ++i) {
    const AgeFrame& f = r.frames[i];
    CHECK(f.target == targets[i]);
    // "predicted" is the age SVR on the output shape: project it again, independently (in the
    // model's frame: the output mesh is in the input's).
    const PointMatrix<double> inModel = r.alignment.toModel.apply(f.mesh.vertices);
    Eigen::VectorXd x(3 * face.vertices.rows());
    for (Eigen::Index v = 0; v < face.vertices.rows(); ++v)
      for (int c = 0; c < 3; ++c) x(3 * v + c) = inModel(v, c);
    const Eigen::VectorXd a = m.shape.coefficients(x);
    CHECK(double(m.attribute("age").shapeSvr.predict(a)) == Approx(f.predicted).margin(1e-6));
    CHECK(std::abs(f.predicted - targets[i]) <= 0.3 + 1e-9);
    CHECK(std::abs(double(m.attribute("weight").shapeSvr.predict(a)) - r.startAttributes.at("weight")) <= 0.005 * wRange + 1e-9);
    CHECK(f.texture.width() == 128);
    CHECK(f.displacement.channels() == 3);
    for (const auto& nm : f.normals) CHECK((nm.width() == 128 && nm.channels() == 3));
    CHECK(f.render.width() == 64);
    CHECK(f.expectedWrinkles == Approx(m.wrinkles.count.mean(targets[i])));
    if (i > 0) {
      // Nested: every id of the younger age is present later; counts never decrease.
      const auto& prev = r.frames[i - 1].wrinkleIds;
      CHECK(f.wrinkleIds.size() >= prev.size());
      for (int id : prev) CHECK(std::find(f.wrinkleIds.begin(), f.wrinkleIds.end(), id) != f.wrinkleIds.end());
      // Successive renders differ.
      long diff = 0;
      for (std::size_t k = 0; k < f.render.size(); ++k) diff += std::abs(int(f.render.data()[k]) - int(r.frames[i - 1].render.data()[k]));
      CHECK(diff > 0);
    }
  }
  // The output keeps what the model cannot represent: output - input lies in the model's span
  // (in the model's frame).
  const Eigen::Index n = face.vertices.rows();
  const PointMatrix<double> outM = r.alignment.toModel.apply(r.frames[2].mesh.vertices), inM = r.alignment.toModel.apply(face.vertices);
  Eigen::VectorXd d(3 * n);
  for (Eigen::Index v = 0; v < n; ++v)
    for (int c = 0; c < 3; ++c) d(3 * v + c) = outM(v, c) - inM(v, c);
  const Eigen::VectorXd inSpan = m.shape.basis() * (m.shape.basis().transpose() * d);
  CHECK((d - inSpan).norm() <= 1e-8 * (1 + d.norm()));
  CHECK(d.norm() > 0.1);  // and it moved
}

TEST_CASE("AgeProgression: successive renders change locally, not by a global brightness shift", "[aging]") {
  // The shading-only renders show the shape and wrinkle changes alone: they must be local. This
  // test population also darkens the whole texture with age (a uniform tone change, by
  // construction), so its textured renders carry a global part by design: for them the test
  // only asks that they differ. (On the demo model, whose colour effects are local, 77-86 % of
  // the textured change between successive ages lies in the 20 % most-changed pixels: measured,
  // docs/aging.md.)
  const AgingModel& m = agingTestModel();
  const TriangleMesh<double> face = readOBJ<double>(tmpPath("aging_pop/meshes/p012.obj"));
  const Image<std::uint8_t> tex = readImage(tmpPath("aging_pop/textures/p012.png"));
  AgeProgressionOptions o = agingSmallOptions();
  o.mapSize = 256;
  o.renderSize = 160;
  const AgeProgressionResult r = AgeProgression(m, o).run(face, &tex, 30.0, {45, 60, 75});
  for (std::size_t i = 1; i < r.frames.size(); ++i)
    for (int shadingOnly = 0; shadingOnly < 2; ++shadingOnly) {
      const Image<std::uint8_t>& a = shadingOnly ? r.frames[i - 1].shading : r.frames[i - 1].render;
      const Image<std::uint8_t>& b = shadingOnly ? r.frames[i].shading : r.frames[i].render;
      // Per-pixel change (sum over channels) on pixels that show the face in either render.
      std::vector<double> change;
      for (std::size_t y = 0; y < a.height(); ++y)
        for (std::size_t x = 0; x < a.width(); ++x) {
          int d = 0, lum = 0;
          for (std::size_t c = 0; c < 3; ++c) {
            d += int(b(x, y, c)) - int(a(x, y, c));
            lum += int(a(x, y, c)) + int(b(x, y, c));
          }
          if (lum >= 6 * 12) change.push_back(double(d));  // not background in both
        }
      REQUIRE(change.size() > 1000);
      double signedSum = 0;
      for (double& d : change) {
        signedSum += d;
        d = std::abs(d);
      }
      std::sort(change.begin(), change.end(), std::greater<double>());
      const double total = std::accumulate(change.begin(), change.end(), 0.0);
      const double top = std::accumulate(change.begin(), change.begin() + std::ptrdiff_t(change.size() / 5), 0.0);
      INFO("ages " << r.frames[i - 1].target << " -> " << r.frames[i].target << (shadingOnly ? " shading" : " textured")
                   << ": top 20% of pixels hold " << top / total << " of the change, mean signed / mean abs "
                   << signedSum / total);
      CHECK(total / double(change.size()) > 0.5);  // the renders really differ
      if (!shadingOnly) continue;
      CHECK(top / total > 0.6);                  // concentrated (a uniform shift gives 0.2)
      CHECK(std::abs(signedSum) / total < 0.5);  // not one global brightening or darkening
    }
}

TEST_CASE("AgeProgression is deterministic for a seed at any thread count", "[aging]") {
  const AgingModel& m = agingTestModel();
  const TriangleMesh<double> face = readOBJ<double>(tmpPath("aging_pop/meshes/p010.obj"));
  const Image<std::uint8_t> tex = readImage(tmpPath("aging_pop/textures/p010.png"));
  const auto runWith = [&](int threads) {
#if defined(_OPENMP)
    const int before = omp_get_max_threads();
    omp_set_num_threads(threads);
#else
    (void)threads;
#endif
    const AgeProgression job(m, agingSmallOptions());
    AgeProgressionResult r = job.run(face, &tex, 35.0, {50, 70});
#if defined(_OPENMP)
    omp_set_num_threads(before);
#endif
    return r;
  };
  const AgeProgressionResult a = runWith(1), b = runWith(2);
  CHECK_FALSE(a.startAgeEstimated);
  CHECK(a.startAge == 35.0);
  for (std::size_t i = 0; i < 2; ++i) {
    CHECK(a.frames[i].mesh.vertices == b.frames[i].mesh.vertices);
    CHECK(std::equal(a.frames[i].texture.data(), a.frames[i].texture.data() + a.frames[i].texture.size(), b.frames[i].texture.data()));
    CHECK(std::equal(a.frames[i].render.data(), a.frames[i].render.data() + a.frames[i].render.size(), b.frames[i].render.data()));
    CHECK(std::equal(a.frames[i].shading.data(), a.frames[i].shading.data() + a.frames[i].shading.size(), b.frames[i].shading.data()));
    for (std::size_t c = 0; c < 3; ++c)
      CHECK(std::equal(a.frames[i].normals[c].data(), a.frames[i].normals[c].data() + a.frames[i].normals[c].size(),
                       b.frames[i].normals[c].data()));
    CHECK(a.frames[i].wrinkleIds == b.frames[i].wrinkleIds);
  }
  // Another seed draws other wrinkles.
  AgeProgressionOptions o = agingSmallOptions();
  o.seed = 6;
  const AgeProgressionResult c = AgeProgression(m, o).run(face, &tex, 35.0, {50, 70});
  bool same = c.frames[1].wrinkleIds.size() == a.frames[1].wrinkleIds.size();
  for (std::size_t k = 0; same && k < c.frames[1].texture.size(); ++k) same = c.frames[1].texture.data()[k] == a.frames[1].texture.data()[k];
  CHECK_FALSE(same);
}

TEST_CASE("AgeProgression: the mean wrinkle count over 50 seeds is the count model's mean", "[aging]") {
  const AgingModel& m = agingTestModel();
  const WrinkleModel& wm = m.wrinkles;
  const RejectionWrinkleSampler sampler(wm.occurrence, wm.maps, wm.count);
  const std::vector<double> ages = {50, 65, 80};
  std::vector<double> sum(ages.size(), 0.0);
  for (std::uint64_t seed = 100; seed < 150; ++seed) {
    const auto p = sampler.sampleNested(ages, seed, AgeProgression::countQuantile(seed));
    for (std::size_t i = 0; i < ages.size(); ++i) {
      sum[i] += p.counts[i];
      if (i) CHECK(p.counts[i] >= p.counts[i - 1]);
    }
  }
  for (std::size_t i = 0; i < ages.size(); ++i) {
    INFO("age " << ages[i] << ": mean count " << sum[i] / 50 << ", model " << wm.count.mean(ages[i]));
    CHECK(std::abs(sum[i] / 50 - wm.count.mean(ages[i])) <= 0.05 * wm.count.mean(ages[i]));
  }
  // The quantiles of 50 consecutive seeds are spread over N(0, 1).
  double mean = 0, var = 0;
  for (std::uint64_t s = 0; s < 50; ++s) mean += AgeProgression::countQuantile(s) / 50;
  for (std::uint64_t s = 0; s < 50; ++s) var += std::pow(AgeProgression::countQuantile(s) - mean, 2) / 49;
  CHECK(std::abs(mean) < 0.05);
  CHECK(var == Approx(1.0).margin(0.1));
  CHECK(AgeProgression::inverseNormal(0.975) == Approx(1.959964).epsilon(1e-6));
  CHECK(AgeProgression::inverseNormal(0.01) == Approx(-2.326348).epsilon(1e-6));
}

TEST_CASE("AgeProgression and AgingModel reject bad input by name", "[aging]") {
  const AgingModel& m = agingTestModel();
  TriangleMesh<double> face = readOBJ<double>(tmpPath("aging_pop/meshes/p001.obj"));
  const AgeProgression job(m, agingSmallOptions());
  TriangleMesh<double> small = face;
  small.vertices.conservativeResize(100, 3);
  CHECK_THROWS_WITH(job.checkInputs(small, {50}), Catch::Contains("100 vertices") && Catch::Contains("468"));
  CHECK_THROWS_WITH(job.checkInputs(face, {95}), Catch::Contains("outside the model's training range"));
  CHECK_THROWS_WITH(job.checkInputs(face, {}), Catch::Contains("no target ages"));
  AgeProgressionOptions clamp = agingSmallOptions();
  clamp.clampAges = true;
  std::vector<std::string> warnings;
  const auto used = AgeProgression(m, clamp).checkInputs(face, {95, 50}, &warnings);
  CHECK(used[0] == Approx(m.attribute("age").max));
  CHECK(used[1] == 50);
  REQUIRE(warnings.size() == 1);
  CHECK_THAT(warnings[0], Catch::Contains("clamped"));
  // A fit that cannot reach its target fails loudly instead of returning the unchanged face.
  AgeProgressionOptions stiff = agingSmallOptions();
  stiff.identityWeight = 1e12;
  stiff.wrinkles = false;
  CHECK_THROWS_WITH(AgeProgression(m, stiff).run(face, nullptr, std::nullopt, {75}),
                    Catch::Contains("did not converge") && Catch::Contains("age"));
  // The age tolerance is honoured away from its default too.
  AgeProgressionOptions tight = agingSmallOptions();
  tight.ageTolerance = 0.02;
  tight.keepTolerance = 0.001;
  tight.wrinkles = false;
  const AgeProgressionResult tr = AgeProgression(m, tight).run(face, nullptr, std::nullopt, {40, 80});
  for (const auto& f : tr.frames) {
    CHECK(std::abs(f.predicted - f.target) <= 0.02 + 1e-12);
    CHECK(std::abs(f.attributes.at("weight") - tr.startAttributes.at("weight")) <= 0.001 * m.attribute("weight").range() + 1e-12);
  }
  AgeProgressionOptions bad = agingSmallOptions();
  bad.mapSize = 4;
  CHECK_THROWS_AS(AgeProgression(m, bad), InvalidArgument);
  // A missing part is named.
  const std::string copy = tmpPath("aging_model_broken");
  fs::remove_all(copy);
  fs::copy(tmpPath("aging_model"), copy, fs::copy_options::recursive);
  fs::remove(copy + "/shape.h5");
  CHECK_THROWS_WITH(AgingModel::load(copy), Catch::Contains("shape") && Catch::Contains("missing"));
  fs::remove(copy + "/model.json");
  CHECK_THROWS_WITH(AgingModel::load(copy), Catch::Contains("model.json"));
  CHECK_THROWS_AS(AgingModel::load(tmpPath("no_such_model")), IOError);
  // The builder names the mesh that does not match the template.
  const std::string pop = writeAgingPopulation(dataPath("canonical_face.obj"), tmpPath("aging_pop_bad"), 6);
  TriangleMesh<double> cut = readOBJ<double>(pop + "/meshes/p002.obj");
  cut.vertices.conservativeResize(400, 3);
  cut.faces.resize(0, 3);
  cut.uvs.resize(0, 2);
  writeOBJ(pop + "/meshes/p002.obj", cut);
  CHECK_THROWS_WITH(buildAgingModel(pop, tmpPath("aging_model_bad")), Catch::Contains("p002.obj") && Catch::Contains("400 vertices"));
  CHECK_FALSE(fs::exists(tmpPath("aging_model_bad")));
}

TEST_CASE("AgeProgression: a face in any frame and units ages the same and comes back in its frame", "[aging][frames]") {
  const AgingModel& m = agingTestModel();
  const TriangleMesh<double> face = readOBJ<double>(tmpPath("aging_pop/meshes/p012.obj"));
  const Image<std::uint8_t> tex = readImage(tmpPath("aging_pop/textures/p012.png"));
  // The same face in millimetres (the model is in cm), turned 40 degrees about a tilted axis and
  // moved: as a scan from another device would arrive.
  SimilarityTransform<double> T;
  T.scale = 10.0;
  T.rotation = Eigen::AngleAxisd(40.0 * kPi / 180.0, Eigen::Vector3d(0.3, 1.0, -0.2).normalized()).toRotationMatrix();
  T.translation = Eigen::Vector3d(120.0, -35.0, 800.0);
  TriangleMesh<double> moved = face;
  moved.vertices = T.apply(face.vertices);
  const AgeProgressionOptions o = agingSmallOptions();
  const AgeProgression job(m, o);
  const AgeProgressionResult a = job.run(face, &tex, 30.0, {60});
  const AgeProgressionResult b = job.run(moved, &tex, 30.0, {60});
  // The alignment found is the inverse of T (up to the face's own small offset from the mean).
  const FaceAlignment& fb = b.alignment;
  CHECK(std::abs(fb.toModel.scale * T.scale - a.alignment.toModel.scale) < 1e-9);
  CHECK(((fb.toModel.rotation * T.rotation) - a.alignment.toModel.rotation).norm() < 1e-9);
  CHECK(std::abs(fb.rmsRelative - a.alignment.rmsRelative) < 1e-9);
  CHECK(std::abs(fb.mahalanobis - a.alignment.mahalanobis) < 1e-6);
  CHECK(fb.plausible);
  // The aged mesh comes back in the input's frame: T of the unmoved result.
  const PointMatrix<double> expected = T.apply(a.frames[0].mesh.vertices);
  CHECK((b.frames[0].mesh.vertices - expected).cwiseAbs().maxCoeff() < 1e-6 * T.scale);
  CHECK(std::abs(a.frames[0].predicted - b.frames[0].predicted) < 1e-6);
  // Renders are made in the model's frame: they do not depend on the input's frame.
  const auto& ra = a.frames[0].render.pixels();
  const auto& rb = b.frames[0].render.pixels();
  REQUIRE(ra.size() == rb.size());
  std::size_t differing = 0;
  for (std::size_t k = 0; k < ra.size(); ++k) differing += std::abs(int(ra[k]) - int(rb[k])) > 2;
  CHECK(double(differing) / double(ra.size()) < 0.002);
  // Normal maps turn with the mesh; the displacement is a length in the input's units.
  const Eigen::Vector3f na(a.frames[0].normals[0].data() + 3 * (64 * 128 + 64));
  const Eigen::Vector3f nb(b.frames[0].normals[0].data() + 3 * (64 * 128 + 64));
  CHECK((T.rotation.cast<float>() * na - nb).norm() < 1e-4f);
  float da = 0, db = 0;
  for (float v : a.frames[0].displacement.pixels()) da = std::max(da, std::abs(v));
  for (float v : b.frames[0].displacement.pixels()) db = std::max(db, std::abs(v));
  CHECK(da > 0);
  CHECK(std::abs(db - 10.0f * da) < 1e-3f * db);
}

TEST_CASE("AgeProgression refuses a face that does not fit, names the figure, and --force runs it", "[aging][frames]") {
  const AgingModel& m = agingTestModel();
  const TriangleMesh<double> face = readOBJ<double>(tmpPath("aging_pop/meshes/p012.obj"));
  const auto message = [&](const TriangleMesh<double>& f, AgeProgressionOptions o) {
    try {
      AgeProgression(m, o).checkInputs(f, {60});
    } catch (const ImplausibleFace& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message(face, agingSmallOptions()).empty());
  // Out of correspondence: the vertices shuffled (what an unregistered scan amounts to).
  TriangleMesh<double> shuffled = face;
  std::vector<Eigen::Index> perm(std::size_t(face.vertices.rows()));
  std::iota(perm.begin(), perm.end(), Eigen::Index(0));
  Random rng(3);
  for (std::size_t i = perm.size() - 1; i > 0; --i) std::swap(perm[i], perm[std::size_t(rng.uniformInt(std::uint64_t(i + 1)))]);
  for (Eigen::Index i = 0; i < face.vertices.rows(); ++i) shuffled.vertices.row(i) = face.vertices.row(perm[std::size_t(i)]);
  const std::string rms = message(shuffled, agingSmallOptions());
  INFO(rms);
  CHECK(rms.find("% of the mean face's diagonal") != std::string::npos);
  CHECK(rms.find("limit 5%") != std::string::npos);
  // In correspondence but far outside the population: 4 standard deviations along every mode
  // (the alignment may absorb a mode that is nearly a similarity, not all of them).
  const Eigen::VectorXd alpha = Eigen::VectorXd::Constant(m.shape.numComponents(), 4.0);
  TriangleMesh<double> extreme = face;
  const Eigen::VectorXd x = m.shape.instance(alpha);
  extreme.vertices = Eigen::Map<const PointMatrix<double>>(x.data(), face.vertices.rows(), 3);
  const std::string maha = message(extreme, agingSmallOptions());
  INFO(maha);
  CHECK(maha.find("Mahalanobis distance") != std::string::npos);
  CHECK(maha.find("degrees of freedom") != std::string::npos);
  AgeProgressionOptions forced = agingSmallOptions();
  forced.force = true;
  std::vector<std::string> warnings;
  CHECK_NOTHROW(AgeProgression(m, forced).checkInputs(extreme, {60}, &warnings));
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].rfind("forced: ", 0) == 0);
  // The threshold is the chi-square quantile: for k degrees of freedom about sqrt(k) + 2.6.
  const FaceAlignment fa = AgeProgression(m, agingSmallOptions()).alignFace(face);
  const double k = double(m.shape.numComponents());
  CHECK(fa.mahalanobisThreshold > std::sqrt(k) + 1.5);
  CHECK(fa.mahalanobisThreshold < std::sqrt(k) + 4.0);
  // Against scipy's chi-square quantile at the default and another quantile (Wilson-Hilferty:
  // measured 1.1 % high at 0.99 for this model's few degrees of freedom, less at 0.9999).
  if (havePeer("python:scipy")) {
    for (const double q : {0.99, 0.9999}) {
      AgeProgressionOptions o = agingSmallOptions();
      o.plausibilityQuantile = q;
      const double t = AgeProgression(m, o).alignFace(face).mahalanobisThreshold;
      const std::string out = tmpPath("chi2_" + std::to_string(int(q * 1e4)) + ".txt");
      REQUIRE(run("\"" + python() + "\" -c \"from scipy.stats import chi2; print(chi2.ppf(" + std::to_string(q) + ", " +
                  std::to_string(int(k)) + ") ** 0.5)\" > '" + out + "'") == 0);
      const double ref = std::stod(readTestFile(out));
      INFO("quantile " << q << ": " << t << " vs scipy " << ref);
      CHECK(std::abs(t - ref) < 0.02 * ref);
    }
  }
  // A tighter alignment limit than the default refuses the same well-fitting face, naming it.
  AgeProgressionOptions tight = agingSmallOptions();
  tight.maxAlignmentRms = 0.5 * fa.rmsRelative;
  CHECK(message(face, tight).find("% of the mean face's diagonal") != std::string::npos);
  CHECK_FALSE(AgeProgression(m, tight).alignFace(face).plausible);
}
