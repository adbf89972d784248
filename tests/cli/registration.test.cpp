// The registration subcommands, driven exactly as users call them.
#include <morphage/geometry/surface_sampling.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/registration/mean_curvature_flow.hpp>

#include <morphage/io/json.hpp>

#include <fstream>
#include <string>

#include "registration/registration_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using namespace morphage_test;

TEST_CASE("morphage nicp: template topology and UVs kept, warped scan registered (mesh and cloud)", "[registration][cli][nicp]") {
  const regtest::Mesh face = regtest::loadFace();
  regtest::Mesh templ = regtest::subdivideMidpoint(face);
  regtest::Warp w;
  w.c = face.vertices.colwise().mean().transpose();
  w.size = regtest::bboxDiagonal(face.vertices);
  w.amp = 0.05;
  w.R = Eigen::AngleAxisd(0.25, Eigen::Vector3d(0.1, 1, 0.3).normalized()).toRotationMatrix();
  w.t = Eigen::Vector3d(-1, 2, 0.5);
  const regtest::Mesh truth = w.apply(templ);
  writeMesh(tmpPath("nicp_template.obj"), templ);
  writeMesh(tmpPath("nicp_target.ply"), w.apply(regtest::splitCentroids(regtest::splitCentroids(face))));
  TriangleMesh<double> cloud;
  cloud.vertices = sampleSurface(w.apply(face), 15000, std::uint64_t(4)).points;
  writeMesh(tmpPath("nicp_cloud.off"), cloud);
  {
    std::ofstream l(tmpPath("nicp_landmarks.txt"));
    l << "# template_vertex_index x y z\n";
    for (int i : {1, 152, 33, 263, 61, 291}) l << i << " " << truth.vertices(i, 0) << " " << truth.vertices(i, 1) << " " << truth.vertices(i, 2) << "\n";
  }
  const double diag = regtest::bboxDiagonal(truth.vertices);
  for (const std::string target : {"nicp_target.ply", "nicp_cloud.off"}) {
    const std::string cmd = "\"" + cli() + "\" nicp --template " + tmpPath("nicp_template.obj") + " --target " + tmpPath(target) +
                            " --out " + tmpPath("nicp_out.obj") + " --landmarks " + tmpPath("nicp_landmarks.txt") +
                            " --stiffness 50,20,5,2,0.8,0.5,0.35,0.2 --report " + tmpPath("nicp_report.json") + " 2>/dev/null";
    REQUIRE(run(cmd) == 0);
    const auto out = readMesh<double>(tmpPath("nicp_out.obj"));
    REQUIRE(out.vertices.rows() == templ.vertices.rows());
    CHECK(out.faces == templ.faces);
    REQUIRE(out.hasUVs());
    const double err = (out.vertices - truth.vertices).rowwise().norm().mean();
    INFO(target << ": mean error " << 100 * err / diag << "% of the diagonal");
    CHECK(err < 0.005 * diag);
    CHECK(regtest::flippedTriangles(out.vertices, truth.vertices, templ.faces) == 0);
    const morphage::JsonValue j = morphage::readJsonFile(tmpPath("nicp_report.json"));
    CHECK(j.at("levels").size() == 8);
    CHECK(j.at("levels")[0].at("stiffness").asDouble() == 50.0);
    CHECK(j.at("levels")[7].at("landmark_weight").asDouble() == 0.0);
  }
  // bad input: an index outside the template, a bad stiffness list
  {
    std::ofstream l(tmpPath("nicp_bad_landmarks.txt"));
    l << "99999 0 0 0\n";
  }
  CHECK(run("\"" + cli() + "\" nicp --template " + tmpPath("nicp_template.obj") + " --target " + tmpPath("nicp_cloud.off") +
            " --out " + tmpPath("x.obj") + " --landmarks " + tmpPath("nicp_bad_landmarks.txt") + " --quiet 2>/dev/null") != 0);
  CHECK(run("\"" + cli() + "\" nicp --template " + tmpPath("nicp_template.obj") + " --target " + tmpPath("nicp_cloud.off") +
            " --out " + tmpPath("x.obj") + " --stiffness 5,abc --quiet 2>/dev/null") != 0);
}

TEST_CASE("morphage smooth-depth and fit-sphere", "[registration][cli]") {
  // depth map with a hole, bool mask written by numpy when available, else uint8 by the library
  const std::size_t W = 24, H = 18;
  std::vector<double> D(W * H);
  std::vector<std::uint8_t> M(W * H, 1);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      D[y * W + x] = 100 + 5 * std::sin(0.4 * double(x)) + ((x * 7 + y * 13) % 5) * 0.3;
      if (x > 8 && x < 13 && y > 5 && y < 10) M[y * W + x] = 0;
    }
  writeNpy(tmpPath("depth.npy"), D.data(), {H, W});
  writeNpy(tmpPath("mask.npy"), M.data(), {H, W});
  if (havePeer("python:numpy"))
    REQUIRE(run("\"" + python() + "\" -c \"import numpy as np; np.save('" + tmpPath("mask_bool.npy") + "', np.load('" + tmpPath("mask.npy") +
                "').astype(bool))\"") == 0);
  else
    writeNpy(tmpPath("mask_bool.npy"), M.data(), {H, W});
  REQUIRE(run("\"" + cli() + "\" smooth-depth --in " + tmpPath("depth.npy") + " --mask " + tmpPath("mask_bool.npy") +
              " --iterations 100 --step 0.02 --out " + tmpPath("depth2.npy") + " 2>/dev/null") == 0);
  const auto D2 = readNpyMatrix<double>(tmpPath("depth2.npy"));
  REQUIRE(D2.rows() == Eigen::Index(H));
  REQUIRE(D2.cols() == Eigen::Index(W));
  Image<double> ref(W, H, 1, 0.0);
  Image<std::uint8_t> mk(W, H, 1, 0);
  for (std::size_t i = 0; i < D.size(); ++i) {
    ref.pixels()[i] = D[i];
    mk.pixels()[i] = M[i];
  }
  meanCurvatureFlow(ref.view(), ImageView<const std::uint8_t>(mk.view()));
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) CHECK(D2(Eigen::Index(y), Eigen::Index(x)) == Approx(ref(x, y)).epsilon(1e-12));
  CHECK(D2(7, 10) == D[7 * W + 10]);  // inside the hole: copied

  // fit-sphere
  PointMatrix<double> P(200, 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    const double t = 0.03 * double(i), p = 0.7 * std::sin(0.37 * double(i));
    P.row(i) << 1 + 12 * std::cos(t) * std::cos(p), 2 + 12 * std::sin(t) * std::cos(p), 3 + 12 * std::sin(p);
  }
  writeNpy(tmpPath("points.npy"), P.data(), {200, 3});
  REQUIRE(run("\"" + cli() + "\" fit-sphere --points " + tmpPath("points.npy") + " --out " + tmpPath("sphere.json") + " 2>/dev/null") == 0);
  const morphage::JsonValue j = morphage::readJsonFile(tmpPath("sphere.json"));
  CHECK(j.at("radius").asDouble() == Approx(12.0).epsilon(1e-9));
  CHECK(j.at("center")[0].asDouble() == Approx(1.0).epsilon(1e-9));
  CHECK(j.at("center")[2].asDouble() == Approx(3.0).epsilon(1e-9));
  CHECK(j.contains("iterations"));
  CHECK(j.contains("residual"));
  REQUIRE(run("\"" + cli() + "\" fit-sphere --points " + tmpPath("points.npy") + " --radius 15 --weight 1e8 --out " + tmpPath("sphere2.json") +
              " 2>/dev/null") == 0);
  CHECK(morphage::readJsonFile(tmpPath("sphere2.json")).at("radius").asDouble() == Approx(15.0).epsilon(1e-3));
}
