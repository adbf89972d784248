// The `morphage pca` and `morphage ridge` commands, driven as users drive them, against numpy,
// h5py and the statismo reader: builds, projections (also of a statismo file, by group),
// samples, options, and exit codes on bad input.
#include <morphage/core/random.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/model/pca_model.hpp>
#if MORPHAGE_HAVE_HDF5
#include <morphage/model/io/statismo_hdf5.hpp>
#endif

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "model/model_support.hpp"
#include "support/test_support.hpp"

using modeltest::RowMatrixd;
using modeltest::spectrumData;
using modeltest::writeScript;
using morphage_test::cli;
using morphage_test::python;
using morphage_test::run;
using morphage_test::tmpPath;

#if MORPHAGE_HAVE_HDF5
TEST_CASE("statismo HDF5: morphage pca project --group reads a Basel-2017-layout file like numpy",
          "[model][io][hdf5][cli]") {
  if (!morphage_test::havePeer("python:h5py")) return;
  const std::string h5 = tmpPath("cli_bfm2017_like.h5");
  REQUIRE(modeltest::writeBfm2017LikeFile("cli", h5, tmpPath("cli_bfm_Y.npy"), tmpPath("cli_bfm_C_")) == 0);
  REQUIRE(run(cli() + " pca project --model " + h5 + " --group expression --samples " + tmpPath("cli_bfm_Y.npy") +
              " --out " + tmpPath("cli_bfm_C_cli.npy")) == 0);
  const auto Ccli = morphage::readNpyMatrix<double>(tmpPath("cli_bfm_C_cli.npy"));
  const auto Cexp = morphage::readNpyMatrix<double>(tmpPath("cli_bfm_C_expression.npy"));
  CHECK((Ccli - Cexp).cwiseAbs().maxCoeff() < 1e-9 * std::max(1.0, Cexp.cwiseAbs().maxCoeff()));
}

TEST_CASE("statismo HDF5: files morphage writes are read correctly by h5py", "[model][io][hdf5][cli]") {
  if (!morphage_test::havePeer("python:h5py")) return;
  morphage::Random rng(5);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X(30, 3 * 20);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = rng.normal() * (1 + i % 7);
  morphage::writeNpy(tmpPath("h5_X.npy"), X);
  const std::string out = tmpPath("morphage_model.h5");
  REQUIRE(run(cli() + " pca build --quiet --samples " + tmpPath("h5_X.npy") + " --out " + out + " --group shape --unbiased") == 0);
  const std::string chk = writeScript("check_h5.py", R"(
import h5py, numpy as np, sys
X = np.load(sys.argv[2])
with h5py.File(sys.argv[1], 'r') as f:
    assert int(f['version/majorVersion'][()]) == 0 and int(f['version/minorVersion'][()]) == 9
    B = f['shape/model/pcaBasis'][()]; var = f['shape/model/pcaVariance'][()]; mu = f['shape/model/mean'][()]
    noise = float(f['shape/model/noiseVariance'][()])
assert B.shape == (60, 29), B.shape
assert np.abs(B.T @ B - np.eye(29)).max() < 1e-9
assert np.abs(mu - X.mean(0)).max() < 1e-12
s = np.linalg.svd(X - X.mean(0), compute_uv=False)[:29]
assert np.abs(var - s**2 / 29).max() < 1e-9 * var.max()   # 1/(m-1), statismo's convention
assert noise >= 0
print('ok')
)");
  CHECK(run(python() + " " + chk + " " + out + " " + tmpPath("h5_X.npy")) == 0);
}
#endif

TEST_CASE("morphage pca build/project/sample agree with numpy", "[model][pca][cli]") {
  if (!morphage_test::havePeer("python:numpy")) return;
  using morphage_test::tmpPath;
  const RowMatrixd X = spectrumData(70, 240, 6.0, 99);
  const RowMatrixd Y = spectrumData(9, 240, 1.0, 100);
  morphage::writeNpy(tmpPath("pca_X.npy"), X);
  morphage::writeNpy(tmpPath("pca_Y.npy"), Y);
  const std::string dir = tmpPath("pca_model_dir");
  REQUIRE(morphage_test::run(morphage_test::cli() + " pca build --quiet --samples " + tmpPath("pca_X.npy") + " --out-dir " + dir) == 0);
  REQUIRE(morphage_test::run(morphage_test::cli() + " pca project --model " + dir + " --samples " + tmpPath("pca_Y.npy") +
                             " --out " + tmpPath("pca_C.npy")) == 0);
  REQUIRE(morphage_test::run(morphage_test::cli() + " pca sample --model " + dir + " --count 5 --seed 3 --out " +
                             tmpPath("pca_S.npy")) == 0);
  const std::string script = writeScript("pca_check.py", R"(
import numpy as np, sys
X = np.load(sys.argv[1]); Y = np.load(sys.argv[2]); d = sys.argv[3]
mean = np.load(d + '/mean.npy'); B = np.load(d + '/basis.npy'); sd = np.load(d + '/stddev.npy')
C = np.load(sys.argv[4]); S = np.load(sys.argv[5])
m = X.shape[0]
Xc = X - X.mean(0)
u, s, vt = np.linalg.svd(Xc, full_matrices=False)
ref = s / np.sqrt(m)
k = len(sd)
assert k == m - 1, k
assert np.abs(mean - X.mean(0)).max() <= 1e-12 * np.abs(X).max()
rel = np.abs(sd - ref[:k]) / ref[:k]
assert rel.max() < 1e-9, rel.max()
# principal angles between span(B) and numpy's leading k right singular vectors
for j in (1, k // 2, k):
    R = B[:, :j] - vt[:j].T @ (vt[:j] @ B[:, :j])
    assert np.linalg.norm(R, 2) < 1e-9, (j, np.linalg.norm(R, 2))
Cref = ((Y - mean) @ B) / sd
assert np.abs(C - Cref).max() < 1e-9 * max(1, np.abs(Cref).max())
Cnp = ((Y - X.mean(0)) @ vt[:k].T) / ref[:k]
# sign-free comparison with numpy's own basis
assert np.abs(np.abs(C) - np.abs(Cnp)).max() < 1e-6 * max(1, np.abs(Cnp).max()), np.abs(np.abs(C) - np.abs(Cnp)).max()
assert S.shape == (5, X.shape[1])
alpha = ((S - mean) @ B) / sd
assert np.allclose(S, mean + alpha @ (B * sd).T, atol=1e-8)
print('ok')
)");
  CHECK(morphage_test::run(morphage_test::python() + " " + script + " " + tmpPath("pca_X.npy") + " " + tmpPath("pca_Y.npy") +
                           " " + dir + " " + tmpPath("pca_C.npy") + " " + tmpPath("pca_S.npy")) == 0);
  // Options spelled as in the issue.
  REQUIRE(morphage_test::run(morphage_test::cli() + " pca build --quiet --samples " + tmpPath("pca_X.npy") + " --out-dir " +
                             dir + "_k --components 7 --unbiased") == 0);
  const Eigen::VectorXd sd7 = morphage::readNpyVector<double>(dir + "_k/stddev.npy");
  const Eigen::VectorXd sdAll = morphage::readNpyVector<double>(dir + "/stddev.npy");
  REQUIRE(sd7.size() == 7);
  CHECK(sd7.isApprox(sdAll.head(7) * std::sqrt(70.0 / 69.0), 1e-12));
  REQUIRE(morphage_test::run(morphage_test::cli() + " pca build --quiet --samples " + tmpPath("pca_X.npy") + " --out-dir " +
                             dir + "_v --variance 0.5") == 0);
  CHECK(morphage::readNpyVector<double>(dir + "_v/stddev.npy").size() < 10);
  // Bad input gives exit code 1 and a message, not a crash.
  CHECK(morphage_test::run(morphage_test::cli() + " pca project --model " + dir + " --samples " + tmpPath("pca_X.npy") +
                           " --out " + tmpPath("pca_bad.npy") + " 2>/dev/null") == 0);
  morphage::writeNpy(tmpPath("pca_wrong.npy"), RowMatrixd::Ones(3, 5));
  CHECK(morphage_test::run(morphage_test::cli() + " pca project --model " + dir + " --samples " + tmpPath("pca_wrong.npy") +
                           " --out " + tmpPath("pca_bad.npy") + " 2>/dev/null") != 0);
}

TEST_CASE("morphage ridge: closed form and auto lambda against numpy", "[model][ridge][cli]") {
  if (!morphage_test::havePeer("python:numpy")) return;
  const std::string gen = writeScript("ridge_check.py", R"(
import numpy as np, sys, subprocess, json
cli, tmp = sys.argv[1], sys.argv[2]
rng = np.random.default_rng(11)
p, mf, ms = 23, 9, 5
A = rng.standard_normal((p, mf)); B = A @ rng.standard_normal((mf, ms)) + 0.3 * rng.standard_normal((p, ms))
np.save(tmp + '/ridge_A.npy', A); np.save(tmp + '/ridge_B.npy', B)
def closed(lam):   # thesis notation: columns are samples
    a, b = A.T, B.T
    return b @ np.linalg.solve(a.T @ a + lam * np.eye(p), a.T)
out = subprocess.run([cli, 'ridge', '--from', tmp + '/ridge_A.npy', '--to', tmp + '/ridge_B.npy', '--lambda', '2.5',
                      '--out', tmp + '/ridge_M.npy'], check=True, capture_output=True, text=True)
M = np.load(tmp + '/ridge_M.npy'); Mref = closed(2.5)
assert M.shape == (ms, mf), M.shape
assert np.abs(M - Mref).max() <= 1e-9 * np.abs(Mref).max()
def loo(lam):
    e = 0
    for i in range(p):
        keep = np.arange(p) != i
        a, b = A[keep].T, B[keep].T
        Mi = b @ np.linalg.solve(a.T @ a + lam * np.eye(p - 1), a.T)
        e += np.sum((B[i] - Mi @ A[i]) ** 2)
    return e / p
out = subprocess.run([cli, 'ridge', '--from', tmp + '/ridge_A.npy', '--to', tmp + '/ridge_B.npy', '--lambda', 'auto',
                      '--out', tmp + '/ridge_Mauto.npy'], check=True, capture_output=True, text=True)
info = json.loads(out.stdout)
lam = info['lambda']
assert abs(info['looError'] - loo(lam)) <= 1e-9 * loo(lam)
grid = 10 ** np.linspace(-4, 4, 161)
errs = [loo(l) for l in grid]
assert loo(lam) <= min(errs) * (1 + 1e-9), (lam, grid[int(np.argmin(errs))])
assert np.abs(np.load(tmp + '/ridge_Mauto.npy') - closed(lam)).max() <= 1e-9 * np.abs(closed(lam)).max()
bad = subprocess.run([cli, 'ridge', '--from', tmp + '/ridge_A.npy', '--to', tmp + '/ridge_B.npy', '--lambda', 'x',
                      '--out', tmp + '/ridge_bad.npy'], capture_output=True, text=True)
assert bad.returncode == 2 and 'lambda' in bad.stderr
print('ok')
)");
  CHECK(run(python() + " " + gen + " " + cli() + " " + std::string(MORPHAGE_TEST_TMP_DIR)) == 0);
}

TEST_CASE("morphage pca build --method randomized writes the exact build's files", "[model][pca][cli][randomized_pca]") {
  namespace fs = std::filesystem;
  const RowMatrixd X = spectrumData(70, 240, 6.0, 101);
  morphage::writeNpy(tmpPath("rpca_X.npy"), X);
  const std::string base = tmpPath("rpca_model");
  const std::string build = cli() + " pca build --quiet --samples " + tmpPath("rpca_X.npy") + " --components 10 --out-dir ";
  REQUIRE(run(build + base + "_exact") == 0);
  REQUIRE(run(build + base + "_rand --method randomized --power-iterations 3") == 0);
  REQUIRE(run(build + base + "_float --method randomized --float") == 0);
  REQUIRE(run(build + base + "_sparse --method randomized --sketch sparse --power-iterations 3") == 0);
  const auto names = [](const std::string& dir) {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
  };
  const auto expected = names(base + "_exact");
  CHECK(expected == std::vector<std::string>{"basis.npy", "mean.npy", "model.json", "stddev.npy"});
  CHECK(names(base + "_rand") == expected);
  CHECK(names(base + "_float") == expected);
  CHECK(names(base + "_sparse") == expected);
  const Eigen::VectorXd sdE = morphage::readNpyVector<double>(base + "_exact/stddev.npy");
  REQUIRE(sdE.size() == 10);
  for (const std::string v : {"_rand", "_float", "_sparse"}) {
    const Eigen::VectorXd sd = morphage::readNpyVector<double>(base + v + "/stddev.npy");
    REQUIRE(sd.size() == 10);
    CHECK(((sd - sdE).cwiseAbs().array() / sdE.array()).maxCoeff() < 1e-4);
  }
  // project and instance work on the randomized model; coefficients match the exact model's up
  // to the sign of each component.
  REQUIRE(run(cli() + " pca project --model " + base + "_rand --samples " + tmpPath("rpca_X.npy") + " --out " +
              tmpPath("rpca_C.npy")) == 0);
  REQUIRE(run(cli() + " pca project --model " + base + "_exact --samples " + tmpPath("rpca_X.npy") + " --out " +
              tmpPath("rpca_Ce.npy")) == 0);
  const RowMatrixd C = morphage::readNpyMatrix<double>(tmpPath("rpca_C.npy"));
  const RowMatrixd Ce = morphage::readNpyMatrix<double>(tmpPath("rpca_Ce.npy"));
  REQUIRE(C.rows() == 70);
  REQUIRE(C.cols() == 10);
  CHECK((C.cwiseAbs() - Ce.cwiseAbs()).cwiseAbs().maxCoeff() < 1e-4 * std::max(1.0, Ce.cwiseAbs().maxCoeff()));
  {
    std::ofstream obj(tmpPath("rpca_template.obj"));
    for (int i = 0; i < 80; ++i) obj << "v " << i << " " << i % 7 << " " << i % 3 << "\n";
    for (int i = 0; i < 78; ++i) obj << "f " << i + 1 << " " << i + 2 << " " << i + 3 << "\n";
  }
  REQUIRE(run(cli() + " pca instance --model " + base + "_float --coefficients " + tmpPath("rpca_C.npy") + " --template " +
              tmpPath("rpca_template.obj") + " --out-dir " + base + "_inst 2>/dev/null") == 0);
  CHECK(names(base + "_inst").size() == 70);
  // Ranges are checked before any work; nothing is written.
  fs::remove_all(base + "_bad");
  CHECK(run(build + base + "_bad --method randomized --components 71 2>/dev/null") != 0);
  CHECK(run(cli() + " pca build --quiet --samples " + tmpPath("rpca_X.npy") + " --components 0 --method randomized --out-dir " +
            base + "_bad 2>/dev/null") != 0);
  CHECK(run(build + base + "_bad --method randomized --power-iterations 21 2>/dev/null") != 0);
  CHECK(run(build + base + "_bad --power-iterations 2 2>/dev/null") != 0);
  CHECK(run(build + base + "_bad --sketch sparse 2>/dev/null") != 0);
  CHECK(run(build + base + "_bad --method randomized --sketch uniform 2>/dev/null") != 0);
  CHECK(!fs::exists(base + "_bad"));
}
