// Code written against morphage 0.1 keeps compiling for one release: every old include path is a
// forwarding header (with a deprecation note at compile time), and the io, learn and fitting
// namespaces are aliases of morphage. This file includes the old paths and uses the old names.
#include <morphage/core/detail/large_buffer.hpp>
#include <morphage/fitting/lbfgs.hpp>
#include <morphage/fitting/levenberg_marquardt.hpp>
#include <morphage/geometry/detail/mesh_arrays.hpp>
#include <morphage/geometry/distance_transform.hpp>
#include <morphage/io/atomic_file.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/learn/svr_model.hpp>
#include <morphage/registration/block_sparse_cholesky.hpp>
#include <morphage/wrinkle/synthetic_curves.hpp>
#if defined(MORPHAGE_HAVE_HDF5)
#include <morphage/io/statismo_hdf5.hpp>
#endif
#if defined(MORPHAGE_HAVE_MATIO)
#include <morphage/io/bfm2009_mat.hpp>
#endif

#include <filesystem>
#include <fstream>

#include "support/test_support.hpp"

TEST_CASE("0.1 include paths and namespaces still compile and work", "[conformance][deprecated]") {
  // fitting:: (now optim/) minimises a quadratic.
  Eigen::VectorXd x = Eigen::VectorXd::Constant(3, 5.0);
  const auto rep = morphage::fitting::minimizeLBFGS<double>(
      [](const Eigen::VectorXd& v, Eigen::VectorXd& g) {
        g = 2 * v;
        return v.squaredNorm();
      },
      x);
  CHECK(rep.converged);
  CHECK(x.norm() < 1e-6);
  // io:: (now core/) writes atomically.
  const std::string path = morphage_test::tmpPath("deprecated_paths.txt");
  morphage::io::writeAtomically(path, [](std::ostream& o) { o << "ok"; });
  CHECK(morphage::io::readFileBytes(path) == "ok");
  std::filesystem::remove(path);
  // learn:: types are the flat ones.
  static_assert(std::is_same<morphage::learn::SVRModel<double>, morphage::SVRModel<double>>::value, "alias");
  // detail::require is the public require.
  CHECK_THROWS_AS(morphage::detail::require(false, "x"), morphage::InvalidArgument);
  // PointMatrix still comes with the old geometry/detail path.
  morphage::PointMatrix<double> P(1, 3);
  P << 1, 2, 3;
  CHECK(P.sum() == 6);
}
