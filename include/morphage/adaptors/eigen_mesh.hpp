/// \file eigen_mesh.hpp
/// Ready adaptor for the libigl convention: a #V by 3 vertex matrix V and a #F by 3 index
/// matrix F, any storage order. The view holds references, so it refuses temporaries
/// (an rvalue would dangle, the trap of nanoflann#179).
#pragma once

#include <Eigen/Core>

#include <array>
#include <string>
#include <type_traits>

#include "morphage/core/error.hpp"
#include "morphage/traits/mesh_traits.hpp"

namespace morphage {

/// Non-owning mesh over Eigen matrices. DerivedV: floating-point, 3 columns; DerivedF: integer,
/// 3 columns. Set `mutableV` to true by constructing from a non-const V to allow set_vertex.
template <class MatV, class MatF>
class EigenMeshView {
public:
  static_assert(std::is_floating_point<typename MatV::Scalar>::value,
                "morphage: EigenMeshView needs a floating-point vertex matrix V (see docs/adaptors.md#eigen-views)");
  static_assert(std::is_integral<typename MatF::Scalar>::value,
                "morphage: EigenMeshView needs an integer face matrix F (see docs/adaptors.md#eigen-views)");
  static_assert(MatV::ColsAtCompileTime == 3 || MatV::ColsAtCompileTime == Eigen::Dynamic,
                "morphage: V must have 3 columns, one row per vertex (see docs/adaptors.md#eigen-views)");
  static_assert(MatF::ColsAtCompileTime == 3 || MatF::ColsAtCompileTime == Eigen::Dynamic,
                "morphage: F must have 3 columns, one row per triangle (see docs/adaptors.md#eigen-views)");

  EigenMeshView(MatV& V, const MatF& F) : V_(&V), F_(&F) { checkShape(); }
  EigenMeshView(MatV&&, const MatF&) = delete;  ///< a temporary V would dangle
  EigenMeshView(MatV&, MatF&&) = delete;        ///< a temporary F would dangle

  MatV& V() const noexcept { return *V_; }
  const MatF& F() const noexcept { return *F_; }

private:
  void checkShape() const {
    if (V_->cols() != 3) throw InvalidArgument("EigenMeshView: V has " + std::to_string(V_->cols()) + " columns, expected 3");
    if (F_->cols() != 3) throw InvalidArgument("EigenMeshView: F has " + std::to_string(F_->cols()) + " columns, expected 3");
  }
  MatV* V_;
  const MatF* F_;
};

/// Makes a view; deduces the matrix types. V may be const (read-only mesh).
template <class MatV, class MatF>
EigenMeshView<MatV, MatF> makeEigenMeshView(MatV& V, const MatF& F) {
  return EigenMeshView<MatV, MatF>(V, F);
}
template <class MatV, class MatF>
void makeEigenMeshView(MatV&&, const MatF&) = delete;  // no temporary V
template <class MatV, class MatF>
void makeEigenMeshView(MatV&, const MatF&&) = delete;  // no temporary F

template <class MatV, class MatF>
struct mesh_traits<EigenMeshView<MatV, MatF>> {
  using M = EigenMeshView<MatV, MatF>;
  using scalar = typename std::remove_const_t<MatV>::Scalar;
  using index = typename MatF::Scalar;
  static std::size_t num_vertices(const M& m) { return std::size_t(m.V().rows()); }
  static std::size_t num_faces(const M& m) { return std::size_t(m.F().rows()); }
  static Eigen::Matrix<scalar, 3, 1> vertex(const M& m, std::size_t i) {
    return m.V().row(Eigen::Index(i)).transpose();
  }
  static std::array<index, 3> face(const M& m, std::size_t f) {
    const auto& F = m.F();
    return {F(Eigen::Index(f), 0), F(Eigen::Index(f), 1), F(Eigen::Index(f), 2)};
  }
  template <class MV = MatV, class = std::enable_if_t<!std::is_const<MV>::value>>
  static void set_vertex(M& m, std::size_t i, const Eigen::Matrix<scalar, 3, 1>& p) {
    m.V().row(Eigen::Index(i)) = p.transpose();
  }
};

}  // namespace morphage
