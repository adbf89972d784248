// `morphage aging build-model` and `morphage age` driven as users do: a small synthetic population
// from scripts/tools/make_population.py, the outputs and report fields of the issue, the SVR age of
// the output shape, nested wrinkle ids, byte-identical outputs at 1 and 2 threads, the page in
// headless Chromium, and bad input refused before anything is written.
#include <morphage/io/json.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/geometry/boundary.hpp>
#include <morphage/io/obj.hpp>

#include <Eigen/Geometry>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/test_support.hpp"

using morphage_test::cli;
using morphage_test::python;
using morphage_test::run;
using morphage_test::tmpPath;
namespace fs = std::filesystem;

namespace {

std::string agingCliRead(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Population (12 faces, 128^2 textures) and model, made once for the file.
const std::string& agingCliModel() {
  static const std::string model = [] {
    const std::string pop = tmpPath("cli_aging_pop"), out = tmpPath("cli_aging_model");
    const std::string gen = std::string(MORPHAGE_SOURCE_DIR) + "/scripts/tools/make_population.py";
    REQUIRE(run("\"" + python() + "\" " + gen + " --out " + pop + " --faces 16 --seed 4 --texture-size 128 --quiet --morphage " + cli()) == 0);
    REQUIRE(run(cli() + " -q aging build-model --population " + pop + " --out-dir " + out + " --color-resolution 32") == 0);
    return out;
  }();
  return model;
}

std::string agingCliAge(const std::string& out, const std::string& extra) {
  const std::string pop = tmpPath("cli_aging_pop");
  return cli() + " -q age --model " + agingCliModel() + " --face " + pop + "/demo_face.obj --texture " + pop +
         "/demo_face.png --size 128 --render-size 96 --seed 3 --out-dir " + out + " " + extra;
}

}  // namespace

TEST_CASE("morphage age writes every output and a truthful report", "[aging][cli]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const std::string out = tmpPath("cli_aging_out");
  fs::remove_all(out);
  REQUIRE(run(agingCliAge(out, "--to 45,60,75")) == 0);
  for (const char* a : {"45", "60", "75"}) {
    const std::string p = out + "/age_" + a;
    for (const std::string s : {".obj", "_texture.png", "_displacement.npy", "_normals_r.png", "_normals_g.png", "_normals_b.png",
                                "_render.png", "_shading.png"})
      CHECK(fs::exists(p + s));
  }
  CHECK(fs::exists(out + "/progression.png"));
  CHECK(fs::exists(out + "/progression.html"));
  const morphage::JsonValue rep = morphage::readJsonFile(out + "/report.json");
  CHECK(rep.at("seed").asInt() == 3);
  CHECK(rep.at("start_age").asDouble() > 0);
  CHECK(rep.at("synthetic_model").asBool());
  const morphage::JsonValue& ages = rep.at("ages");
  REQUIRE(ages.size() == 3);
  std::vector<int> prev;
  const double targets[3] = {45, 60, 75};
  for (std::size_t i = 0; i < 3; ++i) {
    const morphage::JsonValue& a = ages.at(i);
    CHECK(a.at("target").asDouble() == targets[i]);
    CHECK(std::abs(a.at("predicted").asDouble() - targets[i]) <= 1.0);
    CHECK(a.at("expected_wrinkles").asDouble() > 0);
    CHECK(a.at("seconds").asDouble() > 0);
    const std::vector<int> ids = a.at("wrinkle_ids").asInts();
    CHECK(ids.size() >= prev.size());
    for (int id : prev) CHECK(std::find(ids.begin(), ids.end(), id) != ids.end());
    prev = ids;
  }
  // The age SVR of the model, run by the other commands on the output mesh moved into the
  // model's frame by the report's alignment, gives "predicted".
  const std::string S = out + "/stack.npy", X = out + "/alpha.npy", P = out + "/pred.npy";
  {
    const morphage::JsonValue& al = rep.at("alignment");
    const double scale = al.at("scale").asDouble();
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = al.at("rotation")[std::size_t(r)][std::size_t(c)].asDouble();
    const std::vector<double> t = al.at("translation").asDoubles(3);
    auto aged = morphage::readOBJ<double>(out + "/age_75.obj");
    for (Eigen::Index v = 0; v < aged.vertices.rows(); ++v)
      aged.vertices.row(v) = (scale * R * aged.vertices.row(v).transpose() + Eigen::Vector3d(t[0], t[1], t[2])).transpose();
    aged.textureFile.clear();
    morphage::writeOBJ(out + "/age_75_model_frame.obj", aged);
  }
  REQUIRE(run(cli() + " -q mesh stack --meshes " + out + "/age_75_model_frame.obj --out " + S) == 0);
  REQUIRE(run(cli() + " -q pca project --model " + agingCliModel() + "/shape.h5 --group shape --samples " + S + " --out " + X) == 0);
  REQUIRE(run(cli() + " -q svr predict --model " + agingCliModel() + "/svr/shape_age.model --x " + X + " --out " + P) == 0);
  const Eigen::VectorXd pred = morphage::readNpyVector<double>(P);
  REQUIRE(pred.size() == 1);
  CHECK(pred(0) == Approx(ages.at(2).at("predicted").asDouble()).margin(1e-6));
  fs::remove(S);
  fs::remove(X);
  fs::remove(P);
  // The page works in a browser: slider and toggle switch the picture.
  const std::string checker = std::string(MORPHAGE_SOURCE_DIR) + "/tests/browser/check_progression_page.js";
  if (fs::exists(std::string(MORPHAGE_SOURCE_DIR) + "/tests/browser/node_modules") && run("command -v node >/dev/null") == 0)
    CHECK(run("node " + checker + " " + out + "/progression.html 45,60,75 >/dev/null") == 0);
  else
    FAIL("node or tests/browser/node_modules missing: run scripts/install-deps.sh");
}

TEST_CASE("morphage age --appearance draws the learned segment appearance", "[aging][cli][wrinkle]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  // a learned appearance from a SYNTHETIC population at the maps' size (128^2)
  const std::string pop = tmpPath("cli_aging_app_pop"), app = tmpPath("cli_aging_app");
  fs::remove_all(pop);
  fs::remove_all(app);
  REQUIRE(run(cli() + " -q wrinkles synth-data --faces 24 --size 128 --seed 2 --out-dir " + pop + " 2>/dev/null") == 0);
  REQUIRE(run(cli() + " -q wrinkles appearance --curves " + pop + "/curves.json --data-dir " + pop +
              " --segment 32 --segment-width 16 --overlap 8 --components 6 --map-levels 2 --out-dir " + app + " 2>/dev/null") == 0);
  const std::string out = tmpPath("cli_aging_app_out"), ref = tmpPath("cli_aging_app_ref");
  fs::remove_all(out);
  fs::remove_all(ref);
  REQUIRE(run(agingCliAge(out, "--to 45,75 --appearance " + app)) == 0);
  REQUIRE(run(agingCliAge(ref, "--to 45,75")) == 0);
  const morphage::JsonValue rep = morphage::readJsonFile(out + "/report.json");
  CHECK(rep.at("wrinkle_appearance").asString() == "learned: " + app);
  CHECK(rep.at("wrinkle_appearance_synthetic").asBool());
  CHECK(morphage::readJsonFile(ref + "/report.json").at("wrinkle_appearance").asString() == "parametric");
  const auto d45 = morphage::readNpy(out + "/age_45_displacement.npy").toVector<float>();
  const auto d75 = morphage::readNpy(out + "/age_75_displacement.npy").toVector<float>();
  const auto r75 = morphage::readNpy(ref + "/age_75_displacement.npy").toVector<float>();
  const float deep45 = *std::min_element(d45.begin(), d45.end()), deep75 = *std::min_element(d75.begin(), d75.end());
  INFO("deepest groove at 45: " << deep45 << ", at 75: " << deep75);
  CHECK(deep75 < deep45);  // the learned intensity grows with age
  CHECK(deep75 < -0.01f);
  CHECK(d75 != r75);
  CHECK(agingCliRead(out + "/age_75_texture.png") != agingCliRead(ref + "/age_75_texture.png"));
  // a missing appearance directory: named, nothing written
  const std::string bad = tmpPath("cli_aging_app_bad"), err = tmpPath("cli_aging_app_err.txt");
  fs::remove_all(bad);
  CHECK(run(agingCliAge(bad, "--to 45 --appearance " + tmpPath("no_such_appearance") + " 2>" + err)) != 0);
  CHECK(agingCliRead(err).find("no_such_appearance") != std::string::npos);
  CHECK(!fs::exists(bad));
}

TEST_CASE("morphage age is byte-identical at 1 and 2 threads", "[aging][cli]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const std::string o1 = tmpPath("cli_aging_t1"), o2 = tmpPath("cli_aging_t2");
  fs::remove_all(o1);
  fs::remove_all(o2);
  REQUIRE(run("OMP_NUM_THREADS=1 " + agingCliAge(o1, "--to 50,70")) == 0);
  REQUIRE(run("OMP_NUM_THREADS=2 " + agingCliAge(o2, "--to 50,70")) == 0);
  int files = 0;
  for (const auto& e : fs::directory_iterator(o1)) {
    const std::string name = e.path().filename().string();
    if (name == "report.json") continue;  // holds timings
    ++files;
    INFO(name);
    CHECK(agingCliRead(e.path().string()) == agingCliRead(o2 + "/" + name));
  }
  CHECK(files == 2 * 8 + 2);
}

TEST_CASE("morphage age refuses bad input before writing anything", "[aging][cli]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const std::string out = tmpPath("cli_aging_bad"), log = tmpPath("cli_aging_bad.log");
  const std::string model = agingCliModel();
  fs::remove_all(out);
  // A face that is not in the model's correspondence.
  CHECK(run(cli() + " age --model " + model + " --face " + morphage_test::dataPath("canonical_face.obj") + " --to 50 --out-dir " + out +
            " 2>" + log) != 0);
  CHECK_THAT(agingCliRead(log), Catch::Contains("468 vertices") && Catch::Contains("template"));
  CHECK_FALSE(fs::exists(out));
  // An age outside the training range; --clamp-ages turns it into a warning.
  CHECK(run(agingCliAge(out, "--to 50,130") + " 2>" + log) != 0);
  CHECK_THAT(agingCliRead(log), Catch::Contains("130") && Catch::Contains("training range"));
  CHECK_FALSE(fs::exists(out));
  // A missing model part is named.
  const std::string broken = tmpPath("cli_aging_model_broken");
  fs::remove_all(broken);
  fs::copy(model, broken, fs::copy_options::recursive);
  fs::remove_all(broken + "/wrinkles");
  CHECK(run(cli() + " age --model " + broken + " --face " + tmpPath("cli_aging_pop") + "/demo_face.obj --to 50 --out-dir " + out + " 2>" + log) != 0);
  CHECK_THAT(agingCliRead(log), Catch::Contains("wrinkles") && Catch::Contains("missing"));
  CHECK_FALSE(fs::exists(out));
  // Bad target list.
  CHECK(run(agingCliAge(out, "--to 50,,60") + " 2>" + log) != 0);
  CHECK_THAT(agingCliRead(log), Catch::Contains("--to"));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("morphage face-from-skull reconstructs the held-out face and follows attribute targets", "[aging][cli][skull]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const std::string model = agingCliModel(), pop = tmpPath("cli_aging_pop");
  const std::string out = tmpPath("cli_ffs.obj"), rep = tmpPath("cli_ffs.json"), log = tmpPath("cli_ffs.log");
  REQUIRE(run(cli() + " -q face-from-skull --model " + model + " --skull " + pop + "/demo_skull.obj --out " + out) == 0);
  const auto truth = morphage::readOBJ<double>(pop + "/demo_face.obj"), tmpl = morphage::readOBJ<double>(pop + "/template.obj");
  const auto recon = morphage::readOBJ<double>(out);
  REQUIRE(recon.vertices.rows() == truth.vertices.rows());
  const double err = (recon.vertices - truth.vertices).rowwise().norm().mean();
  const double base = (tmpl.vertices - truth.vertices).rowwise().norm().mean();
  INFO("mean vertex error " << err << " cm, template " << base << " cm");
  CHECK(err < 0.5 * base);  // the skull carries the identity
  // A change of weight is reached, age is held.
  REQUIRE(run(cli() + " -q face-from-skull --model " + model + " --skull " + pop + "/demo_skull.obj --set weight=+15 --out " + out +
              " --report " + rep) == 0);
  const morphage::JsonValue r = morphage::readJsonFile(rep);
  const morphage::JsonValue& w = r.at("attributes").at("weight");
  CHECK(w.at("target").asDouble() == Approx(w.at("from_skull").asDouble() + 15));
  CHECK(std::abs(w.at("fitted").asDouble() - w.at("target").asDouble()) < 1.5);
  const morphage::JsonValue& a = r.at("attributes").at("age");
  CHECK(std::abs(a.at("fitted").asDouble() - a.at("from_skull").asDouble()) < 1.0);
  // Bad input: a skull of another topology, an unknown attribute; nothing written.
  fs::remove(out);
  CHECK(run(cli() + " face-from-skull --model " + model + " --skull " + morphage_test::dataPath("canonical_face.obj") + " --out " + out +
            " 2>" + log) != 0);
  CHECK_THAT(agingCliRead(log), Catch::Contains("468 vertices") && Catch::Contains("skull template"));
  CHECK(run(cli() + " face-from-skull --model " + model + " --skull " + pop + "/demo_skull.obj --set height=+3 --out " + out + " 2>" + log) != 0);
  CHECK_THAT(agingCliRead(log), Catch::Contains("height"));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("morphage age --scan carries the aging onto a scan in another frame and units", "[aging][cli][scan]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  agingCliModel();
  const std::string pop = tmpPath("cli_aging_pop"), dir = tmpPath("cli_aging_scan");
  fs::remove_all(dir);
  fs::create_directories(dir);
  // The "scan": the demo face in mm, turned and moved, plus a second sheet 40 cm behind it (the
  // back of a head, far from the template); landmarks at seven template vertices.
  const morphage::TriangleMesh<double> face = morphage::readOBJ<double>(pop + "/demo_face.obj");
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.2, -1.0, 0.4).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(310.0, -42.0, 1250.0);
  const auto toScan = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(10.0 * (R * p) + t); };
  const Eigen::Index n = face.vertices.rows();
  morphage::TriangleMesh<double> scan;
  scan.vertices.resize(2 * n, 3);
  scan.faces.resize(2 * face.faces.rows(), 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = face.vertices.row(i).transpose();
    scan.vertices.row(i) = toScan(p).transpose();
    scan.vertices.row(n + i) = toScan(p - Eigen::Vector3d(0, 0, 40.0)).transpose();
  }
  for (Eigen::Index f = 0; f < face.faces.rows(); ++f) {
    scan.faces.row(f) = face.faces.row(f);
    scan.faces.row(face.faces.rows() + f) = face.faces.row(f).array() + std::int32_t(n);
  }
  morphage::writeOBJ(dir + "/scan.obj", scan);
  std::ofstream lm(dir + "/landmarks.txt");
  for (int v : {1, 33, 263, 61, 291, 133, 362}) {
    const Eigen::Vector3d q = toScan(face.vertices.row(v).transpose());
    lm << v << " " << q.x() << " " << q.y() << " " << q.z() << "\n";
  }
  lm.close();
  const std::string common = cli() + " -q age --model " + agingCliModel() + " --size 128 --render-size 96 --seed 3 --age 30 --to 70 ";
  REQUIRE(run(common + "--scan " + dir + "/scan.obj --landmarks " + dir + "/landmarks.txt --out-dir " + dir + "/out") == 0);
  const auto aged = morphage::readOBJ<double>(dir + "/out/scan_age_70.obj");
  REQUIRE(aged.vertices.rows() == scan.vertices.rows());
  REQUIRE(aged.faces.rows() == scan.faces.rows());
  // The far sheet is untouched, bit for bit.
  std::size_t changedFar = 0;
  for (Eigen::Index i = n; i < 2 * n; ++i) changedFar += (aged.vertices.row(i).array() != scan.vertices.row(i).array()).any();
  CHECK(changedFar == 0);
  // The face region takes the template's change: every scan vertex well inside the template
  // (more than 10 % of its diagonal from its open border) moves as its nearest registered vertex
  // did (found by brute force here; the command uses exact closest points and barycentrics).
  const auto reg = morphage::readOBJ<double>(dir + "/out/registration.obj");
  const auto agedReg = morphage::readOBJ<double>(dir + "/out/age_70.obj");
  REQUIRE(reg.vertices.rows() == agedReg.vertices.rows());
  const auto loops = morphage::boundaryLoops(reg);
  REQUIRE(!loops.empty());
  std::size_t outer = 0;
  for (std::size_t l = 0; l < loops.size(); ++l)
    if (loops[l].size() > loops[outer].size()) outer = l;
  Eigen::AlignedBox3d box;
  for (Eigen::Index i = 0; i < reg.vertices.rows(); ++i) box.extend(Eigen::Vector3d(reg.vertices.row(i).transpose()));
  const double diag = box.diagonal().norm();
  double changeNorm = 0, errorNorm = 0;
  std::size_t interior = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index best = 0;
    double bestD = 1e300;
    for (Eigen::Index j = 0; j < reg.vertices.rows(); ++j) {
      const double dd = (reg.vertices.row(j) - scan.vertices.row(i)).squaredNorm();
      if (dd < bestD) bestD = dd, best = j;
    }
    double border = 1e300;
    for (std::int32_t b : loops[outer]) border = std::min(border, (reg.vertices.row(b) - reg.vertices.row(best)).norm());
    if (border < 0.1 * diag) continue;
    ++interior;
    const Eigen::RowVector3d expected = agedReg.vertices.row(best) - reg.vertices.row(best);
    changeNorm += expected.squaredNorm();
    errorNorm += (aged.vertices.row(i) - scan.vertices.row(i) - expected).squaredNorm();
  }
  INFO("interior vertices " << interior << ", relative RMS error " << std::sqrt(errorNorm / std::max(changeNorm, 1e-300)));
  REQUIRE(interior > std::size_t(n / 4));
  REQUIRE(changeNorm > 0);
  // Measured 0.058: the nearest vertex is a coarse reference (the synthetic model's change differs
  // by 8 % between neighbouring vertices, median), not the exact closest point the command uses.
  CHECK(std::sqrt(errorNorm / changeNorm) < 0.1);
  const morphage::JsonValue rep = morphage::readJsonFile(dir + "/out/report.json");
  CHECK(std::abs(rep.at("alignment").at("scale").asDouble() - 0.1) < 0.01);
  CHECK(rep.at("scan").at("affected_vertices").asInt() > int(n / 2));
  CHECK(fs::exists(dir + "/out/registration.obj"));
  CHECK(morphage::readJsonFile(dir + "/out/registration.json").at("computed").asBool());
  CHECK(fs::exists(dir + "/out/scan_age_70_render.png"));
  // Bad input: a landmark index the template lacks, landmarks in other units, nothing written.
  std::ofstream bad(dir + "/bad.txt");
  bad << "99999 0 0 0\n1 0 0 0\n2 0 0 0\n";
  bad.close();
  CHECK(run(common + "--scan " + dir + "/scan.obj --landmarks " + dir + "/bad.txt --out-dir " + dir + "/bad 2>/dev/null") == 256);
  std::ofstream far(dir + "/far.txt");
  for (int v : {1, 33, 263}) far << v << " " << face.vertices(v, 0) << " " << face.vertices(v, 1) << " " << face.vertices(v, 2) << "\n";
  far.close();
  CHECK(run(common + "--scan " + dir + "/scan.obj --landmarks " + dir + "/far.txt --out-dir " + dir + "/bad 2>/dev/null") == 256);
  CHECK_FALSE(fs::exists(dir + "/bad"));
}
