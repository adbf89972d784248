// statismo HDF5 against h5py: a file in the Basel Face Model 2017 layout written by h5py loads and
// projects like numpy; round trip through the library (float32 storage, mesh representer); the
// statismo 0.8 layout (basis scaled by the standard deviations) is converted back.
#include <morphage/core/error.hpp>
#include <morphage/core/random.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/model/pca_model.hpp>
#if MORPHAGE_HAVE_HDF5
#include <morphage/model/io/statismo_hdf5.hpp>
#endif

#include <Eigen/Core>

#include <algorithm>
#include <string>
#include <vector>

#include "model/model_support.hpp"
#include "support/test_support.hpp"

#if MORPHAGE_HAVE_HDF5
using modeltest::writeScript;
using morphage_test::python;
using morphage_test::run;
using morphage_test::tmpPath;

TEST_CASE("statismo HDF5: a Basel-2017-layout file written by h5py loads and projects like numpy", "[model][io][hdf5]") {
  if (!morphage_test::havePeer("python:h5py")) return;
  const std::string h5 = tmpPath("bfm2017_like.h5");
  REQUIRE(modeltest::writeBfm2017LikeFile("model", h5, tmpPath("bfm_Y.npy"), tmpPath("bfm_C_")) == 0);
  const auto groups = morphage::statismoGroups(h5);
  CHECK(groups == std::vector<std::string>{"color", "expression", "shape"});
  const auto sm = morphage::readStatismoModel<double>(h5, "shape");
  REQUIRE(sm.model.dimension() == 120);
  REQUIRE(sm.model.numComponents() == 12);
  CHECK(sm.model.noiseVariance() == Approx(0.25));
  REQUIRE(sm.points.rows() == 40);
  REQUIRE(sm.cells.rows() == 60);
  CHECK(sm.points(5, 1) == Approx(sm.model.mean()(16)).epsilon(1e-6));
  const auto Y = morphage::readNpyMatrix<double>(tmpPath("bfm_Y.npy"));
  const auto C = sm.model.coefficientsOfRows(Y);
  const auto Cref = morphage::readNpyMatrix<double>(tmpPath("bfm_C_shape.npy"));
  CHECK((C - Cref).cwiseAbs().maxCoeff() < 1e-9 * std::max(1.0, Cref.cwiseAbs().maxCoeff()));
  CHECK_THROWS_WITH(morphage::readStatismoModel<double>(h5, "texture"), Catch::Contains("shape"));
  CHECK_THROWS_AS(morphage::readStatismoModel<double>(tmpPath("no_such.h5")), morphage::IOError);
}

TEST_CASE("statismo HDF5: library round trip (float32, mesh representer) and the statismo 0.8 layout",
          "[model][io][hdf5]") {
  if (!morphage_test::havePeer("python:h5py")) return;
  morphage::Random rng(5);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X(30, 3 * 20);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = rng.normal() * (1 + i % 7);
  // Round trip through the library, with mesh representer and float32 storage.
  morphage::StatismoModel<double> sm;
  sm.model = morphage::PCAModel<double>::build(X);
  sm.points = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(sm.model.mean().data(), 20, 3);
  sm.cells.resize(2, 3);
  sm.cells << 0, 1, 2, 3, 4, 19;
  morphage::StatismoWriteOptions wo;
  wo.float32 = true;
  morphage::writeStatismoModel(tmpPath("rt.h5"), sm, "color", wo);
  const auto back = morphage::readStatismoModel<double>(tmpPath("rt.h5"), "color");
  CHECK(back.model.stddev().isApprox(sm.model.stddev(), 1e-6));
  CHECK(back.model.basis().isApprox(sm.model.basis(), 1e-5));
  CHECK(back.cells == sm.cells);
  CHECK(back.points.isApprox(sm.points, 1e-6));
  // statismo 0.8 layout (basis stored as U * sqrt(variance)) is converted back to orthonormal.
  const std::string old = writeScript("gen_old.py", R"(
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
  const auto o = morphage::readStatismoModel<double>(tmpPath("old.h5"));
  CHECK(o.model.basis().isApprox(Eigen::MatrixXd(morphage::readNpyMatrix<double>(tmpPath("old_Q.npy"))), 1e-12));
  CHECK(o.model.stddev().isApprox(Eigen::Vector4d(3, 2, 1, 0.5), 1e-12));
}
#endif
