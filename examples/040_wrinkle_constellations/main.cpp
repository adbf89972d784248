// Wrinkle constellations (thesis 5.2-5.4, 6.3, Figures 5.5-5.7, 5.10, 6.8): trains the
// occurrence, distance and length maps and the count model from SYNTHETIC labeled curves on
// the MediaPipe canonical face texture layout, then samples constellations for ages 40, 60
// and 80 with their occupied areas.
//
//   example_040_wrinkle_constellations [out_dir] [canonical_face.obj]
//
// Writes occurrence_hsv.png, distance_map.png, length_map.png, training_face.png and
// constellation_{40,60,80}.png. The OBJ (default tests/data/canonical_face.obj) is only used to
// draw the mesh's UV layout as the background; without it the background is the density.
#include <morphage/io/image_io.hpp>
#include <morphage/wrinkle/constellation_picture.hpp>
#include <morphage/wrinkle/rejection_wrinkle_sampler.hpp>
#include <morphage/synth/synthetic_curves.hpp>
#include <morphage/wrinkle/wrinkle_model.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <filesystem>
#include <vector>

using namespace morphage;

namespace {

// The UV triangles of an OBJ with per-vertex `vt` (v up) as texture pixels (v down).
std::vector<std::array<Eigen::Vector2d, 3>> uvTriangles(const std::string& path, int W, int H) {
  std::ifstream in(path);
  std::vector<Eigen::Vector2d> vt;
  std::vector<std::array<Eigen::Vector2d, 3>> tris;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "vt") {
      double u, v;
      s >> u >> v;
      vt.emplace_back(u * W, (1 - v) * H);
    } else if (tag == "f") {
      std::array<int, 3> idx{};
      for (int k = 0; k < 3; ++k) {
        std::string c;
        s >> c;
        const auto slash = c.find('/');
        const std::string t = slash == std::string::npos ? c : c.substr(slash + 1, c.find('/', slash + 1) - slash - 1);
        idx[std::size_t(k)] = std::atoi((t.empty() ? c : t).c_str()) - 1;
      }
      bool ok = true;
      for (int k : idx) ok = ok && k >= 0 && k < int(vt.size());
      if (ok) tris.push_back({vt[std::size_t(idx[0])], vt[std::size_t(idx[1])], vt[std::size_t(idx[2])]});
    }
  }
  return tris;
}

Image<std::uint8_t> layoutBackground(const std::vector<std::array<Eigen::Vector2d, 3>>& tris, int W, int H) {
  Image<std::uint8_t> img(std::size_t(W), std::size_t(H), 3, 235);
  for (const auto& t : tris)
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector2d a = t[std::size_t(e)], b = t[std::size_t((e + 1) % 3)];
      const int n = int((b - a).norm()) + 2;
      for (int k = 0; k <= n; ++k) {
        const Eigen::Vector2d p = a + (b - a) * (double(k) / n);
        const int x = int(p.x()), y = int(p.y());
        if (x >= 0 && y >= 0 && x < W && y < H)
          for (int c = 0; c < 3; ++c) img(std::size_t(x), std::size_t(y), std::size_t(c)) = 185;
      }
    }
  return img;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string out = argc > 1 ? argv[1] : "out";
  const std::string obj = argc > 2 ? argv[2] : "tests/data/canonical_face.obj";
  std::filesystem::create_directories(out);
  const int W = 512, H = 512;
  try {
    // 1. SYNTHETIC training data: ~520 faces aged 20-85.
    SyntheticCurveGenerator::Options go;
    go.width = W;
    go.height = H;
    const SyntheticCurveGenerator gen(go);
    const LabeledCurveSet set = gen.population(520, 20, 85, 2026);
    std::printf("synthetic training set: %zu faces, %zu curves\n", set.faces.size(), set.numWrinkles());

    // 2. The model (thesis settings: sigma_s = 10 px, sigma_phi = 2 bins, 36 angle bins).
    const WrinkleModel model = WrinkleModel::train(set);
    std::printf("count model: mean %.1f / %.1f / %.1f at 40 / 60 / 80, length trend %.2f px/year\n",
                model.count.mean(40), model.count.mean(60), model.count.mean(80), model.maps.lengthSlope);

    const auto tris = uvTriangles(obj, W, H);
    auto background = [&] {
      return tris.empty() ? ConstellationPicture::densityBackground(model.occurrence) : layoutBackground(tris, W, H);
    };
    writePNG(out + "/occurrence_hsv.png", model.occurrence.hsvPicture());
    writePNG(out + "/distance_map.png", ConstellationPicture::mapPicture(model.maps.distance, W, H));
    writePNG(out + "/length_map.png", ConstellationPicture::mapPicture(model.maps.length, W, H));
    {
      // One training face of age ~70, for comparison.
      Image<std::uint8_t> img = background();
      for (const auto& f : set.faces)
        if (f.age >= 68 && f.wrinkles.size() >= 10) {
          std::vector<BezierBand<double>> c;
          for (const auto& w : f.wrinkles) c.push_back(w.curve());
          const std::uint8_t blue[3] = {30, 60, 220};
          ConstellationPicture::draw(img, c, nullptr, 1.0, 0.0, 2.0, blue);
          break;
        }
      writePNG(out + "/training_face.png", img);
    }

    // 3. Sampled constellations (Algorithm 3) with occupied areas.
    const RejectionWrinkleSampler sampler(model.occurrence, model.maps, model.count);
    for (int age : {40, 60, 80}) {
      const auto r = sampler.sample(age, std::uint64_t(age));
      std::vector<BezierBand<double>> curves;
      for (const auto& w : r.wrinkles) curves.push_back(w.curve);
      Image<std::uint8_t> img = background();
      ConstellationPicture::draw(img, curves, &model.maps, sampler.options().separation, 0.45, 2.0);
      writePNG(out + "/constellation_" + std::to_string(age) + ".png", img);
      std::printf("age %d: %zu wrinkles (requested %d, %ld attempts)\n", age, r.wrinkles.size(), r.report.requested,
                  r.report.attempts);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
