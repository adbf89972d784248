// Radiance .hdr reading: a run-length encoded file written by Python against the values Python
// decodes from its own RGBE bytes; round trip through the flat writer; positioned errors.
#include <morphage/io/npy.hpp>
#include <morphage/render/io/radiance_hdr.hpp>

#include <cmath>
#include <filesystem>

#include "support/test_support.hpp"

TEST_CASE("Radiance HDR: reads run-length encoded files written by Python; round trip", "[render][env][io]") {
  if (!morphage_test::havePeer("python:numpy")) return;
  const std::string dir = morphage_test::tmpPath("render_hdr");
  std::filesystem::create_directories(dir);
  const std::string py = dir + "/mk.py", file = dir + "/rle.hdr";
  morphage_test::writeTestFile(py, R"(import numpy as np, sys
W, H = 40, 7
rng = np.random.default_rng(3)
img = np.exp(rng.normal(0, 2, (H, W, 3))).astype(np.float32)
img[:, 10:30, :] = img[0, 10, :]  # runs
m = img.max(axis=2)
e = np.floor(np.log2(m)) + 1
s = 256.0 / np.exp2(e)
rgbe = np.zeros((H, W, 4), np.uint8)
rgbe[..., :3] = np.minimum(255, img * s[..., None]).astype(np.uint8)
rgbe[..., 3] = (e + 128).astype(np.uint8)
out = bytearray(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (H, W))
for y in range(H):
    out += bytes([2, 2, W >> 8, W & 255])
    for c in range(4):
        row = rgbe[y, :, c]
        x = 0
        while x < W:
            r = 1
            while x + r < W and r < 127 and row[x + r] == row[x]:
                r += 1
            if r >= 3:
                out += bytes([128 + r, row[x]]); x += r
            else:
                n = 1
                while x + n < W and n < 128 and not (x + n + 2 < W and row[x + n] == row[x + n + 1] == row[x + n + 2]):
                    n += 1
                out += bytes([n]) + bytes(row[x:x + n]); x += n
open(sys.argv[1], "wb").write(out)
dec = rgbe[..., :3].astype(np.float64) * np.exp2(rgbe[..., 3:4].astype(np.float64) - 136)
np.save(sys.argv[2], dec.astype(np.float32))
)");
  REQUIRE(morphage_test::run("\"" + morphage_test::python() + "\" '" + py + "' '" + file + "' '" + dir + "/dec.npy'") == 0);
  const morphage::Image<float> ours = morphage::readRadianceHDR(file);
  const std::string bytes = morphage_test::readTestFile(file);
  const morphage::NpyArray ref = morphage::readNpy(dir + "/dec.npy");
  REQUIRE(ref.shape == std::vector<std::size_t>{7, 40, 3});
  REQUIRE(ours.width() == 40);
  REQUIRE(ours.height() == 7);
  const std::vector<float> rv = ref.toVector<float>();
  double worst = 0;
  for (std::size_t k = 0; k < rv.size(); ++k) worst = std::max(worst, double(std::abs(ours.data()[k] - rv[k])));
  CHECK(rv[0] > 0);
  CHECK(worst == 0.0);
  // Round trip through our flat writer: within RGBE precision (1/256 of the pixel maximum).
  const std::string flat = dir + "/flat.hdr";
  morphage::writeRadianceHDR(flat, ours.view());
  const morphage::Image<float> back = morphage::readRadianceHDR(flat);
  for (std::size_t k = 0; k < ours.size(); ++k) CHECK(back.data()[k] == Approx(ours.data()[k]).epsilon(1.0 / 128).margin(1e-30));
  // Truncated file: positioned ParseError.
  morphage_test::writeTestFile(dir + "/short.hdr", bytes.substr(0, bytes.size() / 2));
  CHECK_THROWS_AS(morphage::readRadianceHDR(dir + "/short.hdr"), morphage::ParseError);
  morphage_test::writeTestFile(dir + "/bad.hdr", "P6\n1 1\n255\n");
  CHECK_THROWS_WITH(morphage::readRadianceHDR(dir + "/bad.hdr"), Catch::Contains("not a Radiance HDR"));
}
