// The PCA model directory (model/io/pca_model_dir.hpp): written as a unit, read back exactly,
// read by numpy as the same arrays, and refused with the file and the reason for a version this
// morphage does not know, an unknown model.json member and arrays that disagree.
#include <morphage/model/io/pca_model_dir.hpp>

#include <filesystem>

#include "support/test_support.hpp"

namespace {

morphage::PCAModel<double> pcaDirModel() {
  Eigen::MatrixXd Q = Eigen::MatrixXd::Random(12, 3);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Q);
  const Eigen::MatrixXd U = qr.householderQ() * Eigen::MatrixXd::Identity(12, 3);
  return morphage::PCAModel<double>(Eigen::VectorXd::LinSpaced(12, -1, 1), U, Eigen::Vector3d(3, 2, 0.5), 0.01);
}

std::string pcaDirError(const std::string& dir) {
  try {
    morphage::loadPCAModelDir(dir);
  } catch (const morphage::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("PCA model directory: round trip, numpy peer, versions and unknown members refused", "[model][io]") {
  namespace fs = std::filesystem;
  const std::string dir = morphage_test::tmpPath("pca_model_dir");
  fs::remove_all(dir);
  const auto model = pcaDirModel();
  morphage::PCAModelDirInfo info;
  info.samples = 40;
  info.unbiased = false;
  morphage::savePCAModelDir(dir, model, info);
  morphage::PCAModelDirInfo back;
  const auto m = morphage::loadPCAModelDir(dir, &back);
  CHECK(m.mean() == model.mean());
  CHECK(m.basis() == model.basis());
  CHECK(m.stddev() == model.stddev());
  CHECK(m.noiseVariance() == model.noiseVariance());
  CHECK(back.samples == 40);
  CHECK_FALSE(back.unbiased);
  CHECK(morphage::isPCAModelDir(dir));

  if (morphage_test::havePeer("python:numpy")) {  // numpy reads the basis as the same n x k matrix
    morphage_test::writeTestFile(dir + "/../pca_dir_check.py",
                                 "import numpy as np, sys\nd = sys.argv[1]\nB = np.load(d + '/basis.npy')\nm = np.load(d + '/mean.npy')\n"
                                 "assert B.shape == (12, 3) and m.shape == (12,)\nassert abs(B.T @ B - np.eye(3)).max() < 1e-12\n"
                                 "assert abs(m[0] + 1) < 1e-15 and abs(m[-1] - 1) < 1e-15\n");
    CHECK(morphage_test::run("\"" + morphage_test::python() + "\" '" + dir + "/../pca_dir_check.py' '" + dir + "'") == 0);
  }

  const std::string json = morphage::readFileBytes(dir + "/model.json");
  auto withJson = [&](const std::string& text) { morphage_test::writeTestFile(dir + "/model.json", text); };
  withJson("{\"format\": \"morphage-pca\", \"version\": 99, \"dimension\": 12, \"components\": 3}");
  CHECK(pcaDirError(dir).find("version 99") != std::string::npos);
  CHECK(pcaDirError(dir).find("model.json") != std::string::npos);
  withJson("{\"format\": \"morphage-pca\", \"version\": 1, \"noiseVarianse\": 0.1}");
  CHECK(pcaDirError(dir).find("noiseVarianse") != std::string::npos);
  withJson("{\"format\": \"morphage-pca\", \"version\": 1, \"components\": 4}");
  CHECK(pcaDirError(dir).find("says") != std::string::npos);
  withJson(json);
  morphage::writeNpy(dir + "/stddev.npy", Eigen::VectorXd(Eigen::Vector2d(1, 2)));
  CHECK(pcaDirError(dir).find("basis.npy") != std::string::npos);
  fs::remove_all(dir);
  CHECK_THROWS_AS(morphage::loadPCAModelDir(dir), morphage::IOError);
}
