// A small SYNTHETIC aging population with known effects, for the aging tests and benchmark.
#pragma once

#include <morphage/geometry/subdivide.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/json.hpp>
#include <morphage/io/obj.hpp>
#include <morphage/synth/synthetic_curves.hpp>
#include <morphage/wrinkle/io/labeled_curves_json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

namespace morphage_test {

/// Writes a SYNTHETIC population of `n` faces to `dir` (the format of aging_model_builder.hpp) on
/// the canonical face (tests/data/canonical_face.obj, path `canonicalFace`) (midpoint-subdivided `subdivisions` times): identity = 3 smooth random fields, age sags
/// the lower face and darkens/yellows the texture, weight inflates the cheeks; skulls/<id>.obj is a
/// bone proxy (the template 0.5 cm behind plus the identity fields only).
inline std::string writeAgingPopulation(const std::string& canonicalFace, const std::string& dir, int n, int subdivisions = 0,
                                        int textureSize = 32) {
  using namespace morphage;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/meshes");
  std::filesystem::create_directories(dir + "/textures");
  std::filesystem::create_directories(dir + "/skulls");
  TriangleMesh<double> t = readOBJ<double>(canonicalFace);
  for (int k = 0; k < subdivisions; ++k) t = subdivideMidpoint(t);
  writeOBJ(dir + "/template.obj", t);
  TriangleMesh<double> skullT = t;  // bone proxy: the face 0.5 cm behind, carrying the identity only
  skullT.vertices.col(2).array() -= 0.5;
  writeOBJ(dir + "/skull_template.obj", skullT);
  Random rng(7);
  std::ofstream csv(dir + "/attributes.csv");
  csv << "id,age,weight\n";
  JsonValue faces = JsonValue::array();
  for (int i = 0; i < n; ++i) {
    const double age = 20 + 65.0 * (i + 0.5) / n, weight = 50 + 60 * rng.uniform();
    const double c[3] = {rng.normal(), rng.normal(), rng.normal()};
    TriangleMesh<double> m = t, k = skullT;
    const double ta = std::pow((age - 20) / 65.0, 1.2), tw = (weight - 50) / 60;
    for (Eigen::Index v = 0; v < m.vertices.rows(); ++v) {
      const Eigen::Vector3d p = t.vertices.row(v).transpose();
      const double lower = std::exp(-std::pow((p.y() + 5) / 3.0, 2)) * std::min(1.0, std::abs(p.x()) / 4);
      const double cheek = std::exp(-(std::pow(std::abs(p.x()) - 4.5, 2) + std::pow(p.y() + 1, 2)) / 6.0);
      Eigen::Vector3d d(0.3 * c[0] * std::sin(p.y() / 3), 0.3 * c[1] * std::cos(p.x() / 4), 0.2 * c[2] * p.x() * p.y() / 40);
      k.vertices.row(v) += d.transpose();
      d.y() -= 0.8 * ta * lower;
      d.z() += 0.6 * tw * cheek;
      m.vertices.row(v) += d.transpose();
    }
    char id[16];
    std::snprintf(id, sizeof id, "p%03d", i);
    writeOBJ(dir + "/meshes/" + id + ".obj", m);
    writeOBJ(dir + "/skulls/" + id + ".obj", k);
    Image<std::uint8_t> tex{std::size_t(textureSize), std::size_t(textureSize), 3};
    const std::size_t T = std::size_t(textureSize);
    for (std::size_t y = 0; y < T; ++y)
      for (std::size_t x = 0; x < T; ++x) {
        const double base[3] = {0.8 - 0.1 * ta, 0.62 - 0.08 * ta, 0.52 - 0.12 * ta};
        for (std::size_t k = 0; k < 3; ++k)
          tex(x, y, k) = std::uint8_t(std::lround(255 * std::clamp(base[k] + 0.03 * rng.normal() + 0.05 * double(y) / double(T), 0.0, 1.0)));
      }
    writePNG(dir + "/textures/" + id + ".png", tex.view());
    csv << id << "," << age << "," << weight << "\n";
    JsonValue f = JsonValue::object();
    f.set("id", id);
    f.set("mesh", std::string("meshes/") + id + ".obj");
    f.set("texture", std::string("textures/") + id + ".png");
    f.set("skull", std::string("skulls/") + id + ".obj");
    faces.push_back(f);
  }
  SyntheticCurveGenerator::Options go;
  go.width = go.height = 128;
  writeLabeledCurves(dir + "/curves.json", SyntheticCurveGenerator(go).population(60, 20, 85, 3));
  Image<std::uint8_t> skin(32, 32, 1);
  for (std::size_t k = 0; k < skin.size(); ++k) skin.data()[k] = std::uint8_t(128 + 40 * std::sin(double(k) * 0.7));
  writePNG(dir + "/skin.png", skin.view());
  JsonValue pop = JsonValue::object();
  pop.set("synthetic", true);
  pop.set("generator", "tests/aging/age_progression.test.cpp");
  pop.set("template", "template.obj");
  pop.set("skull_template", "skull_template.obj");
  pop.set("attributes", "attributes.csv");
  pop.set("curves", "curves.json");
  pop.set("skin_detail", "skin.png");
  pop.set("faces", faces);
  writeJsonFile(dir + "/population.json", pop);
  return dir;
}

}  // namespace morphage_test
