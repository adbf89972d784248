// An algorithm that moves vertices rejects a read-only mesh, naming set_vertex.
// expect: needs mesh_traits<M>::set_vertex
#include <morphage/adaptors/eigen_mesh.hpp>
int main() {
  const Eigen::MatrixXd V(3, 3);
  const Eigen::MatrixXi F(1, 3);
  auto view = morphage::makeEigenMeshView(V, F);
  morphage::check_mutable_mesh<decltype(view)>();
}
