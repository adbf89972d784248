// `morphage model import`: an eos .bin (written by the library's encoder, whose layout the model
// tests check byte by byte) and a BFM-2009-layout .mat written by scipy.io.savemat become one
// statismo .h5 file whose groups hold the same models; `info` names what a .bin holds.
#include <morphage/model/io/eos_model.hpp>
#include <morphage/model/io/statismo_hdf5.hpp>

#include <Eigen/QR>

#include <filesystem>
#include <fstream>

#include "support/test_support.hpp"

namespace {

morphage::PCAModel<double> importTestModel(Eigen::Index n, Eigen::Index k, unsigned seed) {
  std::srand(seed);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Random(n, k);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(R);
  const Eigen::MatrixXd U = qr.householderQ() * Eigen::MatrixXd::Identity(n, k);
  Eigen::VectorXd sd(k);
  for (Eigen::Index i = 0; i < k; ++i) sd(i) = 3.0 / double(i + 1);
  return morphage::PCAModel<double>(Eigen::VectorXd::Random(n), U, sd);
}

void requireSameModel(const morphage::PCAModel<double>& a, const morphage::PCAModel<double>& b, double tol) {
  REQUIRE(a.dimension() == b.dimension());
  REQUIRE(a.numComponents() == b.numComponents());
  CHECK((a.mean() - b.mean()).cwiseAbs().maxCoeff() < tol);
  CHECK((a.basis() - b.basis()).cwiseAbs().maxCoeff() < tol);
  CHECK((a.stddev() - b.stddev()).cwiseAbs().maxCoeff() < tol * a.stddev().maxCoeff());
}

}  // namespace

TEST_CASE("model import: an eos model becomes a statismo file with shape and colour", "[cli][model][import]") {
  namespace fs = std::filesystem;
  const std::string d = morphage_test::freshTmpDir("cli_model_import");
  morphage::EosModel m;
  m.shape = importTestModel(12, 3, 1);
  m.color = importTestModel(12, 2, 2);
  m.triangles.resize(2, 3);
  m.triangles << 0, 1, 2, 1, 3, 2;
  m.version = 4;
  {
    std::ofstream f(d + "/sfm.bin", std::ios::binary);
    const std::string bytes = morphage::encodeEosModel(m, 4);
    f.write(bytes.data(), std::streamsize(bytes.size()));
  }
  REQUIRE(morphage_test::run(morphage_test::cli() + " -q model import " + d + "/sfm.bin --out " + d + "/sfm.h5") == 0);
  const auto shape = morphage::readStatismoModel<double>(d + "/sfm.h5", "shape");
  const auto color = morphage::readStatismoModel<double>(d + "/sfm.h5", "color");
  requireSameModel(shape.model, m.shape, 1e-6);  // eos stores float32
  requireSameModel(color.model, *m.color, 1e-6);
  CHECK(shape.cells.rows() == 2);
  CHECK(shape.points.rows() == 4);
  REQUIRE(morphage_test::run(morphage_test::cli() + " info --json " + d + "/sfm.bin > " + d + "/info.json") == 0);
  CHECK(morphage_test::readTestFile(d + "/info.json").find("\"eos model\"") != std::string::npos);
  // A truncated file: exit 1, nothing written.
  {
    const std::string bytes = morphage::encodeEosModel(m, 4);
    std::ofstream f(d + "/cut.bin", std::ios::binary);
    f.write(bytes.data(), std::streamsize(bytes.size() / 2));
  }
  CHECK(morphage_test::run(morphage_test::cli() + " -q model import " + d + "/cut.bin --out " + d + "/cut.h5 2>/dev/null") == 256);
  CHECK_FALSE(fs::exists(d + "/cut.h5"));
  CHECK(morphage_test::run(morphage_test::cli() + " -q model import " + d + "/sfm.bin --out " + d + "/x.npy 2>/dev/null") == 512);
}

TEST_CASE("model import: a BFM-2009-layout .mat from scipy (standard deviations, 1-based triangles)", "[cli][model][import]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const std::string d = morphage_test::freshTmpDir("cli_model_import_bfm");
  morphage_test::writeTestFile(d + "/mk.py",
                               "import numpy as np, scipy.io, sys\n"
                               "rng = np.random.default_rng(3)\n"
                               "n = 3 * 5\n"
                               "U = np.linalg.qr(rng.standard_normal((n, 4)))[0]\n"
                               "scipy.io.savemat(sys.argv[1], {'shapeMU': rng.standard_normal((n, 1)) * 1e4, 'shapePC': U,\n"
                               "  'shapeEV': np.array([[40.0], [20.0], [10.0], [5.0]]), 'texMU': rng.uniform(0, 255, (n, 1)),\n"
                               "  'texPC': U[:, :2], 'texEV': np.array([[30.0], [15.0]]),\n"
                               "  'tl': np.array([[1, 2, 3], [2, 4, 3], [3, 4, 5]], dtype=np.float64)})\n"
                               "np.save(sys.argv[2], U)\n");
  REQUIRE(morphage_test::run("\"" + morphage_test::python() + "\" " + d + "/mk.py " + d + "/01_MorphableModel.mat " + d + "/U.npy") == 0);
  REQUIRE(morphage_test::run(morphage_test::cli() + " -q model import " + d + "/01_MorphableModel.mat --out " + d + "/bfm.h5") == 0);
  const auto shape = morphage::readStatismoModel<double>(d + "/bfm.h5", "shape");
  CHECK(shape.model.numComponents() == 4);
  CHECK(std::abs(shape.model.stddev()(0) - 40.0) < 1e-9);  // shapeEV are standard deviations
  CHECK(std::abs(shape.model.stddev()(3) - 5.0) < 1e-9);
  CHECK(shape.cells.rows() == 3);
  CHECK(shape.cells.minCoeff() == 0);  // 1-based in the file
  CHECK(shape.cells.maxCoeff() == 4);
  const auto color = morphage::readStatismoModel<double>(d + "/bfm.h5", "color");
  CHECK(std::abs(color.model.stddev()(0) - 30.0 / 255.0) < 1e-9);  // colours scaled to [0, 1]
}
