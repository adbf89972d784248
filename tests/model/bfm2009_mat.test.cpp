// BFM 2009 .mat files written by scipy.io.savemat, read through matio: standard deviations,
// colour scaling, 1-based triangles with flipped winding, the mean mesh, non-.mat input.
#include <morphage/core/error.hpp>
#include <morphage/io/npy.hpp>
#if MORPHAGE_HAVE_MATIO
#include <morphage/model/io/bfm2009_mat.hpp>
#endif

#include <Eigen/Core>

#include <string>

#include "model/model_support.hpp"
#include "support/test_support.hpp"

#if MORPHAGE_HAVE_MATIO
using modeltest::writeScript;
using morphage_test::python;
using morphage_test::run;
using morphage_test::tmpPath;

TEST_CASE("BFM 2009 .mat written by scipy.io.savemat is read through matio", "[model][io][matio]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const std::string mat = tmpPath("bfm2009_like.mat");
  const std::string gen = writeScript("gen_bfm2009.py", R"(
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
  const auto mm = morphage::readBfm2009<double>(mat);
  REQUIRE(mm.numVertices() == 25);
  REQUIRE(mm.shape().numComponents() == 6);
  CHECK(mm.shape().stddev()(0) == Approx(900.0));  // shapeEV are standard deviations
  CHECK(mm.shape().stddev()(5) == Approx(10.0));
  REQUIRE(mm.hasColor());
  CHECK(mm.color().stddev()(0) == Approx(30.0 / 255.0));
  const Eigen::MatrixXd tl = morphage::readNpyMatrix<double>(tmpPath("bfm2009_tl.npy"));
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
  CHECK_THROWS_AS(morphage::readBfm2009<double>(tmpPath("bfm2009_tl.npy")), morphage::Error);
}
#endif
