// Helpers shared by the geometry tests: a 3-vector alias and a minimal OBJ reader (v and f
// records only), which keeps the geometry tests independent of io/.
#pragma once

#include <morphage/geometry/triangle_mesh.hpp>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace morphage_test {

template <class S>
using V3 = Eigen::Matrix<S, 3, 1>;

/// Vertex positions and triangles of an OBJ file (texture/normal indices ignored, faces assumed
/// to be triangles). False when the file cannot be opened.
inline bool readObjTriangles(const std::string& path, std::vector<std::array<double, 3>>& pts,
                             std::vector<std::array<std::int32_t, 3>>& tris) {
  std::ifstream in(path);
  if (!in) return false;
  pts.clear();
  tris.clear();
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string tag;
    ss >> tag;
    if (tag == "v") {
      std::array<double, 3> p{};
      ss >> p[0] >> p[1] >> p[2];
      pts.push_back(p);
    } else if (tag == "f") {
      std::array<std::int32_t, 3> t{};
      for (int k = 0; k < 3; ++k) {
        std::string tok;
        ss >> tok;
        t[std::size_t(k)] = std::stoi(tok.substr(0, tok.find('/'))) - 1;
      }
      tris.push_back(t);
    }
  }
  return true;
}

/// The same as a TriangleMesh<double> (empty when the file cannot be read).
inline morphage::TriangleMesh<double> readObjTriangleMesh(const std::string& path) {
  std::vector<std::array<double, 3>> pts;
  std::vector<std::array<std::int32_t, 3>> tris;
  morphage::TriangleMesh<double> m;
  if (!readObjTriangles(path, pts, tris)) return m;
  m.vertices.resize(Eigen::Index(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) m.vertices.row(Eigen::Index(i)) << pts[i][0], pts[i][1], pts[i][2];
  m.faces.resize(Eigen::Index(tris.size()), 3);
  for (std::size_t i = 0; i < tris.size(); ++i) m.faces.row(Eigen::Index(i)) << tris[i][0], tris[i][1], tris[i][2];
  return m;
}

}  // namespace morphage_test
