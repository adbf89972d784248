// A view over a temporary face matrix would dangle too; it must not compile.
// expect: deleted
#include <morphage/adaptors/eigen_mesh.hpp>
int main() {
  Eigen::MatrixXd V(3, 3);
  auto view = morphage::makeEigenMeshView(V, Eigen::MatrixXi(1, 3));
  (void)view;
}
