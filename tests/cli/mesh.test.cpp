// `morphage mesh stack` and `morphage pca instance`: the glue between registered meshes and a
// PCA model, checked against an independent reading of the OBJ files (numpy parsing the `v`
// lines) and against mean + basis (c * stddev).
#include <morphage/core/random.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/registration/generalized_procrustes.hpp>

#include <filesystem>

#include "support/test_support.hpp"

namespace {

// Writes `count` smooth deformations of the canonical face (same topology) as OBJ files.
std::vector<std::string> writeDeformedFaces(const std::string& dir, int count) {
  namespace fs = std::filesystem;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto face = morphage::readMesh<double>(morphage_test::dataPath("canonical_face.obj"));
  morphage::Random rng(11);
  std::vector<std::string> paths;
  for (int k = 0; k < count; ++k) {
    morphage::TriangleMesh<double> m = face;
    const double a = rng.normal() * 0.3, b = rng.normal() * 0.2, c = rng.normal() * 0.5;
    for (Eigen::Index i = 0; i < m.vertices.rows(); ++i) {
      const double x = m.vertices(i, 0), y = m.vertices(i, 1);
      m.vertices(i, 2) += a * std::sin(0.2 * x) + b * std::cos(0.15 * y);
      m.vertices(i, 0) += c * 0.01 * x * y;
    }
    // A rigid motion per face, so Procrustes has something to undo.
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
    for (Eigen::Index i = 0; i < m.vertices.rows(); ++i)
      m.vertices.row(i) = (R * m.vertices.row(i).transpose() + Eigen::Vector3d(k, -2.0 * k, 0.5)).transpose();
    paths.push_back(dir + "/face" + std::to_string(k) + ".obj");
    morphage::writeMesh(paths.back(), m);
  }
  return paths;
}

}  // namespace

TEST_CASE("mesh stack equals numpy's reading of the OBJ vertices; pca instance inverts pca project",
          "[cli][mesh][model]") {
  if (!morphage_test::havePeer("python:numpy")) return;
  namespace fs = std::filesystem;
  const std::string dir = morphage_test::tmpPath("mesh_stack");
  const auto paths = writeDeformedFaces(dir, 6);
  std::string list;
  for (const auto& p : paths) list += " '" + p + "'";
  const std::string X = dir + "/X.npy";
  REQUIRE(morphage_test::run(morphage_test::cli() + " mesh stack --quiet --meshes" + list + " --out '" + X + "'") == 0);

  // Independent: numpy parses the 'v' lines of each file and stacks them.
  const std::string script = dir + "/check.py";
  morphage_test::writeTestFile(script, R"(import sys, numpy as np
X = np.load(sys.argv[1])
rows = []
for p in sys.argv[2:]:
    v = [list(map(float, l.split()[1:4])) for l in open(p) if l.startswith('v ')]
    rows.append(np.array(v).reshape(-1))
R = np.array(rows)
assert X.shape == R.shape, (X.shape, R.shape)
err = np.abs(X - R).max() / np.abs(R).max()
assert err <= 1e-12, err
print('ok', err)
)");
  REQUIRE(morphage_test::run("\"" + morphage_test::python() + "\" '" + script + "' '" + X + "'" + list) == 0);

  // Procrustes-aligned stack: every row aligned to the common mean (rigid), the same as the
  // library's generalizedProcrustes on the same shapes.
  const std::string Xa = dir + "/Xa.npy";
  REQUIRE(morphage_test::run(morphage_test::cli() + " mesh stack --quiet --align procrustes --meshes" + list +
                             " --out '" + Xa + "'") == 0);
  const auto A = morphage::readNpyMatrix<double>(Xa);
  std::vector<morphage::PointMatrix<double>> shapes;
  for (const auto& p : paths) shapes.push_back(morphage::readMesh<double>(p).vertices);
  const auto gpa = morphage::generalizedProcrustes(shapes);
  CHECK(gpa.converged);
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    const Eigen::RowVectorXd ref = Eigen::Map<const Eigen::RowVectorXd>(gpa.aligned[k].data(), A.cols());
    CHECK((A.row(Eigen::Index(k)) - ref).cwiseAbs().maxCoeff() <= 1e-9 * ref.cwiseAbs().maxCoeff());
  }

  // pca build -> project -> instance reproduces mean + basis (c * stddev) and the input meshes.
  const std::string model = dir + "/model";
  REQUIRE(morphage_test::run(morphage_test::cli() + " pca build --quiet --samples '" + Xa + "' --out-dir '" + model + "'") == 0);
  const std::string C = dir + "/C.npy";
  REQUIRE(morphage_test::run(morphage_test::cli() + " pca project --model '" + model + "' --samples '" + Xa + "' --out '" + C + "'") == 0);
  const std::string out = dir + "/instances";
  REQUIRE(morphage_test::run(morphage_test::cli() + " pca instance --model '" + model + "' --coefficients '" + C +
                             "' --template '" + paths[0] + "' --out-dir '" + out + "'") == 0);
  const auto mean = morphage::readNpyVector<double>(model + "/mean.npy");
  const auto basis = morphage::readNpyMatrix<double>(model + "/basis.npy");
  const auto sd = morphage::readNpyVector<double>(model + "/stddev.npy");
  const auto coeffs = morphage::readNpyMatrix<double>(C);
  const auto templ = morphage::readMesh<double>(paths[0]);
  for (Eigen::Index k = 0; k < coeffs.rows(); ++k) {
    const std::string f = out + "/instance_000" + std::to_string(k) + ".obj";
    REQUIRE(fs::exists(f));
    const auto m = morphage::readMesh<double>(f);
    CHECK(m.faces == templ.faces);
    const Eigen::VectorXd expect = mean + basis * coeffs.row(k).transpose().cwiseProduct(sd);
    const Eigen::VectorXd got = Eigen::Map<const Eigen::VectorXd>(m.vertices.data(), m.vertices.size());
    CHECK((got - expect).cwiseAbs().maxCoeff() <= 1e-12 * expect.cwiseAbs().maxCoeff());
    CHECK((got - A.row(k).transpose()).cwiseAbs().maxCoeff() <= 1e-9 * expect.cwiseAbs().maxCoeff());
  }

  // Bad input: a mesh of another topology, a wrong coefficient width; nothing is written.
  auto other = morphage::readMesh<double>(paths[1]);
  other.faces.row(0).reverseInPlace();
  morphage::writeMesh(dir + "/other.obj", other);
  const std::string bad = dir + "/bad.npy";
  CHECK(morphage_test::run(morphage_test::cli() + " mesh stack --quiet --meshes '" + paths[0] + "' '" + dir +
                           "/other.obj' --out '" + bad + "' 2>/dev/null") != 0);
  CHECK_FALSE(fs::exists(bad));
  morphage::writeNpy(dir + "/C2.npy", Eigen::MatrixXd::Zero(2, coeffs.cols() + 1));
  CHECK(morphage_test::run(morphage_test::cli() + " pca instance --model '" + model + "' --coefficients '" + dir +
                           "/C2.npy' --template '" + paths[0] + "' --out-dir '" + dir + "/none' 2>/dev/null") != 0);
  CHECK_FALSE(fs::exists(dir + "/none"));
}
