// Model file formats against independent writers/readers: statismo HDF5 in the Basel Face Model
// 2017 layout written and read by h5py, BFM 2009 .mat written by scipy.io.savemat; and the
// `morphage ridge` command against numpy.
#include <morphage/io/npy.hpp>
#include <morphage/model/pca_model.hpp>
#if MORPHAGE_HAVE_HDF5
#include <morphage/io/statismo_hdf5.hpp>
#endif
#if MORPHAGE_HAVE_MATIO
#include <morphage/io/bfm2009_mat.hpp>
#endif

#include <fstream>
#include <string>

#include "support/test_support.hpp"

using morphage_test::cli;
using morphage_test::python;
using morphage_test::run;
using morphage_test::tmpPath;

namespace {
std::string script(const std::string& name, const std::string& code) {
  const std::string p = tmpPath(name);
  std::ofstream(p) << code;
  return p;
}
}  // namespace

#if MORPHAGE_HAVE_HDF5
TEST_CASE("statismo HDF5: a Basel-2017-layout file written by h5py loads and projects like numpy", "[model][io][hdf5]") {
  if (!morphage_test::havePeer("python:h5py")) return;
  const std::string h5 = tmpPath("bfm2017_like.h5");
  // shape/color/expression groups, float32 as in the real file, /version 0.9, representer 3 x n.
  const std::string gen = script("gen_bfm2017.py", R"(
import h5py, numpy as np, sys
rng = np.random.default_rng(17)
nv, F = 40, 60
def group(f, name, k, scale):
    n = 3 * nv
    Q, _ = np.linalg.qr(rng.standard_normal((n, k)))
    var = np.sort(rng.uniform(0.5, 4.0, k))[::-1] * scale
    mean = rng.standard_normal(n) * 10
    g = f.create_group(name)
    g['model/mean'] = mean.astype(np.float32)
    g['model/pcaBasis'] = Q.astype(np.float32)
    g['model/pcaVariance'] = var.astype(np.float32)
    g['model/noiseVariance'] = np.float32(0.25)
    g['representer/points'] = mean.reshape(nv, 3).T.astype(np.float32)
    g['representer/cells'] = rng.integers(0, nv, (3, F)).astype(np.uint32)
    g['representer'].attrs['name'] = 'itkStandardMeshRepresenter'
with h5py.File(sys.argv[1], 'w') as f:
    f['version/majorVersion'] = np.int32(0)
    f['version/minorVersion'] = np.int32(9)
    group(f, 'shape', 12, 100.0)
    group(f, 'color', 8, 0.01)
    group(f, 'expression', 5, 10.0)
    Y = rng.standard_normal((7, 3 * nv)) * 10
    np.save(sys.argv[2], Y)
    for name in ('shape', 'expression'):
        g = f[name]
        B = g['model/pcaBasis'][()].astype(np.float64); mu = g['model/mean'][()].astype(np.float64)
        sd = np.sqrt(g['model/pcaVariance'][()].astype(np.float64))
        np.save(sys.argv[3] + name + '.npy', ((Y - mu) @ B) / sd)
)");
  REQUIRE(run(python() + " " + gen + " " + h5 + " " + tmpPath("bfm_Y.npy") + " " + tmpPath("bfm_C_")) == 0);
  const auto groups = morphage::io::statismoGroups(h5);
  CHECK(groups == std::vector<std::string>{"color", "expression", "shape"});
  const auto sm = morphage::io::readStatismoModel<double>(h5, "shape");
  REQUIRE(sm.model.dimension() == 120);
  REQUIRE(sm.model.numComponents() == 12);
  CHECK(sm.model.noiseVariance() == Approx(0.25));
  REQUIRE(sm.points.rows() == 40);
  REQUIRE(sm.cells.rows() == 60);
  CHECK(sm.points(5, 1) == Approx(sm.model.mean()(16)).epsilon(1e-6));
  const auto Y = morphage::io::readNpyMatrix<double>(tmpPath("bfm_Y.npy"));
  const auto C = sm.model.coefficientsOfRows(Y);
  const auto Cref = morphage::io::readNpyMatrix<double>(tmpPath("bfm_C_shape.npy"));
  CHECK((C - Cref).cwiseAbs().maxCoeff() < 1e-9 * std::max(1.0, Cref.cwiseAbs().maxCoeff()));
  // The same through the CLI, with --group.
  REQUIRE(run(cli() + " pca project --model " + h5 + " --group expression --samples " + tmpPath("bfm_Y.npy") + " --out " +
              tmpPath("bfm_C_cli.npy")) == 0);
  const auto Ccli = morphage::io::readNpyMatrix<double>(tmpPath("bfm_C_cli.npy"));
  const auto Cexp = morphage::io::readNpyMatrix<double>(tmpPath("bfm_C_expression.npy"));
  CHECK((Ccli - Cexp).cwiseAbs().maxCoeff() < 1e-9 * std::max(1.0, Cexp.cwiseAbs().maxCoeff()));
  CHECK_THROWS_WITH(morphage::io::readStatismoModel<double>(h5, "texture"), Catch::Contains("shape"));
  CHECK_THROWS_AS(morphage::io::readStatismoModel<double>(tmpPath("no_such.h5")), morphage::IOError);
}

TEST_CASE("statismo HDF5: files morphage writes are read correctly by h5py", "[model][io][hdf5]") {
  if (!morphage_test::havePeer("python:h5py")) return;
  morphage::Random rng(5);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X(30, 3 * 20);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = rng.normal() * (1 + i % 7);
  morphage::io::writeNpy(tmpPath("h5_X.npy"), X);
  const std::string out = tmpPath("morphage_model.h5");
  REQUIRE(run(cli() + " pca build --quiet --samples " + tmpPath("h5_X.npy") + " --out " + out + " --group shape --unbiased") == 0);
  const std::string chk = script("check_h5.py", R"(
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
  // Round trip through the library, with mesh representer and float32 storage.
  morphage::io::StatismoModel<double> sm;
  sm.model = morphage::PCAModel<double>::build(X);
  sm.points = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(sm.model.mean().data(), 20, 3);
  sm.cells.resize(2, 3);
  sm.cells << 0, 1, 2, 3, 4, 19;
  morphage::io::StatismoWriteOptions wo;
  wo.float32 = true;
  morphage::io::writeStatismoModel(tmpPath("rt.h5"), sm, "color", wo);
  const auto back = morphage::io::readStatismoModel<double>(tmpPath("rt.h5"), "color");
  CHECK(back.model.stddev().isApprox(sm.model.stddev(), 1e-6));
  CHECK(back.model.basis().isApprox(sm.model.basis(), 1e-5));
  CHECK(back.cells == sm.cells);
  CHECK(back.points.isApprox(sm.points, 1e-6));
  // statismo 0.8 layout (basis stored as U * sqrt(variance)) is converted back to orthonormal.
  const std::string old = script("gen_old.py", R"(
import h5py, numpy as np, sys
rng = np.random.default_rng(2)
Q, _ = np.linalg.qr(rng.standard_normal((30, 4))); var = np.array([9.0, 4.0, 1.0, 0.25])
with h5py.File(sys.argv[1], 'w') as f:
    f['version/majorVersion'] = 0; f['version/minorVersion'] = 8
    f['model/mean'] = np.zeros(30); f['model/pcaBasis'] = Q * np.sqrt(var); f['model/pcaVariance'] = var
    f['model/noiseVariance'] = 0.0
np.save(sys.argv[2], Q)
)");
  REQUIRE(run(python() + " " + old + " " + tmpPath("old.h5") + " " + tmpPath("old_Q.npy")) == 0);
  const auto o = morphage::io::readStatismoModel<double>(tmpPath("old.h5"));
  CHECK(o.model.basis().isApprox(Eigen::MatrixXd(morphage::io::readNpyMatrix<double>(tmpPath("old_Q.npy"))), 1e-12));
  CHECK(o.model.stddev().isApprox(Eigen::Vector4d(3, 2, 1, 0.5), 1e-12));
}
#endif

#if MORPHAGE_HAVE_MATIO
TEST_CASE("BFM 2009 .mat written by scipy.io.savemat is read through matio", "[model][io][matio]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const std::string mat = tmpPath("bfm2009_like.mat");
  const std::string gen = script("gen_bfm2009.py", R"(
import numpy as np, scipy.io, sys
rng = np.random.default_rng(3)
nv, k = 25, 6
Q, _ = np.linalg.qr(rng.standard_normal((3 * nv, k))); T, _ = np.linalg.qr(rng.standard_normal((3 * nv, k)))
tl = rng.integers(1, nv + 1, (30, 3)).astype(np.float64)
scipy.io.savemat(sys.argv[1], {
  'shapeMU': (rng.standard_normal((3 * nv, 1)) * 1e4).astype(np.float32), 'shapePC': Q.astype(np.float32),
  'shapeEV': np.array([[900.0], [400.0], [100.0], [50.0], [20.0], [10.0]], dtype=np.float32),
  'texMU': rng.uniform(0, 255, (3 * nv, 1)).astype(np.float32), 'texPC': T.astype(np.float32),
  'texEV': np.array([[30.0], [20.0], [10.0], [5.0], [2.0], [1.0]], dtype=np.float32), 'tl': tl}, format='5')
np.save(sys.argv[2], tl)
)");
  REQUIRE(run(python() + " " + gen + " " + mat + " " + tmpPath("bfm2009_tl.npy")) == 0);
  const auto mm = morphage::io::readBfm2009<double>(mat);
  REQUIRE(mm.numVertices() == 25);
  REQUIRE(mm.shape().numComponents() == 6);
  CHECK(mm.shape().stddev()(0) == Approx(900.0));  // shapeEV are standard deviations
  CHECK(mm.shape().stddev()(5) == Approx(10.0));
  REQUIRE(mm.hasColor());
  CHECK(mm.color().stddev()(0) == Approx(30.0 / 255.0));
  const Eigen::MatrixXd tl = morphage::io::readNpyMatrix<double>(tmpPath("bfm2009_tl.npy"));
  REQUIRE(mm.triangles().rows() == 30);
  for (Eigen::Index f = 0; f < 30; ++f) {
    CHECK(mm.triangles()(f, 0) == int(tl(f, 0)) - 1);
    CHECK(mm.triangles()(f, 1) == int(tl(f, 2)) - 1);  // winding flipped to counter-clockwise
    CHECK(mm.triangles()(f, 2) == int(tl(f, 1)) - 1);
  }
  const Eigen::MatrixXd basisT = mm.shape().basis().transpose() * mm.shape().basis();
  CHECK((basisT - Eigen::MatrixXd::Identity(6, 6)).cwiseAbs().maxCoeff() < 1e-6);
  const auto mesh = mm.mean();
  CHECK(mesh.vertices.rows() == 25);
  CHECK(mesh.colors.rows() == 25);
  CHECK_THROWS_AS(morphage::io::readBfm2009<double>(tmpPath("bfm2009_tl.npy")), morphage::Error);
}
#endif

TEST_CASE("morphage ridge: closed form and auto lambda against numpy", "[model][ridge][cli]") {
  if (!morphage_test::havePeer("python:numpy")) return;
  const std::string gen = script("ridge_check.py", R"(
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
assert bad.returncode == 1 and 'lambda' in bad.stderr
print('ok')
)");
  CHECK(run(python() + " " + gen + " " + cli() + " " + std::string(MORPHAGE_TEST_TMP_DIR)) == 0);
}
