// A small program a downstream project would write: build a mesh, look at it through the
// traits, save its vertices with io::writeNpy and read them back.
#include <morphage/config.hpp>
#include <morphage/geometry/triangle_mesh.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/traits/mesh_traits.hpp>

#include <cstdio>
#include <string>

template <class M>
double meanZ(const M& m) {
  morphage::check_mesh<M>();
  using tr = morphage::mesh_traits<M>;
  double s = 0;
  for (std::size_t i = 0; i < tr::num_vertices(m); ++i) s += double(tr::vertex(m, i).z());
  return s / double(tr::num_vertices(m));
}

int main(int argc, char** argv) {
  const std::string out = argc > 1 ? argv[1] : "consumer_vertices.npy";
  morphage::TriangleMesh<double> m;
  m.vertices.resize(4, 3);
  m.vertices << 0, 0, 0, 1, 0, 1, 0, 1, 2, 1, 1, 3;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 1, 3, 2;
  m.validate();

  morphage::writeNpy(out, morphage::vertexMatrix(m));
  const auto back = morphage::readNpyMatrix<double>(out);
  if (back.rows() != 4 || back.cols() != 3 || back != m.vertices) {
    std::fprintf(stderr, "consumer: %s did not read back\n", out.c_str());
    return 1;
  }
  if (meanZ(m) != 1.5) {
    std::fprintf(stderr, "consumer: mean z %g, expected 1.5\n", meanZ(m));
    return 1;
  }
  std::printf("morphage %s consumer OK: %zu vertices, %zu faces, wrote %s\n", MORPHAGE_VERSION_STRING,
              m.numVertices(), m.numFaces(), out.c_str());
  return 0;
}
