// Exact squared Euclidean distance transform (Felzenszwalb-Huttenlocher) against brute force on
// random site images, with and without the outside of the image counting as sites.
#include <morphage/core/random.hpp>
#include <morphage/image/distance_transform.hpp>
#include <morphage/image/image.hpp>

#include <algorithm>
#include <limits>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("Distance transform equals brute force", "[image][edt]") {
  Random rng(9);
  for (int trial = 0; trial < 6; ++trial) {
    const std::size_t w = 5 + std::size_t(rng.uniformInt(20)), h = 3 + std::size_t(rng.uniformInt(20));
    Image<std::uint8_t> S(w, h, 1, 0);
    for (auto& v : S.pixels()) v = rng.uniform() < (trial == 0 ? 0.0 : 0.05 * trial) ? 1 : 0;
    for (bool outside : {false, true}) {
      const Image<double> d2 = squaredDistanceTransform(S.view(), outside);
      for (std::size_t y = 0; y < h; ++y)
        for (std::size_t x = 0; x < w; ++x) {
          double best = std::numeric_limits<double>::infinity();
          for (long yy = outside ? -1 : 0; yy < long(h) + (outside ? 1 : 0); ++yy)
            for (long xx = outside ? -1 : 0; xx < long(w) + (outside ? 1 : 0); ++xx) {
              const bool in = xx >= 0 && yy >= 0 && xx < long(w) && yy < long(h);
              if (in ? S(std::size_t(xx), std::size_t(yy)) != 0 : true)
                best = std::min(best, double((xx - long(x)) * (xx - long(x)) + (yy - long(y)) * (yy - long(y))));
            }
          CHECK(d2(x, y) == best);
        }
    }
  }
}
