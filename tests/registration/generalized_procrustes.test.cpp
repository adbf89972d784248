// Generalized Procrustes alignment (registration/generalized_procrustes.hpp): rigidly moved copies
// of one shape align back onto each other exactly; the mean keeps the frame of shape 0.
#include <morphage/core/random.hpp>
#include <morphage/registration/generalized_procrustes.hpp>

#include <Eigen/Geometry>

#include "support/test_support.hpp"

TEST_CASE("generalizedProcrustes undoes rigid motions and reports convergence", "[registration][procrustes]") {
  morphage::Random rng(8);
  morphage::PointMatrix<double> base(50, 3);
  for (int i = 0; i < 50; ++i) base.row(i) << rng.normal(), 2 * rng.normal(), 0.5 * rng.normal();
  std::vector<morphage::PointMatrix<double>> shapes;
  for (int k = 0; k < 5; ++k) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4 * k, Eigen::Vector3d(1, k, 2).normalized()).toRotationMatrix();
    morphage::PointMatrix<double> P = base;
    for (int i = 0; i < 50; ++i)
      P.row(i) = (R * base.row(i).transpose() + Eigen::Vector3d(k, -k, 3.0)).transpose();
    shapes.push_back(P);
  }
  const auto res = morphage::generalizedProcrustes(shapes);
  CHECK(res.converged);
  for (const auto& a : res.aligned) CHECK((a - shapes[0]).norm() < 1e-9 * shapes[0].norm());
  CHECK((res.mean - shapes[0]).norm() < 1e-9 * shapes[0].norm());
  // With scale: a shrunk copy is scaled back.
  shapes[2] *= 0.5;
  morphage::GeneralizedProcrustesOptions opt;
  opt.withScale = true;
  const auto rs = morphage::generalizedProcrustes(shapes, opt);
  CHECK(rs.converged);
  CHECK((rs.aligned[2] - rs.aligned[0]).norm() < 1e-8 * shapes[0].norm());
  // Bad input.
  CHECK_THROWS_AS(morphage::generalizedProcrustes(std::vector<morphage::PointMatrix<double>>{base}), morphage::InvalidArgument);
  std::vector<morphage::PointMatrix<double>> mismatched = {base, base.topRows(10)};
  CHECK_THROWS_AS(morphage::generalizedProcrustes(mismatched), morphage::InvalidArgument);
  std::vector<morphage::PointMatrix<double>> flat = {morphage::PointMatrix<double>::Zero(5, 3), base.topRows(5)};
  CHECK_THROWS_AS(morphage::generalizedProcrustes(flat), morphage::InvalidArgument);
}
