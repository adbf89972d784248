// expect: no image_traits<I> specialisation
#include <morphage/image/image.hpp>
struct NotAnImage { int w; };
int main() { morphage::makeView(NotAnImage{3}); }
