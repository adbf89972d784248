// Generated test shapes with known geometry (sphere, torus, grid, cube) for geometry, render and
// benchmark code. Not part of the library.
#pragma once

#include <morphage/core/constants.hpp>
#include <morphage/geometry/triangle_mesh.hpp>

#include <cmath>

namespace morphage_test {

/// UV sphere of radius r centred at the origin: `rings` latitude bands, `segments` longitudes;
/// outward (counter-clockwise) orientation, poles are single vertices.
template <class S>
morphage::TriangleMesh<S> uvSphere(int rings, int segments, double r = 1.0) {
  morphage::TriangleMesh<S> m;
  const int nv = 2 + (rings - 1) * segments;
  m.vertices.resize(nv, 3);
  m.vertices.row(0) << S(0), S(0), S(r);
  for (int i = 1; i < rings; ++i) {
    const double th = morphage::kPi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * morphage::kPi * j / segments;
      m.vertices.row(1 + (i - 1) * segments + j) << S(r * std::sin(th) * std::cos(ph)),
          S(r * std::sin(th) * std::sin(ph)), S(r * std::cos(th));
    }
  }
  m.vertices.row(nv - 1) << S(0), S(0), S(-r);
  const int nf = 2 * segments * (rings - 1);
  m.faces.resize(nf, 3);
  int f = 0;
  const auto ring = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.faces.row(f++) << 0, ring(1, j), ring(1, j + 1);
  for (int i = 1; i < rings - 1; ++i)
    for (int j = 0; j < segments; ++j) {
      m.faces.row(f++) << ring(i, j), ring(i + 1, j), ring(i + 1, j + 1);
      m.faces.row(f++) << ring(i, j), ring(i + 1, j + 1), ring(i, j + 1);
    }
  for (int j = 0; j < segments; ++j) m.faces.row(f++) << nv - 1, ring(rings - 1, j + 1), ring(rings - 1, j);
  return m;
}

/// Torus around the z axis: major radius R, minor radius r, nu x nv grid, outward orientation.
template <class S>
morphage::TriangleMesh<S> torus(int nu, int nv, double R = 1.0, double r = 0.3) {
  morphage::TriangleMesh<S> m;
  m.vertices.resize(nu * nv, 3);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * morphage::kPi * i / nu, v = 2 * morphage::kPi * j / nv;
      m.vertices.row(i * nv + j) << S((R + r * std::cos(v)) * std::cos(u)), S((R + r * std::cos(v)) * std::sin(u)),
          S(r * std::sin(v));
    }
  m.faces.resize(2 * nu * nv, 3);
  int f = 0;
  const auto id = [&](int i, int j) { return (i % nu) * nv + (j % nv); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.faces.row(f++) << id(i, j), id(i + 1, j), id(i + 1, j + 1);
      m.faces.row(f++) << id(i, j), id(i + 1, j + 1), id(i, j + 1);
    }
  return m;
}

/// Flat open grid in the z = 0 plane covering [0, nx*h] x [0, ny*h], (nx+1)(ny+1) vertices,
/// normals +z, per-vertex UVs spanning [0, 1]^2.
template <class S>
morphage::TriangleMesh<S> grid(int nx, int ny, double h = 1.0) {
  morphage::TriangleMesh<S> m;
  m.vertices.resize((nx + 1) * (ny + 1), 3);
  m.uvs.resize((nx + 1) * (ny + 1), 2);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      m.vertices.row(j * (nx + 1) + i) << S(i * h), S(j * h), S(0);
      m.uvs.row(j * (nx + 1) + i) << S(double(i) / nx), S(double(j) / ny);
    }
  m.faces.resize(2 * nx * ny, 3);
  int f = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
      m.faces.row(f++) << a, b, c;
      m.faces.row(f++) << a, c, d;
    }
  return m;
}

/// Unit cube [0,1]^3 with each square split along a diagonal, outward orientation.
inline morphage::TriangleMesh<double> cube() {
  morphage::TriangleMesh<double> m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.vertices.row(i) << (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  m.faces.resize(12, 3);
  m.faces << 0, 2, 3, 0, 3, 1,  // z = 0 (normal -z)
      4, 5, 7, 4, 7, 6,         // z = 1
      0, 1, 5, 0, 5, 4,         // y = 0
      2, 6, 7, 2, 7, 3,         // y = 1
      0, 4, 6, 0, 6, 2,         // x = 0
      1, 3, 7, 1, 7, 5;         // x = 1
  return m;
}

}  // namespace morphage_test
