// A type without mesh_traits must be rejected with the documented message.
// expect: no mesh_traits<M> specialisation
#include <morphage/traits/mesh_traits.hpp>
struct NotAMesh {};
int main() { morphage::check_mesh<NotAMesh>(); }
