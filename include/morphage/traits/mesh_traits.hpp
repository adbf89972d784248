/// \file mesh_traits.hpp
/// How morphage sees a triangle mesh it does not own. Specialise `mesh_traits<YourMesh>` (outside
/// your type, like fmt's formatter) with:
///
///   using scalar = float or double;             // coordinate type
///   using index  = an integer type;             // vertex index type
///   static std::size_t num_vertices(const M&);
///   static std::size_t num_faces(const M&);
///   static Eigen::Matrix<scalar,3,1> vertex(const M&, std::size_t i);
///   static std::array<index,3> face(const M&, std::size_t f);
///   // optional, for algorithms that move vertices (registration, smoothing):
///   static void set_vertex(M&, std::size_t i, const Eigen::Matrix<scalar,3,1>&);
///
/// Every requirement has its own detector below, and `check_mesh<M>()` turns a missing one into a
/// static_assert that names it and points to docs/adaptors.md. See docs/adaptors.md#mesh-traits.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <type_traits>
#include <utility>

namespace morphage {

/// Primary template, deliberately without members: a type without a specialisation is detected
/// and named by check_mesh<M>().
template <class M, class = void>
struct mesh_traits {
  static constexpr bool morphage_unspecialised = true;
};

namespace detail {
template <class...>
using void_t = void;

template <class M, class = void>
struct is_specialised : std::true_type {};
template <class M>
struct is_specialised<M, void_t<decltype(mesh_traits<M>::morphage_unspecialised)>> : std::false_type {};
}  // namespace detail

// --- one detector per requirement ------------------------------------------------------------
template <class M, class = void>
struct has_mesh_scalar : std::false_type {};
template <class M>
struct has_mesh_scalar<M, detail::void_t<typename mesh_traits<M>::scalar>>
    : std::is_floating_point<typename mesh_traits<M>::scalar> {};

template <class M, class = void>
struct has_mesh_index : std::false_type {};
template <class M>
struct has_mesh_index<M, detail::void_t<typename mesh_traits<M>::index>>
    : std::is_integral<typename mesh_traits<M>::index> {};

template <class M, class = void>
struct has_num_vertices : std::false_type {};
template <class M>
struct has_num_vertices<M, detail::void_t<decltype(mesh_traits<M>::num_vertices(std::declval<const M&>()))>>
    : std::is_convertible<decltype(mesh_traits<M>::num_vertices(std::declval<const M&>())), std::size_t> {};

template <class M, class = void>
struct has_num_faces : std::false_type {};
template <class M>
struct has_num_faces<M, detail::void_t<decltype(mesh_traits<M>::num_faces(std::declval<const M&>()))>>
    : std::is_convertible<decltype(mesh_traits<M>::num_faces(std::declval<const M&>())), std::size_t> {};

template <class M, class = void>
struct has_vertex_access : std::false_type {};
template <class M>
struct has_vertex_access<M, detail::void_t<typename mesh_traits<M>::scalar,
                                                  decltype(mesh_traits<M>::vertex(std::declval<const M&>(), std::size_t{}))>>
    : std::integral_constant<
          bool, std::is_convertible<decltype(mesh_traits<M>::vertex(std::declval<const M&>(), std::size_t{})),
                                    Eigen::Matrix<typename mesh_traits<M>::scalar, 3, 1>>::value &&
                    // Eigen's converting constructor is not size-checked: demand three entries.
                    std::decay_t<decltype(mesh_traits<M>::vertex(std::declval<const M&>(), std::size_t{}))>::SizeAtCompileTime == 3> {};

template <class M, class = void>
struct has_face_access : std::false_type {};
template <class M>
struct has_face_access<M, detail::void_t<typename mesh_traits<M>::index,
                                                decltype(mesh_traits<M>::face(std::declval<const M&>(), std::size_t{}))>>
    : std::is_convertible<decltype(mesh_traits<M>::face(std::declval<const M&>(), std::size_t{})),
                          std::array<typename mesh_traits<M>::index, 3>> {};

template <class M, class = void>
struct has_set_vertex : std::false_type {};
template <class M>
struct has_set_vertex<M, detail::void_t<decltype(mesh_traits<M>::set_vertex(
                             std::declval<M&>(), std::size_t{},
                             std::declval<const Eigen::Matrix<typename mesh_traits<M>::scalar, 3, 1>&>()))>>
    : std::true_type {};

/// True when M satisfies every read requirement of mesh_traits.
template <class M>
inline constexpr bool is_mesh_v = detail::is_specialised<M>::value && has_mesh_scalar<M>::value &&
                                  has_mesh_index<M>::value && has_num_vertices<M>::value &&
                                  has_num_faces<M>::value && has_vertex_access<M>::value &&
                                  has_face_access<M>::value;

/// True when M is a mesh whose vertices can also be written.
template <class M>
inline constexpr bool is_mutable_mesh_v = is_mesh_v<M> && has_set_vertex<M>::value;

/// Compile-time check with one message per missing requirement. Call at the top of every generic
/// entry point: `check_mesh<M>();`
template <class M>
constexpr void check_mesh() {
  static_assert(detail::is_specialised<M>::value,
                "morphage: no mesh_traits<M> specialisation for this mesh type; specialise "
                "morphage::mesh_traits or use a ready adaptor (see docs/adaptors.md#mesh-traits)");
  static_assert(has_mesh_scalar<M>::value,
                "morphage: mesh_traits<M>::scalar is missing or not a floating-point type "
                "(see docs/adaptors.md#mesh-scalar)");
  static_assert(has_mesh_index<M>::value,
                "morphage: mesh_traits<M>::index is missing or not an integer type "
                "(see docs/adaptors.md#mesh-index)");
  static_assert(has_num_vertices<M>::value,
                "morphage: mesh_traits<M>::num_vertices(const M&) is missing "
                "(see docs/adaptors.md#mesh-num-vertices)");
  static_assert(has_num_faces<M>::value,
                "morphage: mesh_traits<M>::num_faces(const M&) is missing "
                "(see docs/adaptors.md#mesh-num-faces)");
  static_assert(has_vertex_access<M>::value,
                "morphage: mesh_traits<M>::vertex(const M&, std::size_t) returning "
                "Eigen::Matrix<scalar,3,1> is missing (see docs/adaptors.md#mesh-vertex)");
  static_assert(has_face_access<M>::value,
                "morphage: mesh_traits<M>::face(const M&, std::size_t) returning "
                "std::array<index,3> is missing (see docs/adaptors.md#mesh-face)");
}

/// As check_mesh, plus the write requirement.
template <class M>
constexpr void check_mutable_mesh() {
  check_mesh<M>();
  static_assert(has_set_vertex<M>::value,
                "morphage: this algorithm moves vertices and needs mesh_traits<M>::set_vertex(M&, "
                "std::size_t, const Eigen::Matrix<scalar,3,1>&) (see docs/adaptors.md#mesh-set-vertex)");
}

#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
/// C++20 spelling of is_mesh_v, built from the same detectors.
template <class M>
concept Mesh = is_mesh_v<M>;
template <class M>
concept MutableMesh = is_mutable_mesh_v<M>;
#endif

/// Convenience aliases.
template <class M>
using mesh_scalar_t = typename mesh_traits<M>::scalar;
template <class M>
using mesh_index_t = typename mesh_traits<M>::index;

/// Copies a mesh's vertices into a #V by 3 matrix (row per vertex).
template <class M>
Eigen::Matrix<mesh_scalar_t<M>, Eigen::Dynamic, 3, Eigen::RowMajor> vertexMatrix(const M& m) {
  check_mesh<M>();
  const std::size_t n = mesh_traits<M>::num_vertices(m);
  Eigen::Matrix<mesh_scalar_t<M>, Eigen::Dynamic, 3, Eigen::RowMajor> V(Eigen::Index(n), 3);
  for (std::size_t i = 0; i < n; ++i) V.row(Eigen::Index(i)) = mesh_traits<M>::vertex(m, i).transpose();
  return V;
}

/// Copies a mesh's triangles into a #F by 3 int matrix.
template <class M>
Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> faceMatrix(const M& m) {
  check_mesh<M>();
  const std::size_t n = mesh_traits<M>::num_faces(m);
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> F(Eigen::Index(n), 3);
  for (std::size_t f = 0; f < n; ++f) {
    const auto t = mesh_traits<M>::face(m, f);
    F(Eigen::Index(f), 0) = int(t[0]);
    F(Eigen::Index(f), 1) = int(t[1]);
    F(Eigen::Index(f), 2) = int(t[2]);
  }
  return F;
}

}  // namespace morphage
