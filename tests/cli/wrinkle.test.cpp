// The `morphage parzen`, `bspline` and `wrinkles train|sample` commands, driven as users do,
// checked against independent numpy references.
#include <morphage/core/random.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/image/image.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/json.hpp>
#include <morphage/render/texture_sampler.hpp>
#include <morphage/synth/synthetic_curves.hpp>
#include <morphage/wrinkle/io/labeled_curves_json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/test_support.hpp"

using namespace morphage;
using morphage_test::cli;
using morphage_test::python;
using morphage_test::run;
using morphage_test::tmpPath;

static void writeCurves(const std::string& path, const LabeledCurveSet& set) {
  std::ofstream o(path);
  o.precision(17);
  o << "{\"texture_size\": [" << set.width << ", " << set.height << "], \"faces\": [";
  for (std::size_t f = 0; f < set.faces.size(); ++f) {
    o << (f ? "," : "") << "{\"age\": " << set.faces[f].age << ", \"wrinkles\": [";
    for (std::size_t w = 0; w < set.faces[f].wrinkles.size(); ++w) {
      const auto& lw = set.faces[f].wrinkles[w];
      o << (w ? "," : "") << "{\"region\": \"" << lw.region << "\", \"control_points\": [";
      for (std::size_t k = 0; k < lw.controlPoints.size(); ++k)
        o << (k ? "," : "") << "[" << lw.controlPoints[k].x() << ", " << lw.controlPoints[k].y() << "]";
      o << "]}";
    }
    o << "]}";
  }
  o << "]}\n";
}

TEST_CASE("parzen --points equals the formula evaluated by numpy", "[wrinkle][cli]") {
  if (!morphage_test::havePeer("python:numpy")) return;
  Random rng(31);
  const int n = 300;
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> X(n, 3);
  for (int i = 0; i < n; ++i) X.row(i) << rng.uniform(5, 55), rng.uniform(5, 35), rng.uniform(0, 3.14159);
  const std::string xp = tmpPath("wr_points.npy"), out = tmpPath("wr_parzen.npy"), outx = tmpPath("wr_parzen_exact.npy");
  writeNpy(xp, X);
  REQUIRE(run(cli() + " parzen --points " + xp + " --size 60x40x12 --sigma-s 3 --sigma-phi 1.5 --out " + out) == 0);
  REQUIRE(run(cli() + " parzen --points " + xp + " --size 60x40x12 --sigma-s 3 --sigma-phi 1.5 --exact --out " + outx) == 0);
  // numpy: the formula, term by term, at every cell; prints max |fast - ref| / max ref
  const std::string py = tmpPath("wr_parzen_ref.py");
  {
    std::ofstream o(py);
    o << "import numpy as np, sys\n"
         "X = np.load(sys.argv[1]); P = np.load(sys.argv[2]); E = np.load(sys.argv[3])\n"
         "W, H, A = 60, 40, 12; ss = 3.0; sp = 1.5 * np.pi / A\n"
         "assert P.shape == (W, H, A) and P.dtype == np.float32\n"
         "u = np.arange(W) + 0.5; v = np.arange(H) + 0.5; ph = (np.arange(A) + 0.5) * np.pi / A\n"
         "g = lambda x, s: np.exp(-x * x / (2 * s * s)) / (s * np.sqrt(2 * np.pi))\n"
         "ref = np.zeros((W, H, A))\n"
         "for (a, b, c) in X:\n"
         "  for (su, sv, sph) in ((a, b, c), (W - a, b, np.pi - c)):\n"
         "    gp = sum(g(ph - sph + k * np.pi, sp) for k in range(-3, 4))\n"
         "    ref += g(u - su, ss)[:, None, None] * g(v - sv, ss)[None, :, None] * gp[None, None, :]\n"
         "ref /= 2 * len(X)\n"
         "print(np.abs(P - ref).max() / ref.max(), np.abs(E - ref).max() / ref.max())\n";
  }
  const std::string res = tmpPath("wr_parzen_ref.txt");
  REQUIRE(run("\"" + python() + "\" " + py + " " + xp + " " + out + " " + outx + " > " + res) == 0);
  std::ifstream in(res);
  double fastErr = 1, exactErr = 1;
  in >> fastErr >> exactErr;
  INFO("fast " << fastErr << " exact " << exactErr);
  REQUIRE(fastErr < 1e-3);
  REQUIRE(exactErr < 1e-5);
}

TEST_CASE("bspline command fits a smooth function on [0, W] x [0, H]", "[wrinkle][cli]") {
  Random rng(3);
  const int n = 20000, W = 64, H = 48;
  auto f = [](double x, double y) { return std::sin(x / 9.0) + 0.3 * std::cos(y / 7.0); };
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> X(n, 3);
  for (int i = 0; i < n; ++i) {
    const double x = W * rng.uniform(), y = H * rng.uniform();
    X.row(i) << x, y, f(x, y);
  }
  X.row(0) << W, H, f(W, H);  // exactly on the corner
  X.row(1) << 0, H, f(0, H);
  const std::string xp = tmpPath("wr_bs_points.npy"), out = tmpPath("wr_bs.npy");
  writeNpy(xp, X);
  REQUIRE(run(cli() + " bspline --points " + xp + " --size 64x48 --levels 6 --order 3 --out " + out) == 0);
  const auto M = readNpyMatrix<double>(out);
  REQUIRE(M.rows() == W);
  REQUIRE(M.cols() == H);
  double worst = 0, se = 0;
  for (int i = 0; i < W; ++i)
    for (int j = 0; j < H; ++j) {
      const double e = M(i, j) - f(i + 0.5, j + 0.5);
      se += e * e;
      if (i >= 4 && j >= 4 && i < W - 4 && j < H - 4) worst = std::max(worst, std::abs(e));  // LWS is weakest at corners
    }
  REQUIRE(std::sqrt(se / (W * H)) < 0.02);
  REQUIRE(worst < 0.03);
  REQUIRE(run(cli() + " bspline --points " + xp + " --size 64x48 --levels 5 --order 2 --out " + out + " 2>/dev/null") == 2 * 256);  // an option value: a bad command line
}

TEST_CASE("wrinkles train writes the model directory; sample is repeatable", "[wrinkle][cli]") {
  SyntheticCurveGenerator::Options o;
  o.width = 128;
  o.height = 128;
  const auto set = SyntheticCurveGenerator(o).population(120, 20, 85, 11);
  const std::string cj = tmpPath("wr_curves.json"), dir = tmpPath("wr_model");
  writeCurves(cj, set);
  REQUIRE(run(cli() + " wrinkles train --curves " + cj + " --size 128x128x12 --sigma-s 3 --sigma-phi 1 --out " + dir +
              " 2>/dev/null") == 0);
  for (const char* f : {"occurrence.npy", "distance.npy", "length.npy", "count_model.json", "meta.json"})
    REQUIRE(morphage_test::fileExists(dir + "/" + f));
  const auto occ = readNpy(dir + "/occurrence.npy");
  REQUIRE(occ.shape == std::vector<std::size_t>{128, 128, 12});
  REQUIRE(occ.type == NpyType::Float32);
  REQUIRE(readNpy(dir + "/distance.npy").shape == std::vector<std::size_t>{128, 128});
  // parzen --curves gives the same occurrence map as train
  const std::string pz = tmpPath("wr_parzen_curves.npy");
  REQUIRE(run(cli() + " parzen --curves " + cj + " --points-per-curve 50 --size 128x128x12 --sigma-s 3 --sigma-phi 1 --out " +
              pz + " 2>/dev/null") == 0);
  REQUIRE(readNpy(pz).toVector<float>() == occ.toVector<float>());
  const std::string s1 = tmpPath("wr_s1.json"), s2 = tmpPath("wr_s2.json"), png = tmpPath("wr_s1.png");
  REQUIRE(run(cli() + " wrinkles sample --model " + dir + " --age 70 --seed 5 --out " + s1 + " --png " + png) == 0);
  REQUIRE(run(cli() + " wrinkles sample --model " + dir + " --age 70 --seed 5 --out " + s2) == 0);
  std::ifstream a(s1), b(s2);
  std::stringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  REQUIRE(sa.str() == sb.str());
  REQUIRE(sa.str().find("\"probability\"") != std::string::npos);
  REQUIRE(sa.str().find("\"texture_size\"") != std::string::npos);
  REQUIRE(morphage_test::fileExists(png));
  // malformed input: exit code 1 with a message
  const std::string bad = tmpPath("wr_bad.json");
  std::ofstream(bad) << "{\"texture_size\": [10, 10], \"faces\": [{\"age\": 3, \"wrinkles\": [{\"control_points\": [[1,2],[3,4]]}]}]}";
  REQUIRE(run(cli() + " wrinkles train --curves " + bad + " --size 10x10x4 --sigma-s 2 --sigma-phi 1 --out " + dir +
              "_bad 2>/dev/null") == 1 * 256);
  REQUIRE(run(cli() + " wrinkles train --curves " + cj + " --size 64x128x12 --sigma-s 3 --sigma-phi 1 --out " + dir +
              "_bad 2>/dev/null") == 1 * 256);
}

namespace {
// A small SYNTHETIC population folder for `wrinkles appearance`: per face two horizontal grooves
// whose depth and darkening grow linearly with age, <id>_displacement.npy and <id>_texture.png.
void writeAppearancePopulation(const std::string& dir, const std::string& curvesPath, int faces) {
  std::filesystem::create_directories(dir);
  const int S = 128;
  LabeledCurveSet set;
  set.width = set.height = S;
  Random rng(21);
  for (int i = 0; i < faces; ++i) {
    LabeledFace f;
    f.id = "p" + std::to_string(i);
    f.age = 25 + 55.0 * (i + 0.5) / faces;
    Image<float> disp(S, S, 3, 0.f);
    Image<std::uint8_t> tex(S, S, 3);
    std::vector<double> rows = {40 + rng.normal(), 88 + rng.normal()};
    const double depth = 0.01 * (f.age - 20);
    for (double r : rows) {
      LabeledWrinkle w;
      w.region = "HF";
      w.controlPoints = {{20, r}, {50, r}, {80, r}, {108, r}};
      f.wrinkles.push_back(w);
    }
    for (int y = 0; y < S; ++y)
      for (int x = 0; x < S; ++x) {
        double dsum = 0, dark = 1;
        for (double r : rows) {
          const double dy = (y + 0.5) - r, taper = std::clamp(std::min(x + 0.5 - 20, 108 - x - 0.5) / 12.0, 0.0, 1.0);
          dsum += depth * taper * std::exp(-dy * dy / (2 * 1.8 * 1.8));
          dark *= 1 - 0.8 * depth * taper * std::exp(-dy * dy / (2 * 1.5 * 1.5));
        }
        for (int c = 0; c < 3; ++c) {
          disp(x, y, c) = float(-dsum);
          const double lin = (0.45 + 0.05 * c) * dark * (1 + 0.02 * std::sin(0.9 * x + 1.3 * y));
          tex(x, y, c) = std::uint8_t(std::lround(255 * linearToSrgb(float(lin))));
        }
      }
    writeNpy(dir + "/" + f.id + "_displacement.npy", disp.data(), {std::size_t(S), std::size_t(S), 3});
    writePNG(dir + "/" + f.id + "_texture.png", ImageView<const std::uint8_t>(tex.view()));
    set.faces.push_back(f);
  }
  JsonValue extra = JsonValue::object();
  extra.set("synthetic", true);
  writeLabeledCurves(curvesPath, set, extra);
}
}  // namespace

TEST_CASE("wrinkles appearance trains the segment models; render draws deeper, darker wrinkles at 70 than at 40",
          "[wrinkle][cli]") {
  const std::string pop = tmpPath("wa_population"), cj = pop + "/curves.json", model = tmpPath("wa_model");
  writeAppearancePopulation(pop, cj, 24);
  const std::string err = tmpPath("wa_err.txt");
  REQUIRE(run(cli() + " wrinkles appearance --curves " + cj + " --data-dir " + pop +
              " --segment 32 --segment-width 16 --overlap 8 --components 8 --band-width 12 --map-levels 2 --out-dir " + model +
              " 2>" + err) == 0);
  for (const char* f : {"appearance.json", "shape_mean.npy", "shape_basis.npy", "shape_map.npy", "shading_beta.npy", "modes.png"})
    REQUIRE(morphage_test::fileExists(model + "/" + f));
  const JsonValue meta = readJsonFile(model + "/appearance.json");
  CHECK(meta.at("synthetic").asBool());
  const double slope = meta.at("shape").at("intensity").getDouble("slope", 0);
  CHECK(slope > 0);
  // render the first face's curves at 40 and at 70
  const std::string o40 = tmpPath("wa_r40"), o70 = tmpPath("wa_r70");
  REQUIRE(run(cli() + " wrinkles render --model " + model + " --curves " + cj + " --age 40 --size 128 --seed 3 --out-dir " + o40 +
              " 2>/dev/null") == 0);
  REQUIRE(run(cli() + " wrinkles render --model " + model + " --curves " + cj + " --age 70 --size 128 --seed 3 --out-dir " + o70 +
              " 2>/dev/null") == 0);
  for (const char* f : {"shading.npy", "shading.png", "displacement.npy", "picture.png"}) REQUIRE(morphage_test::fileExists(o70 + "/" + f));
  const auto d40 = readNpy(o40 + "/displacement.npy").toVector<float>(), d70 = readNpy(o70 + "/displacement.npy").toVector<float>();
  const auto s40 = readNpy(o40 + "/shading.npy").toVector<float>(), s70 = readNpy(o70 + "/shading.npy").toVector<float>();
  REQUIRE(readNpy(o70 + "/shading.npy").shape == std::vector<std::size_t>{128, 128, 3});
  const float min40 = *std::min_element(d40.begin(), d40.end()), min70 = *std::min_element(d70.begin(), d70.end());
  const float dark40 = *std::min_element(s40.begin(), s40.end()), dark70 = *std::min_element(s70.begin(), s70.end());
  INFO("deepest " << min40 << " / " << min70 << ", darkest ratio " << dark40 << " / " << dark70);
  CHECK(min70 < 1.8f * min40);  // depth c (a - 20): 0.2 at 40, 0.5 at 70
  CHECK(min40 < -0.1f);
  CHECK(1 - dark70 > 1.5f * (1 - dark40));
  // bad input: a missing texture is named and nothing is written
  std::filesystem::remove(pop + "/p3_texture.png");
  const std::string model2 = tmpPath("wa_model_bad");
  CHECK(run(cli() + " wrinkles appearance --curves " + cj + " --data-dir " + pop + " --out-dir " + model2 + " 2>" + err) == 256);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("p3_texture.png"));
  CHECK(!morphage_test::fileExists(model2));
  // render at twice the size: the same wrinkles, magnified (2 x 2 block means against the 128^2 maps)
  const std::string o256 = tmpPath("wa_r256");
  REQUIRE(run(cli() + " wrinkles render --model " + model + " --curves " + cj + " --age 70 --size 256 --seed 3 --out-dir " + o256 +
              " 2>/dev/null") == 0);
  const auto n256 = readNpy(o256 + "/displacement.npy");
  REQUIRE(n256.shape == std::vector<std::size_t>{256, 256, 3});
  const auto d256 = n256.toVector<float>();
  double diff = 0, ref = 0;
  for (std::size_t y = 0; y < 128; ++y)
    for (std::size_t x = 0; x < 128; ++x) {
      double m = 0;
      for (std::size_t dy = 0; dy < 2; ++dy)
        for (std::size_t dx = 0; dx < 2; ++dx) m += d256[((2 * y + dy) * 256 + 2 * x + dx) * 3 + 1] / 4.0;
      diff += std::abs(m - d70[(y * 128 + x) * 3 + 1]);
      ref += std::abs(d70[(y * 128 + x) * 3 + 1]);
    }
  INFO("mean |256^2 block mean - 128^2| / mean |128^2| = " << diff / ref);
  CHECK(diff / ref < 0.1);
  // a regular grid of equal wrinkles (Figure 5.19): a groove at every grid point, flat between
  const std::string og = tmpPath("wa_grid");
  REQUIRE(run(cli() + " wrinkles render --model " + model + " --grid 3 --age 45 --size 128 --seed 1 --out-dir " + og + " 2>/dev/null") == 0);
  const auto dg = readNpy(og + "/displacement.npy").toVector<float>();
  for (int r = 1; r <= 3; ++r)
    for (int c = 1; c <= 3; ++c) {
      const std::size_t x = std::size_t(32 * c), y = std::size_t(32 * r);
      float deepest = 0;
      for (std::size_t dy = y - 2; dy <= y + 2; ++dy) deepest = std::min(deepest, dg[(dy * 128 + x) * 3 + 1]);
      INFO("grid point " << r << ", " << c);
      CHECK(deepest < 0.5f * min40);
      CHECK(std::abs(dg[(std::size_t(y + 16) * 128 + x) * 3 + 1]) < 0.05f * std::abs(deepest));  // between rows
    }
  CHECK(run(cli() + " wrinkles render --model " + model + " --grid 3 --curves " + cj + " --age 45 --size 128 --seed 1 --out-dir " +
            tmpPath("wa_bad3") + " 2>" + err) == 512);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("--grid"));
  CHECK(!morphage_test::fileExists(tmpPath("wa_bad3")));
  // an absurd size, an unknown face
  CHECK(run(cli() + " wrinkles render --model " + model + " --curves " + cj + " --age 40 --size 5 --seed 3 --out-dir " +
            tmpPath("wa_bad1") + " 2>" + err) == 512);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("--size"));
  CHECK(!morphage_test::fileExists(tmpPath("wa_bad1")));
  CHECK(run(cli() + " wrinkles render --model " + model + " --curves " + cj + " --face nobody --age 40 --size 128 --seed 3 --out-dir " +
            tmpPath("wa_bad2") + " 2>" + err) == 256);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("nobody"));
  CHECK(!morphage_test::fileExists(tmpPath("wa_bad2")));
}

TEST_CASE("wrinkles synth-data writes a population that wrinkles appearance learns from", "[wrinkle][cli]") {
  const std::string pop = tmpPath("wsd_population"), model = tmpPath("wsd_model"), err = tmpPath("wsd_err.txt");
  std::filesystem::remove_all(pop);
  REQUIRE(run(cli() + " wrinkles synth-data --faces 30 --size 128 --seed 4 --out-dir " + pop + " 2>" + err) == 0);
  const JsonValue curves = readJsonFile(pop + "/curves.json");
  CHECK(curves.at("synthetic").asBool());
  const LabeledCurveSet set = readLabeledCurves(pop + "/curves.json");
  REQUIRE(set.faces.size() == 30);
  for (const auto& f : set.faces) {
    REQUIRE(readNpy(pop + "/" + f.id + "_displacement.npy").shape == std::vector<std::size_t>{128, 128, 3});
    REQUIRE(readImageInfo(pop + "/" + f.id + "_texture.png").width == 128);
  }
  REQUIRE(run(cli() + " wrinkles appearance --curves " + pop + "/curves.json --data-dir " + pop +
              " --segment 32 --segment-width 16 --overlap 8 --components 8 --map-levels 2 --out-dir " + model + " 2>" + err) == 0);
  const JsonValue meta = readJsonFile(model + "/appearance.json");
  CHECK(meta.at("synthetic").asBool());
  CHECK(meta.at("shape").at("intensity").getDouble("slope", 0) > 0);
  CHECK(meta.at("shading").at("intensity").getDouble("slope", 0) > 0);
  // the same population again: the same bytes
  const std::string pop2 = tmpPath("wsd_population2");
  std::filesystem::remove_all(pop2);
  REQUIRE(run(cli() + " wrinkles synth-data --faces 30 --size 128 --seed 4 --out-dir " + pop2 + " 2>/dev/null") == 0);
  CHECK(readNpy(pop + "/face0007_displacement.npy").toVector<float>() == readNpy(pop2 + "/face0007_displacement.npy").toVector<float>());
  CHECK(run(cli() + " wrinkles synth-data --faces 0 --size 128 --seed 4 --out-dir " + tmpPath("wsd_bad") + " 2>" + err) == 512);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("--faces"));
  CHECK(!morphage_test::fileExists(tmpPath("wsd_bad")));
}

TEST_CASE("wrinkles detect finds the wrinkles where the model expects them, not the eye", "[wrinkle][cli]") {
  const int S = 128;
  // the model: a population whose wrinkles lie near two horizontal lines
  LabeledCurveSet pop;
  pop.width = pop.height = S;
  Random rng(6);
  for (int i = 0; i < 40; ++i) {
    LabeledFace f;
    f.age = 30 + i;  // the count model needs several ages
    for (double r : {40.0, 80.0}) {
      LabeledWrinkle w;
      const double y = r + 1.5 * rng.normal(), x0 = 20 + 3 * rng.normal();
      w.controlPoints = {{x0, y}, {x0 + 25, y}, {x0 + 50, y}, {x0 + 75, y}};
      f.wrinkles.push_back(w);
    }
    pop.faces.push_back(f);
  }
  const std::string cj = tmpPath("wd_population.json"), model = tmpPath("wd_model");
  writeLabeledCurves(cj, pop);
  REQUIRE(run(cli() + " wrinkles train --curves " + cj + " --size 128x128x18 --sigma-s 4 --sigma-phi 1.5 --out " + model + " 2>/dev/null") == 0);
  // the image: the two wrinkles as dark valleys, a dark disk (an eye) elsewhere
  Image<std::uint8_t> img(S, S, 3);
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) {
      double v = 0.5;
      for (double r : {40.0, 80.0})
        if (x > 22 && x < 93) v -= 0.1 * std::exp(-std::pow(y + 0.5 - r, 2) / (2 * 1.4 * 1.4));
      const double dx = x + 0.5 - 100, dy = y + 0.5 - 110;
      if (dx * dx + dy * dy < 12 * 12) v -= 0.3;
      for (int c = 0; c < 3; ++c) img(std::size_t(x), std::size_t(y), std::size_t(c)) = std::uint8_t(std::lround(255 * linearToSrgb(float(v))));
    }
  const std::string png = tmpPath("wd_face.png"), out = tmpPath("wd_found.json"), overlay = tmpPath("wd_overlay.png");
  writePNG(png, ImageView<const std::uint8_t>(img.view()));
  REQUIRE(run(cli() + " wrinkles detect --image " + png + " --model " + model + " --out " + out + " --overlay " + overlay + " 2>/dev/null") == 0);
  REQUIRE(morphage_test::fileExists(overlay));
  auto precision = [&](const std::string& file, std::size_t& curves) {
    const LabeledCurveSet found = readLabeledCurves(file);
    REQUIRE(found.faces.size() == 1);
    curves = found.faces[0].wrinkles.size();
    std::size_t ok = 0, n = 0;
    for (const auto& w : found.faces[0].wrinkles)
      for (const auto& p : w.curve().resample(50)) {
        ok += (std::abs(p.y() - 40) <= 3 || std::abs(p.y() - 80) <= 3) && p.x() > 19 && p.x() < 96 ? 1 : 0;
        ++n;
      }
    return n ? double(ok) / double(n) : 0.0;
  };
  std::size_t nWith = 0, nWithout = 0;
  const double pWith = precision(out, nWith);
  CHECK(nWith == 2);
  CHECK(pWith >= 0.95);
  const std::string out2 = tmpPath("wd_found_noprior.json");
  REQUIRE(run(cli() + " wrinkles detect --image " + png + " --model " + model + " --out " + out2 + " --no-prior 2>/dev/null") == 0);
  const double pWithout = precision(out2, nWithout);
  INFO("precision with the prior " << pWith << " (" << nWith << " curves), without " << pWithout << " (" << nWithout << ")");
  CHECK(pWithout < pWith);
  // without a model (only with --no-prior): the same curves as with the model and --no-prior
  const std::string out4 = tmpPath("wd_found_nomodel.json");
  REQUIRE(run(cli() + " wrinkles detect --image " + png + " --no-prior --out " + out4 + " 2>/dev/null") == 0);
  CHECK(readLabeledCurves(out4).faces.at(0).wrinkles.size() == nWithout);
  CHECK(run(cli() + " wrinkles detect --image " + png + " --out " + tmpPath("wd_never2.json") + " 2>" + tmpPath("wd_err2.txt")) == 512);
  CHECK_THAT(morphage_test::readTestFile(tmpPath("wd_err2.txt")), Catch::Contains("--model"));
  // an image of another size: named, nothing written
  Image<std::uint8_t> small(64, 64, 3, 128);
  const std::string spng = tmpPath("wd_small.png"), err = tmpPath("wd_err.txt"), out3 = tmpPath("wd_never.json");
  writePNG(spng, ImageView<const std::uint8_t>(small.view()));
  CHECK(run(cli() + " wrinkles detect --image " + spng + " --model " + model + " --out " + out3 + " 2>" + err) == 256);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("64x64") && Catch::Contains("128x128"));
  CHECK(!morphage_test::fileExists(out3));
}
