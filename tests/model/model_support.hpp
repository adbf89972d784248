// Helpers shared by the model tests and the `morphage pca` / `ridge` CLI tests: Gaussian matrices,
// paired coefficient data, samples with a prescribed spectrum, python scripts in the scratch
// folder, and a statismo file in the Basel Face Model 2017 layout written by h5py.
#pragma once

#include <morphage/core/random.hpp>

#include <Eigen/Core>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>

#include "support/test_support.hpp"

namespace modeltest {

using morphage::Random;
using RowMatrixd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// r x c matrix of independent N(0, 1) draws.
inline Eigen::MatrixXd gaussian(Eigen::Index r, Eigen::Index c, Random& rng) {
  Eigen::MatrixXd G(r, c);
  for (Eigen::Index j = 0; j < c; ++j)
    for (Eigen::Index i = 0; i < r; ++i) G(i, j) = rng.normal();
  return G;
}

/// Paired coefficients: B = T A + noise, columns are samples (thesis notation).
inline void pairedData(Eigen::Index mf, Eigen::Index ms, Eigen::Index p, std::uint64_t seed, Eigen::MatrixXd& A,
                       Eigen::MatrixXd& B) {
  Random rng(seed);
  A = gaussian(mf, p, rng);
  const Eigen::MatrixXd T = gaussian(ms, mf, rng);
  B = T * A + 0.5 * gaussian(ms, p, rng);
}

/// m x n samples X = V diag(s) U^T * scale + offset with a prescribed spectrum s (random
/// orthonormal U, V), so the centred data have known singular values up to the centring.
inline RowMatrixd spectrumData(Eigen::Index m, Eigen::Index n, double decayDecades, std::uint64_t seed) {
  Random rng(seed);
  const Eigen::Index k = std::min(m, n);
  const Eigen::MatrixXd U =
      Eigen::HouseholderQR<Eigen::MatrixXd>(gaussian(n, k, rng)).householderQ() * Eigen::MatrixXd::Identity(n, k);
  const Eigen::MatrixXd V =
      Eigen::HouseholderQR<Eigen::MatrixXd>(gaussian(m, k, rng)).householderQ() * Eigen::MatrixXd::Identity(m, k);
  Eigen::VectorXd s(k);
  for (Eigen::Index i = 0; i < k; ++i) s(i) = 30.0 * std::pow(10.0, -decayDecades * double(i) / double(std::max<Eigen::Index>(1, k - 1)));
  RowMatrixd X = V * s.asDiagonal() * U.transpose();
  Eigen::RowVectorXd offset(n);
  for (Eigen::Index j = 0; j < n; ++j) offset(j) = 100.0 * rng.normal();
  X.rowwise() += offset;
  return X;
}

/// Writes `code` to the scratch folder as `name` and returns its path.
inline std::string writeScript(const std::string& name, const std::string& code) {
  const std::string p = morphage_test::tmpPath(name);
  std::ofstream(p) << code;
  return p;
}

/// A statismo file at `h5` in the Basel Face Model 2017 layout, written by h5py: shape, color and
/// expression groups, float32 as in the real file, /version 0.9, a 3 x n representer. Also saves
/// 7 samples as `samplesNpy` and numpy's coefficients of them as `coeffPrefix` + group + ".npy"
/// (shape, expression). Returns the exit status of the python run (`tag` names its script).
inline int writeBfm2017LikeFile(const std::string& tag, const std::string& h5, const std::string& samplesNpy,
                                const std::string& coeffPrefix) {
  const std::string gen = writeScript(tag + "_gen_bfm2017.py", R"(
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
  return morphage_test::run(morphage_test::python() + " " + gen + " " + h5 + " " + samplesNpy + " " + coeffPrefix);
}

}  // namespace modeltest
