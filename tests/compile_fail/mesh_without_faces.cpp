// A specialisation that forgets face() is named precisely.
// expect: mesh_traits<M>::face\(const M&, std::size_t\)
#include <morphage/traits/mesh_traits.hpp>
struct HalfMesh { std::vector<Eigen::Vector3d> p; };
namespace morphage {
template <> struct mesh_traits<HalfMesh> {
  using scalar = double;
  using index = int;
  static std::size_t num_vertices(const HalfMesh& m) { return m.p.size(); }
  static std::size_t num_faces(const HalfMesh&) { return 0; }
  static Eigen::Vector3d vertex(const HalfMesh& m, std::size_t i) { return m.p[i]; }
};
}
int main() { morphage::check_mesh<HalfMesh>(); }
