// A view over a temporary matrix would dangle; it must not compile.
// expect: deleted
#include <morphage/adaptors/eigen_mesh.hpp>
int main() {
  Eigen::MatrixXi F(1, 3);
  auto view = morphage::makeEigenMeshView(Eigen::MatrixXd(3, 3), F);
  (void)view;
}
