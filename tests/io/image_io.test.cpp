// PNG and JPEG: 8- and 16-bit writes decoded by a plain python (zlib) decoder and by stb, files
// written by PIL, and corrupt files (ParseError with a byte offset).
#include <morphage/core/error.hpp>
#include <morphage/image/image.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/io/png_encoder.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "io/io_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using iotest::BinaryCorrupt;
using iotest::expectBinaryCorrupt;
using iotest::pattern16;
using iotest::pattern8;
using iotest::py;
using morphage_test::havePeer;
using morphage_test::readTestFile;
using morphage_test::run;
using morphage_test::tmpPath;
using morphage_test::writeTestFile;

namespace {

void putBE32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s[at + std::size_t(k)] = char((v >> (24 - 8 * k)) & 0xFF);
}
/// Recomputes the CRC of the chunk starting at `at` (after an edit), so only the edit is wrong.
void fixCRC(std::string& png, std::size_t at) {
  const auto* u = reinterpret_cast<const unsigned char*>(png.data());
  const std::uint32_t len = morphage::detail::be32(u + at);
  putBE32(png, at + 8 + len, morphage::detail::crc32(u + at + 4, len + 4));
}

// A PNG decoder in plain python (zlib + unfiltering), independent of stb and PIL; prints
// "w h channels depth sum-of-samples" for non-interlaced 8/16-bit gray/GA/RGB/RGBA files.
const char* kPyPng = R"PY(
import sys, zlib, struct
def decode(path):
    d = open(path, 'rb').read()
    assert d[:8] == b'\x89PNG\r\n\x1a\n'
    pos, idat = 8, b''
    while pos < len(d):
        n, = struct.unpack('>I', d[pos:pos+4]); t = d[pos+4:pos+8]; p = d[pos+8:pos+8+n]
        assert zlib.crc32(t + p) == struct.unpack('>I', d[pos+8+n:pos+12+n])[0], 'crc'
        if t == b'IHDR': w, h, depth, ct, _, _, il = struct.unpack('>IIBBBBB', p)
        if t == b'IDAT': idat += p
        pos += 12 + n
    assert il == 0
    ch = {0: 1, 4: 2, 2: 3, 6: 4}[ct]; bpp = ch * depth // 8; stride = w * bpp
    raw = zlib.decompress(idat); assert len(raw) == h * (stride + 1)
    prev = bytearray(stride); out = []
    for y in range(h):
        f = raw[y * (stride + 1)]; cur = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = cur[i - bpp] if i >= bpp else 0; b = prev[i]; c = prev[i - bpp] if i >= bpp else 0
            if f == 1: cur[i] = (cur[i] + a) & 255
            elif f == 2: cur[i] = (cur[i] + b) & 255
            elif f == 3: cur[i] = (cur[i] + (a + b) // 2) & 255
            elif f == 4:
                p_ = a + b - c; pa, pb, pc = abs(p_ - a), abs(p_ - b), abs(p_ - c)
                cur[i] = (cur[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
            else: assert f == 0
        out.append(bytes(cur)); prev = cur
    data = b''.join(out)
    if depth == 16: vals = struct.unpack('>%dH' % (len(data) // 2), data)
    else: vals = data
    return w, h, ch, depth, vals
)PY";

}  // namespace

TEST_CASE("PNG: 8- and 16-bit writes decode identically in python (zlib) and stb", "[io][png]") {
  const std::string d = tmpPath("png_rt");
  run("mkdir -p " + d);
  long long expectSum = 0;
  std::string list;
  for (std::size_t c = 1; c <= 4; ++c) {
    const auto a = pattern8(37, 23, c);
    writePNG(d + "/p8_" + std::to_string(c) + ".png", a);
    const auto b = readImage(d + "/p8_" + std::to_string(c) + ".png");
    CHECK(b.channels() == c);
    CHECK(b.pixels() == a.pixels());
    const auto a16 = pattern16(29, 17, c);
    writePNG(d + "/p16_" + std::to_string(c) + ".png", a16);
    const auto b16 = readImage16(d + "/p16_" + std::to_string(c) + ".png");
    CHECK(b16.pixels() == a16.pixels());
    const auto info = readImageInfo(d + "/p16_" + std::to_string(c) + ".png");
    CHECK(info.bitDepth == 16);
    CHECK(info.channels == c);
    for (auto v : a.pixels()) expectSum += v;
    for (auto v : a16.pixels()) expectSum += v;
  }
  // A strided view (a sub-rectangle) writes only its pixels.
  auto big = pattern8(50, 40, 3);
  ImageView<const std::uint8_t> sub(big.data() + (5 * 50 + 3) * 3, 20, 10, 3, big.stride());
  writePNG(d + "/sub.png", sub);
  const auto s = readImage(d + "/sub.png");
  REQUIRE(s.width() == 20);
  CHECK(s(0, 0, 1) == big(3, 5, 1));
  CHECK(s(19, 9, 2) == big(22, 14, 2));
  // Stored (uncompressed) deflate, the path used with an external stb, decodes too.
  const std::string stored = morphage::detail::encodePNG<std::uint16_t>(pattern16(11, 7, 3).view(), morphage::detail::PngDeflate::Stored);
  CHECK(parseImage16(stored, "stored.png").pixels() == pattern16(11, 7, 3).pixels());
  writeTestFile(d + "/stored.png", stored);

  if (!havePeer("python:zlib")) return;
  REQUIRE(py(std::string(kPyPng) + "\nimport glob\ntotal = 0\n"
                 "for c in range(1, 5):\n"
                 "    for name, (w, h, depth) in (('p8_', (37, 23, 8)), ('p16_', (29, 17, 16))):\n"
                 "        W, H, C, D, vals = decode('" + d + "/' + name + str(c) + '.png')\n"
                 "        assert (W, H, C, D) == (w, h, c, depth), (W, H, C, D)\n"
                 "        total += sum(vals)\n"
                 "W, H, C, D, vals = decode('" + d + "/stored.png'); assert (W, H, C, D) == (11, 7, 3, 16)\n"
                 "open('" + d + "/sum.txt', 'w').write(str(total))\n",
             "png_zlib") == 0);
  CHECK(readTestFile(d + "/sum.txt") == std::to_string(expectSum));
}

TEST_CASE("PNG: the fast deflate decodes losslessly in stb and python's zlib", "[io][png][fast]") {
  const std::string d = tmpPath("png_fast");
  run("mkdir -p " + d);
  std::vector<Image<std::uint8_t>> imgs;
  imgs.push_back(pattern8(37, 23, 3));
  imgs.push_back(pattern8(1, 1, 1));
  Image<std::uint8_t> noise(300, 200, 4), flat(700, 300, 3), runs(5000, 20, 3);
  std::uint32_t st = 12345;
  for (std::size_t k = 0; k < noise.size(); ++k) {
    st = st * 1664525u + 1013904223u;
    noise.data()[k] = std::uint8_t(st >> 24);
  }
  std::fill(flat.data(), flat.data() + flat.size(), std::uint8_t(200));
  for (std::size_t k = 0; k < runs.size(); ++k) runs.data()[k] = std::uint8_t((k / 7) % 13 * 19);  // repeats far apart
  imgs.push_back(noise);
  imgs.push_back(flat);
  imgs.push_back(runs);
  for (std::size_t i = 0; i < imgs.size(); ++i) {
    const std::string fast = encodePNGFast(imgs[i].view());
    CHECK(parseImage(fast, "fast.png").pixels() == imgs[i].pixels());
    writeTestFile(d + "/f" + std::to_string(i) + ".png", fast);
  }
  // Compressible images shrink (the flat one to almost nothing), noise does not grow much.
  const std::size_t flatBytes = encodePNGFast(flat.view()).size(), noiseBytes = encodePNGFast(noise.view()).size();
  CHECK(flatBytes < flat.size() / 100);
  CHECK(noiseBytes < noise.size() + noise.size() / 8 + 1024);
  const auto p16 = pattern16(29, 17, 2);
  CHECK(parseImage16(encodePNGFast(p16.view()), "fast16.png").pixels() == p16.pixels());

  if (!havePeer("python:zlib")) return;
  REQUIRE(py(std::string(kPyPng) + "\ntotal = 0\n"
                 "for i in range(5):\n"
                 "    W, H, C, D, vals = decode('" + d + "/f' + str(i) + '.png')\n"
                 "    total += sum(vals)\n"
                 "open('" + d + "/sum.txt', 'w').write(str(total))\n",
             "png_fast_zlib") == 0);
  long long expect = 0;
  for (const auto& im : imgs)
    for (auto v : im.pixels()) expect += v;
  CHECK(readTestFile(d + "/sum.txt") == std::to_string(expect));
}

TEST_CASE("PNG/JPEG: files written by PIL read the same in morphage", "[io][png][jpeg]") {
  if (!havePeer("python:PIL")) return;
  const std::string d = tmpPath("pil");
  run("mkdir -p " + d);
  // PIL writes; it also dumps the pixels it decodes as .npy (raw bytes) for comparison.
  REQUIRE(py("import numpy as np\nfrom PIL import Image\nd='" + d + "'\n"
             "y, x = np.mgrid[0:48, 0:64]\n"
             "rgb = np.stack([(x * 4) % 256, (y * 5) % 256, ((x + y) * 3) % 256], -1).astype(np.uint8)\n"
             "Image.fromarray(rgb).save(d+'/rgb.png')\n"
             "Image.fromarray(rgb[:, :, 0]).save(d+'/gray.png')\n"
             "Image.fromarray(np.dstack([rgb, (x * 2).astype(np.uint8)])).save(d+'/rgba.png')\n"
             "g16 = ((x * 1000 + y * 37) % 65536).astype(np.uint16)\n"
             "Image.fromarray(g16).save(d+'/g16.png')\n"
             "Image.fromarray(rgb).convert('P', palette=Image.ADAPTIVE, colors=64).save(d+'/pal.png')\n"
             "np.save(d+'/pal.npy', np.asarray(Image.open(d+'/pal.png').convert('RGB')))\n"
             "np.save(d+'/rgb.npy', rgb); np.save(d+'/g16.npy', g16.astype(np.int32))\n"
             "Image.fromarray(rgb).save(d+'/rgb.jpg', quality=95, subsampling=0)\n"
             "np.save(d+'/jpg.npy', np.asarray(Image.open(d+'/rgb.jpg')))\n"
             "Image.fromarray(rgb[:, :, 1]).save(d+'/gray.jpg', quality=90)\n"
             "np.save(d+'/grayjpg.npy', np.asarray(Image.open(d+'/gray.jpg')))\n"
             "Image.fromarray(rgb).save(d+'/prog.jpg', quality=90, progressive=True)\n"
             "np.save(d+'/prog.npy', np.asarray(Image.open(d+'/prog.jpg')))\n",
             "pil_make") == 0);
  const auto ref = readNpy(d + "/rgb.npy").toVector<int>();
  const auto rgb = readImage(d + "/rgb.png");
  REQUIRE(rgb.width() == 64);
  REQUIRE(rgb.height() == 48);
  REQUIRE(rgb.channels() == 3);
  CHECK(std::vector<int>(rgb.pixels().begin(), rgb.pixels().end()) == ref);
  const auto gray = readImage(d + "/gray.png");
  CHECK(gray.channels() == 1);
  CHECK(int(gray(10, 20)) == ref[std::size_t((20 * 64 + 10) * 3)]);
  const auto rgba = readImage(d + "/rgba.png");
  CHECK(rgba.channels() == 4);
  CHECK(int(rgba(30, 7, 3)) == 60);
  const auto asRGB = readImage(d + "/rgba.png", 3);  // channel conversion on request
  CHECK(asRGB.channels() == 3);
  const auto g16 = readImage16(d + "/g16.png");
  const auto g16ref = readNpy(d + "/g16.npy").toVector<int>();
  CHECK(std::vector<int>(g16.pixels().begin(), g16.pixels().end()) == g16ref);
  CHECK(readImageInfo(d + "/g16.png").bitDepth == 16);
  const auto pal = readImage(d + "/pal.png");
  const auto palRef = readNpy(d + "/pal.npy").toVector<int>();
  CHECK(pal.channels() == 3);
  CHECK(std::vector<int>(pal.pixels().begin(), pal.pixels().end()) == palRef);
  // JPEG: stb's and libjpeg's decoders may differ by rounding in the IDCT and upsampling.
  for (const char* name : {"rgb", "gray", "prog"}) {
    INFO(name);
    const auto jpg = readImage(d + "/" + name + ".jpg");
    const std::string npyName = std::string(name) == "rgb" ? "jpg" : std::string(name) == "gray" ? "grayjpg" : "prog";
    const auto jref = readNpy(d + "/" + npyName + ".npy").toVector<int>();
    REQUIRE(jpg.size() == jref.size());
    double sumAbs = 0;
    int maxAbs = 0;
    for (std::size_t i = 0; i < jref.size(); ++i) {
      const int e = std::abs(int(jpg.pixels()[i]) - jref[i]);
      sumAbs += e;
      maxAbs = std::max(maxAbs, e);
    }
    CHECK(sumAbs / double(jref.size()) < 1.0);
    CHECK(maxAbs <= 8);
    CHECK(readImageInfo(d + "/" + name + ".jpg").format == "jpeg");
  }
}

TEST_CASE("PNG: corrupt files raise ParseError with a byte offset", "[io][png][corrupt]") {
  const std::string good = encodePNG(pattern8(16, 8, 3).view());
  REQUIRE_NOTHROW(parseImage(good, "ok.png"));
  // Layout: signature (8), IHDR chunk at 8 (25 bytes), IDAT chunk at 33, IEND at the end.
  const std::size_t idat = 33;
  std::string badCRC = good;
  badCRC[16] ^= 0x01;  // width byte, CRC left as it was
  auto editIHDR = [&](std::size_t at, char v) {
    std::string s = good;
    s[at] = v;
    fixCRC(s, 8);
    return s;
  };
  std::string w0 = good;
  putBE32(w0, 16, 0);
  fixCRC(w0, 8);
  std::string huge = good;  // 100000 x 100000 claimed by a ~300-byte file
  putBE32(huge, 16, 100000);
  putBE32(huge, 20, 100000);
  fixCRC(huge, 8);
  std::string idatSmall = good;  // 10000 x 10000 RGB: within maxPixels, but ~300 MB from ~100 bytes
  putBE32(idatSmall, 16, 10000);
  putBE32(idatSmall, 20, 10000);
  fixCRC(idatSmall, 8);
  std::string badZlib = good;
  badZlib[idat + 8] = char(0x00);  // zlib header byte (CMF) corrupted, CRC fixed
  badZlib[idat + 9] = char(0x00);
  fixCRC(badZlib, idat);
  std::string critical = good;  // rename IDAT's type to an unknown critical chunk
  critical.replace(idat + 4, 4, "ABCD");
  fixCRC(critical, idat);
  std::string noIDAT = good.substr(0, idat) + good.substr(good.size() - 12);
  std::string lenPast = good;
  putBE32(lenPast, idat, 0x00FFFFFF);
  std::string notFirst = good.substr(0, 8) + good.substr(idat, good.size() - idat - 12) + good.substr(8, 25) +
                         good.substr(good.size() - 12);
  std::string palette = editIHDR(25, 3);  // color type 3 without PLTE
  palette[24] = 8;
  fixCRC(palette, 8);
  const std::vector<BinaryCorrupt> cases = {
      {"bad signature", "\x89PNX\r\n\x1a\n" + good.substr(8), 0},
      {"truncated chunk header", good.substr(0, 14), 8},
      {"chunk length past the end", lenPast, std::int64_t(idat)},
      {"CRC mismatch", badCRC, 29},
      {"first chunk not IHDR", notFirst, 8},
      {"zero width", w0, 16},
      {"bad color type", editIHDR(25, 5), 25},
      {"bit depth 4 for RGB", editIHDR(24, 4), 24},
      {"no IDAT", noIDAT, -1},
      {"missing IEND (truncated)", good.substr(0, good.size() - 12), std::int64_t(good.size() - 12)},
      {"huge size claimed by a tiny file", huge, 16},
      {"IDAT far too small for the size", idatSmall, std::int64_t(idat + 8)},
      {"corrupt zlib stream", badZlib, std::int64_t(idat + 8)},
      {"unknown critical chunk", critical, std::int64_t(idat + 4)},
      {"palette image without PLTE", palette, -1},
      {"interlace method 7", editIHDR(28, 7), 28},
      {"empty file", "", 0},
  };
  for (const auto& c : cases) expectBinaryCorrupt(c, [](const std::string& d) { return parseImage(d, "bad.png"); });
  CHECK_THROWS_AS(readImage(tmpPath("missing.png")), IOError);
}

TEST_CASE("JPEG: corrupt files raise ParseError with a byte offset", "[io][jpeg][corrupt]") {
  // A baseline JPEG written by PIL (stb's JPEG writer trips UBSan's shift check), then broken
  // in several ways.
  if (!havePeer("python:PIL")) return;
  const std::string base = tmpPath("corrupt_base.jpg");
  REQUIRE(py("from PIL import Image\nimport numpy as np\n"
             "a = (np.arange(24 * 16 * 3).reshape(16, 24, 3) * 7 % 256).astype(np.uint8)\n"
             "Image.fromarray(a).save('" + base + "', quality=90)\n",
             "jpg_make") == 0);
  const std::string jpg = readTestFile(base);
  REQUIRE(jpg.size() > 100);
  const auto back = parseImage(jpg, "ok.jpg");
  CHECK(back.width() == 24);
  // Find the frame header (SOF0) to edit its size fields.
  std::size_t sof = jpg.find("\xFF\xC0");
  REQUIRE(sof != std::string::npos);
  std::string zero = jpg;
  zero[sof + 5] = 0;
  zero[sof + 6] = 0;
  std::string huge = jpg;  // 65535 x 65535 claimed: above the pixel limit
  huge[sof + 5] = char(0xFF);
  huge[sof + 6] = char(0xFF);
  huge[sof + 7] = char(0xFF);
  huge[sof + 8] = char(0xFF);
  std::string badLen = jpg;
  badLen[4] = char(0xFF);
  badLen[5] = char(0xFF);
  const std::vector<BinaryCorrupt> cases = {
      {"no SOI", "\xFF\xD9" + jpg.substr(2), 0},
      {"truncated before the scan", jpg.substr(0, sof + 4), -1},
      {"zero height", zero, std::int64_t(sof + 5)},
      {"huge size", huge, std::int64_t(sof + 5)},
      {"segment length past the end", badLen, 4},
      {"garbage instead of a marker", jpg.substr(0, 2) + "garbage" + jpg.substr(2), 2},
  };
  for (const auto& c : cases) expectBinaryCorrupt(c, [](const std::string& d) { return parseImage(d, "bad.jpg"); });
}
