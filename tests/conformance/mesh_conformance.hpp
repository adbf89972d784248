/// \file mesh_conformance.hpp
/// A reusable conformance test for `morphage::mesh_traits` adaptors (in the spirit of statismo's
/// GenericRepresenterTest): run it on an instance of your own mesh type to check that the
/// specialisation is consistent before handing the type to morphage's algorithms.
///
///   #include "mesh_conformance.hpp"        // copy tests/conformance/ into your test tree
///   TEST_CASE("my mesh adapts") {
///     MyMesh m = makeSmallMesh();          // any mesh with >= 1 vertex
///     morphage::conformance::checkMeshAdaptor(m, 4, 2);         // read-only checks
///     morphage::conformance::checkMutableMeshAdaptor(m, 4, 2);  // + set_vertex round trip
///   }
///
/// The checks themselves (`meshAdaptorProblems`, `mutableMeshAdaptorProblems`) do not depend
/// on a test framework: they return the list of problems found, empty when the adaptor
/// conforms. `checkMeshAdaptor` wraps them for Catch2 (v2 or v3) when Catch2 is available.
/// See docs/adaptors.md#conformance.
#pragma once

#include <morphage/traits/mesh_traits.hpp>

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace morphage {
namespace conformance {

/// Detects the optional zero-copy `mesh_traits<M>::vertex_matrix(const M&)` (a #V by 3 Eigen
/// expression or map over the mesh's own storage).
template <class M, class = void>
struct has_vertex_matrix : std::false_type {};
template <class M>
struct has_vertex_matrix<
    M, ::morphage::detail::void_t<decltype(mesh_traits<M>::vertex_matrix(std::declval<const M&>()))>>
    : std::true_type {};

namespace detail {

template <class T>
std::string str(const T& v) {
  std::ostringstream os;
  os.precision(std::numeric_limits<double>::max_digits10);
  os << v;
  return os.str();
}

template <class S>
std::string str3(const Eigen::Matrix<S, 3, 1>& p) {
  return "(" + str(p[0]) + ", " + str(p[1]) + ", " + str(p[2]) + ")";
}

/// Equality that treats NaN as equal to NaN (so a non-finite vertex is reported once, as such).
template <class A, class B>
bool samePoint(const A& a, const B& b) {
  for (int k = 0; k < 3; ++k) {
    const auto x = a[k], y = b[k];
    if (!(x == y) && !(std::isnan(x) && std::isnan(y))) return false;
  }
  return true;
}

/// Indices checked exhaustively up to this many, then a spread sample (keeps big meshes fast).
inline std::vector<std::size_t> sampleIndices(std::size_t n, std::size_t maxCount = 4096) {
  std::vector<std::size_t> idx;
  if (n <= maxCount) {
    for (std::size_t i = 0; i < n; ++i) idx.push_back(i);
  } else {
    for (std::size_t k = 0; k < maxCount; ++k) idx.push_back(k * (n - 1) / (maxCount - 1));
  }
  return idx;
}

/// A point that differs from p in every coordinate and is exactly representable in S.
template <class S>
Eigen::Matrix<S, 3, 1> probePoint(std::size_t i, const Eigen::Matrix<S, 3, 1>& p) {
  Eigen::Matrix<S, 3, 1> q(S(0.25) + S(i % 1024), -S(0.5) - S(i % 512), S(0.125) + S(2 * (i % 256)));
  for (int k = 0; k < 3; ++k)
    if (q[k] == p[k]) q[k] = q[k] + S(1);
  return q;
}

}  // namespace detail

/// Read-only conformance checks. Returns one message per problem (empty = conforming):
///  - the compile-time requirements hold (the call itself static_asserts them, with the
///    diagnostics of check_mesh<M>());
///  - num_vertices/num_faces equal the expected counts and fit the index type;
///  - vertex(m, i) is repeatable (reading twice gives identical values) and finite;
///  - face(m, f) returns indices within [0, num_vertices);
///  - vertexMatrix(m)/faceMatrix(m) agree row by row with vertex()/face();
///  - the optional vertex_matrix(m) agrees with vertex().
template <class M>
std::vector<std::string> meshAdaptorProblems(const M& m, std::size_t expectedVertices, std::size_t expectedFaces) {
  check_mesh<M>();
  using tr = mesh_traits<M>;
  using S = mesh_scalar_t<M>;
  using I = mesh_index_t<M>;
  std::vector<std::string> problems;
  auto bad = [&](const std::string& s) { problems.push_back(s); };

  const std::size_t nv = tr::num_vertices(m), nf = tr::num_faces(m);
  if (nv != expectedVertices)
    bad("num_vertices() = " + detail::str(nv) + ", expected " + detail::str(expectedVertices));
  if (nf != expectedFaces) bad("num_faces() = " + detail::str(nf) + ", expected " + detail::str(expectedFaces));
  if (tr::num_vertices(m) != nv || tr::num_faces(m) != nf) bad("num_vertices()/num_faces() change between calls");
  if (nv > 0 && (nv - 1) > static_cast<std::size_t>(std::numeric_limits<I>::max()))
    bad("index type cannot hold vertex index " + detail::str(nv - 1));

  for (std::size_t i : detail::sampleIndices(nv)) {
    const Eigen::Matrix<S, 3, 1> a = tr::vertex(m, i), b = tr::vertex(m, i);
    if (!detail::samePoint(a, b)) {
      bad("vertex(" + detail::str(i) + ") not repeatable: " + detail::str3(a) + " then " + detail::str3(b));
      break;
    }
    if (!a.allFinite()) {
      bad("vertex(" + detail::str(i) + ") = " + detail::str3(a) + " is not finite");
      break;
    }
  }
  std::size_t badFaces = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const std::array<I, 3> t = tr::face(m, f);
    for (int k = 0; k < 3; ++k) {
      const bool negative = std::is_signed<I>::value && t[std::size_t(k)] < I(0);
      if (negative || static_cast<std::size_t>(t[std::size_t(k)]) >= nv) {
        if (badFaces++ < 5)
          bad("face(" + detail::str(f) + ") corner " + detail::str(k) + " = " +
              detail::str(static_cast<long long>(t[std::size_t(k)])) + " is outside [0, " + detail::str(nv) + ")");
      }
    }
  }
  if (badFaces > 5) bad(detail::str(badFaces - 5) + " more out-of-range face corners");

  const auto V = vertexMatrix(m);
  if (std::size_t(V.rows()) != nv) {
    bad("vertexMatrix() has " + detail::str(V.rows()) + " rows, expected " + detail::str(nv));
  } else {
    for (std::size_t i = 0; i < nv; ++i)
      if (!detail::samePoint(V.row(Eigen::Index(i)).transpose(), tr::vertex(m, i))) {
        bad("vertexMatrix() row " + detail::str(i) + " differs from vertex(" + detail::str(i) + ")");
        break;
      }
  }
  const auto F = faceMatrix(m);
  if (std::size_t(F.rows()) != nf) {
    bad("faceMatrix() has " + detail::str(F.rows()) + " rows, expected " + detail::str(nf));
  } else {
    for (std::size_t f = 0; f < nf; ++f) {
      const auto t = tr::face(m, f);
      if (F(Eigen::Index(f), 0) != int(t[0]) || F(Eigen::Index(f), 1) != int(t[1]) || F(Eigen::Index(f), 2) != int(t[2])) {
        bad("faceMatrix() row " + detail::str(f) + " differs from face(" + detail::str(f) + ")");
        break;
      }
    }
  }

  if constexpr (has_vertex_matrix<M>::value) {
    const auto& Z = tr::vertex_matrix(m);
    if (std::size_t(Z.rows()) != nv || Z.cols() != 3) {
      bad("vertex_matrix() is " + detail::str(Z.rows()) + "x" + detail::str(Z.cols()) + ", expected " +
          detail::str(nv) + "x3");
    } else {
      for (std::size_t i = 0; i < nv; ++i)
        if (!detail::samePoint(Z.row(Eigen::Index(i)).transpose().template cast<S>(), tr::vertex(m, i))) {
          bad("vertex_matrix() row " + detail::str(i) + " differs from vertex(" + detail::str(i) + ")");
          break;
        }
    }
  }
  return problems;
}

/// Read-only checks plus, for the sampled vertices, a set_vertex round trip: the written point
/// reads back exactly, the neighbouring vertices and all faces are untouched, vertexMatrix()
/// sees the change, and writing the original back restores the mesh. `m` is left as it was.
template <class M>
std::vector<std::string> mutableMeshAdaptorProblems(M& m, std::size_t expectedVertices, std::size_t expectedFaces) {
  check_mutable_mesh<M>();
  using tr = mesh_traits<M>;
  using S = mesh_scalar_t<M>;
  std::vector<std::string> problems = meshAdaptorProblems(m, expectedVertices, expectedFaces);
  auto bad = [&](const std::string& s) { problems.push_back(s); };
  const std::size_t nv = tr::num_vertices(m), nf = tr::num_faces(m);
  const auto F0 = faceMatrix(m);

  for (std::size_t i : detail::sampleIndices(nv, 64)) {
    const Eigen::Matrix<S, 3, 1> orig = tr::vertex(m, i);
    const bool hasPrev = i > 0, hasNext = i + 1 < nv;
    const Eigen::Matrix<S, 3, 1> prev = hasPrev ? tr::vertex(m, i - 1) : orig;
    const Eigen::Matrix<S, 3, 1> next = hasNext ? tr::vertex(m, i + 1) : orig;
    const Eigen::Matrix<S, 3, 1> q = detail::probePoint(i, orig);
    tr::set_vertex(m, i, q);
    const Eigen::Matrix<S, 3, 1> got = tr::vertex(m, i);
    if (got != q) bad("set_vertex(" + detail::str(i) + ", " + detail::str3(q) + ") reads back " + detail::str3(got));
    if ((hasPrev && tr::vertex(m, i - 1) != prev) || (hasNext && tr::vertex(m, i + 1) != next))
      bad("set_vertex(" + detail::str(i) + ") changed a neighbouring vertex");
    if (vertexMatrix(m).row(Eigen::Index(i)).transpose() != q)
      bad("vertexMatrix() does not see set_vertex(" + detail::str(i) + ")");
    if (tr::num_vertices(m) != nv || tr::num_faces(m) != nf) bad("set_vertex changed the counts");
    tr::set_vertex(m, i, orig);
    if (tr::vertex(m, i) != orig) bad("set_vertex(" + detail::str(i) + ") could not restore the original point");
    if (problems.size() > 8) break;  // enough to diagnose
  }
  if (faceMatrix(m) != F0) bad("set_vertex changed the faces");
  return problems;
}

namespace detail {
inline std::string joinProblems(const std::vector<std::string>& p) {
  std::string s;
  for (const auto& x : p) s += "\n  - " + x;
  return s;
}
}  // namespace detail

}  // namespace conformance
}  // namespace morphage

// --- Catch2 wrappers (when Catch2 is present) ---------------------------------------------------
#if __has_include(<catch2/catch.hpp>) && !defined(MORPHAGE_CONFORMANCE_NO_CATCH)
#include <catch2/catch.hpp>
#define MORPHAGE_CONFORMANCE_HAVE_CATCH 1
#elif __has_include(<catch2/catch_test_macros.hpp>) && !defined(MORPHAGE_CONFORMANCE_NO_CATCH)
#include <catch2/catch_test_macros.hpp>
#define MORPHAGE_CONFORMANCE_HAVE_CATCH 1
#endif

#ifdef MORPHAGE_CONFORMANCE_HAVE_CATCH
namespace morphage {
namespace conformance {
/// Catch2 check: fails the current test case with every problem meshAdaptorProblems finds.
template <class M>
void checkMeshAdaptor(const M& m, std::size_t expectedVertices, std::size_t expectedFaces) {
  const auto problems = meshAdaptorProblems(m, expectedVertices, expectedFaces);
  INFO("mesh adaptor problems:" << detail::joinProblems(problems));
  CHECK(problems.empty());
}
/// Catch2 check including the set_vertex round trip.
template <class M>
void checkMutableMeshAdaptor(M& m, std::size_t expectedVertices, std::size_t expectedFaces) {
  const auto problems = mutableMeshAdaptorProblems(m, expectedVertices, expectedFaces);
  INFO("mutable mesh adaptor problems:" << detail::joinProblems(problems));
  CHECK(problems.empty());
}
}  // namespace conformance
}  // namespace morphage
#endif
