// NPY against numpy (both directions), PNG/JPEG against PIL and a python zlib decoder, corrupt
// NPY/PNG/JPEG files (ParseError with a byte offset), and the CLI's image/NPY info.
#include <morphage/io/image_io.hpp>
#include <morphage/io/npy.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/parse_error_check.hpp"
#include "support/test_support.hpp"

using morphage::Image;
using morphage::ParseError;
namespace io = morphage::io;
using namespace morphage_test;

namespace {

int py(const std::string& code, const std::string& name) {
  const std::string script = tmpPath(name + ".py");
  writeTestFile(script, code);
  return run("\"" + python() + "\" " + script);
}

/// A corrupt binary input and the byte offset its error must name (-1: any).
struct Corrupt {
  const char* what;
  std::string data;
  std::int64_t byte;
};

template <class Parse>
void expectCorrupt(const Corrupt& c, Parse parse) {
  expectParseError({c.what, c.data, -1, c.byte}, parse, true);
}

void putBE32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s[at + std::size_t(k)] = char((v >> (24 - 8 * k)) & 0xFF);
}
/// Recomputes the CRC of the chunk starting at `at` (after an edit), so only the edit is wrong.
void fixCRC(std::string& png, std::size_t at) {
  const auto* u = reinterpret_cast<const unsigned char*>(png.data());
  const std::uint32_t len = io::detail_image::be32(u + at);
  putBE32(png, at + 8 + len, io::detail_image::crc32(u + at + 4, len + 4));
}

Image<std::uint8_t> pattern8(std::size_t w, std::size_t h, std::size_t c) {
  Image<std::uint8_t> img(w, h, c);
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x)
      for (std::size_t k = 0; k < c; ++k) img(x, y, k) = std::uint8_t((x * 7 + y * 13 + k * 71 + (x * y) % 5) % 256);
  return img;
}
Image<std::uint16_t> pattern16(std::size_t w, std::size_t h, std::size_t c) {
  Image<std::uint16_t> img(w, h, c);
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x)
      for (std::size_t k = 0; k < c; ++k) img(x, y, k) = std::uint16_t((x * 1733 + y * 977 + k * 13111 + x * y * 31) % 65536);
  return img;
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

// ------------------------------------------------------------------------------------ NPY
TEST_CASE("NPY: files written by numpy (dtypes, C/Fortran order, big endian)", "[io][npy]") {
  if (!havePeer("python:numpy")) return;
  const std::string d = tmpPath("npy_numpy");
  run("mkdir -p " + d);
  REQUIRE(py("import numpy as np\nd='" + d + "'\n"
             "np.save(d+'/f4.npy', (np.arange(12, dtype=np.float32).reshape(3, 4) * 1.5 - 3))\n"
             "np.save(d+'/f8F.npy', np.asfortranarray(np.arange(10, dtype=np.float64).reshape(5, 2) / 7.0))\n"
             "np.save(d+'/i4.npy', np.arange(7, dtype=np.int32) * -3)\n"
             "np.save(d+'/i8.npy', (np.arange(24, dtype=np.int64).reshape(2, 3, 4) - 5) * 10**12)\n"
             "np.save(d+'/u1F.npy', np.asfortranarray(np.arange(16, dtype=np.uint8).reshape(4, 4) * 16))\n"
             "np.save(d+'/be.npy', (np.arange(9, dtype='>f8').reshape(3, 3) + 0.25))\n"
             "np.save(d+'/i4F3.npy', np.asfortranarray(np.arange(24, dtype=np.int32).reshape(2, 3, 4)))\n"
             "np.save(d+'/scalar.npy', np.float64(2.5))\n"
             "np.save(d+'/b1.npy', (np.arange(6).reshape(2, 3) % 2) == 1)\n",
             "npy_make") == 0);
  const auto f4 = io::readNpyMatrix<float>(d + "/f4.npy");
  REQUIRE(f4.rows() == 3);
  REQUIRE(f4.cols() == 4);
  for (int i = 0; i < 12; ++i) CHECK(f4(i / 4, i % 4) == float(i) * 1.5f - 3.0f);
  const auto f8 = io::readNpy(d + "/f8F.npy");
  CHECK(f8.fortranOrder);
  const auto f8m = io::readNpyMatrix<double>(d + "/f8F.npy");
  for (int i = 0; i < 10; ++i) CHECK(f8m(i / 2, i % 2) == double(i) / 7.0);
  const auto i4 = io::readNpyVector<std::int32_t>(d + "/i4.npy");
  REQUIRE(i4.size() == 7);
  CHECK(i4(6) == -18);
  const auto i8 = io::readNpy(d + "/i8.npy");
  CHECK(i8.shapeString() == "(2, 3, 4)");
  const auto i8v = i8.toVector<std::int64_t>();
  for (int i = 0; i < 24; ++i) CHECK(i8v[std::size_t(i)] == (std::int64_t(i) - 5) * 1000000000000LL);
  const auto u1 = io::readNpyMatrix<int>(d + "/u1F.npy");
  for (int i = 0; i < 16; ++i) CHECK(u1(i / 4, i % 4) == (i * 16) % 256);
  const auto be = io::readNpyMatrix<double>(d + "/be.npy");
  for (int i = 0; i < 9; ++i) CHECK(be(i / 3, i % 3) == i + 0.25);
  const auto f3 = io::readNpy(d + "/i4F3.npy").toVector<int>();
  for (int i = 0; i < 24; ++i) CHECK(f3[std::size_t(i)] == i);  // C order whatever the file's order
  const auto sc = io::readNpy(d + "/scalar.npy");
  CHECK(sc.shape.empty());
  CHECK(sc.element<double>(0) == 2.5);
  const auto b1 = io::readNpy(d + "/b1.npy");  // numpy bool masks
  CHECK(b1.type == io::NpyType::Bool);
  const auto b1m = io::readNpyMatrix<int>(d + "/b1.npy");
  for (int i = 0; i < 6; ++i) CHECK(b1m(i / 3, i % 3) == i % 2);
}

TEST_CASE("NPY: files written by morphage load in numpy", "[io][npy]") {
  if (!havePeer("python:numpy")) return;
  const std::string d = tmpPath("npy_ours");
  run("mkdir -p " + d);
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic> f(3, 5);
  for (int i = 0; i < 15; ++i) f(i / 5, i % 5) = float(i) * 0.5f - 1.0f;
  io::writeNpy(d + "/f.npy", f);
  Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(6, -1.0, 1.0);
  io::writeNpy(d + "/v.npy", v);
  std::vector<std::int64_t> i8 = {1, -2, 3000000000000LL, 4, 5, 6};
  io::writeNpy(d + "/i8.npy", i8.data(), {2, 3});
  std::vector<std::uint8_t> u1 = {0, 1, 2, 3, 4, 5, 6, 255};
  io::writeNpy(d + "/u1F.npy", u1.data(), {2, 4}, true);
  std::vector<std::int32_t> i4 = {7, 8, 9};
  io::writeNpy(d + "/i4.npy", i4.data(), {3});
  CHECK(py("import numpy as np\nd='" + d + "'\n"
           "a = np.load(d+'/f.npy'); assert a.dtype == np.float32 and a.shape == (3, 5)\n"
           "assert (a == np.arange(15, dtype=np.float32).reshape(3, 5) * 0.5 - 1).all()\n"
           "v = np.load(d+'/v.npy'); assert v.shape == (6,) and np.allclose(v, np.linspace(-1, 1, 6), rtol=0, atol=1e-15)\n"
           "i = np.load(d+'/i8.npy'); assert i.dtype == np.int64 and (i == [[1, -2, 3000000000000], [4, 5, 6]]).all()\n"
           "u = np.load(d+'/u1F.npy'); assert u.dtype == np.uint8 and np.isfortran(u)\n"
           "assert (u == np.array([0,1,2,3,4,5,6,255], np.uint8).reshape(2, 4, order='F')).all()\n"
           "j = np.load(d+'/i4.npy'); assert j.dtype == np.int32 and list(j) == [7, 8, 9]\n",
           "npy_check") == 0);
}

TEST_CASE("NPY: direct reads, transposed reads and streamed writes agree with numpy", "[io][npy]") {
  if (!havePeer("python:numpy")) return;
  const std::string d = tmpPath("npy_fast");
  run("mkdir -p " + d);
  // Large enough (> 8 MB) for the prefaulted direct path, small ones for the rest.
  REQUIRE(py("import numpy as np\nd='" + d + "'\n"
             "r = np.random.default_rng(3)\n"
             "np.save(d+'/big.npy', r.standard_normal((37, 40000)))\n"
             "np.save(d+'/c.npy', np.arange(12, dtype=np.float64).reshape(3, 4) / 3)\n"
             "np.save(d+'/f.npy', np.asfortranarray(np.arange(12, dtype=np.float64).reshape(3, 4) / 3))\n"
             "np.save(d+'/f4.npy', (np.arange(12, dtype=np.float32).reshape(3, 4) / 3))\n"
             "np.save(d+'/be.npy', (np.arange(12, dtype='>f8').reshape(3, 4) / 3))\n"
             "np.save(d+'/v.npy', np.arange(5, dtype=np.float64))\n",
             "npy_fast_make") == 0);
  for (const char* name : {"c", "f", "f4", "be"}) {
    CAPTURE(name);
    const auto M = io::readNpyMatrix<double>(d + "/" + name + ".npy");
    REQUIRE(M.rows() == 3);
    REQUIRE(M.cols() == 4);
    for (int i = 0; i < 12; ++i) CHECK((M(i / 4, i % 4) == double(float(i) / 3.0f) || M(i / 4, i % 4) == i / 3.0));
    const Eigen::MatrixXd T = io::readNpyTransposed<double>(d + "/" + name + ".npy");
    CHECK(T == M.transpose());
  }
  const auto v = io::readNpyTransposed<double>(d + "/v.npy");
  CHECK((v.rows() == 1 && v.cols() == 5));
  const auto big = io::readNpyMatrix<double>(d + "/big.npy");
  const Eigen::MatrixXd bigT = io::readNpyTransposed<double>(d + "/big.npy");
  CHECK(bigT == big.transpose());
  // Column-major matrices and expressions are written in C order unless asked for their storage
  // order; numpy loads each as the same matrix.
  Eigen::MatrixXd cm(3, 4);
  for (int i = 0; i < 12; ++i) cm(i / 4, i % 4) = i / 3.0;
  io::writeNpy(d + "/cm.npy", cm);
  io::writeNpy(d + "/cmF.npy", cm, true);
  io::writeNpy(d + "/expr.npy", (2.0 * cm).block(1, 1, 2, 3));
  io::writeNpy(d + "/bigT.npy", bigT.transpose());
  CHECK(py("import numpy as np\nd='" + d + "'\n"
           "ref = np.arange(12, dtype=np.float64).reshape(3, 4) / 3\n"
           "a = np.load(d+'/cm.npy'); assert not np.isfortran(a) and (a == ref).all()\n"
           "b = np.load(d+'/cmF.npy'); assert np.isfortran(b) and (b == ref).all()\n"
           "e = np.load(d+'/expr.npy'); assert e.shape == (2, 3) and (e == 2 * ref[1:, 1:]).all()\n"
           "assert (np.load(d+'/bigT.npy') == np.load(d+'/big.npy')).all()\n",
           "npy_fast_check") == 0);
}

TEST_CASE("NPY: corrupt files raise ParseError with a byte offset", "[io][npy][corrupt]") {
  auto npy = [](const std::string& header, std::size_t dataBytes) {
    std::string h = header;
    while ((10 + h.size() + 1) % 64) h += ' ';
    h += '\n';
    std::string s("\x93NUMPY\x01\x00", 8);
    s += char(h.size() & 0xFF);
    s += char(h.size() >> 8);
    return s + h + std::string(dataBytes, '\0');
  };
  const std::string good = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }";
  REQUIRE_NOTHROW(io::parseNpy(npy(good, 48), "ok.npy"));
  std::string version9 = npy(good, 48);
  version9[6] = 9;
  std::string longHeader = npy(good, 48);
  longHeader[8] = char(0xFF);
  longHeader[9] = char(0x7F);
  const std::vector<Corrupt> cases = {
      {"bad magic", "PK\x03\x04 not numpy at all", 0},
      {"too short", std::string("\x93NUMPY\x01", 7), 0},
      {"unknown version", version9, 6},
      {"header longer than the file", longHeader, 10},
      {"no descr", npy("{'fortran_order': False, 'shape': (2, 3), }", 48), 10},
      {"complex dtype", npy("{'descr': '<c16', 'fortran_order': False, 'shape': (2, 3), }", 96), -1},
      {"bad byte order", npy("{'descr': '!f8', 'fortran_order': False, 'shape': (2, 3), }", 48), -1},
      {"fortran_order not a bool", npy("{'descr': '<f8', 'fortran_order': Maybe, 'shape': (2, 3), }", 48), -1},
      {"no shape", npy("{'descr': '<f8', 'fortran_order': False, }", 8), 10},
      {"letter in shape", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, x), }", 48), -1},
      {"truncated data", npy(good, 40), std::int64_t(npy(good, 0).size())},
      {"10^12 elements claimed in a tiny file", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1000000, 1000000), }", 8), -1},
      {"shape overflows size_t", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999, 99999999999, 99999999999), }", 8), -1},
      {"unterminated shape", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3", 48), -1},
  };
  for (const auto& c : cases) expectCorrupt(c, [](const std::string& d) { return io::parseNpy(d, "bad.npy"); });
  CHECK_THROWS_AS(io::readNpy(tmpPath("missing.npy")), morphage::IOError);
}

// ------------------------------------------------------------------------------------ PNG
TEST_CASE("PNG: 8- and 16-bit writes decode identically in python (zlib) and stb", "[io][png]") {
  const std::string d = tmpPath("png_rt");
  run("mkdir -p " + d);
  long long expectSum = 0;
  std::string list;
  for (std::size_t c = 1; c <= 4; ++c) {
    const auto a = pattern8(37, 23, c);
    io::writePNG(d + "/p8_" + std::to_string(c) + ".png", a);
    const auto b = io::readImage(d + "/p8_" + std::to_string(c) + ".png");
    CHECK(b.channels() == c);
    CHECK(b.pixels() == a.pixels());
    const auto a16 = pattern16(29, 17, c);
    io::writePNG(d + "/p16_" + std::to_string(c) + ".png", a16);
    const auto b16 = io::readImage16(d + "/p16_" + std::to_string(c) + ".png");
    CHECK(b16.pixels() == a16.pixels());
    const auto info = io::readImageInfo(d + "/p16_" + std::to_string(c) + ".png");
    CHECK(info.bitDepth == 16);
    CHECK(info.channels == c);
    for (auto v : a.pixels()) expectSum += v;
    for (auto v : a16.pixels()) expectSum += v;
  }
  // A strided view (a sub-rectangle) writes only its pixels.
  auto big = pattern8(50, 40, 3);
  morphage::ImageView<const std::uint8_t> sub(big.data() + (5 * 50 + 3) * 3, 20, 10, 3, big.stride());
  io::writePNG(d + "/sub.png", sub);
  const auto s = io::readImage(d + "/sub.png");
  REQUIRE(s.width() == 20);
  CHECK(s(0, 0, 1) == big(3, 5, 1));
  CHECK(s(19, 9, 2) == big(22, 14, 2));
  // Stored (uncompressed) deflate, the path used with an external stb, decodes too.
  const std::string stored = io::detail_image::encodePNG<std::uint16_t>(pattern16(11, 7, 3).view(), false);
  CHECK(io::parseImage16(stored, "stored.png").pixels() == pattern16(11, 7, 3).pixels());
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
  const auto ref = io::readNpy(d + "/rgb.npy").toVector<int>();
  const auto rgb = io::readImage(d + "/rgb.png");
  REQUIRE(rgb.width() == 64);
  REQUIRE(rgb.height() == 48);
  REQUIRE(rgb.channels() == 3);
  CHECK(std::vector<int>(rgb.pixels().begin(), rgb.pixels().end()) == ref);
  const auto gray = io::readImage(d + "/gray.png");
  CHECK(gray.channels() == 1);
  CHECK(int(gray(10, 20)) == ref[std::size_t((20 * 64 + 10) * 3)]);
  const auto rgba = io::readImage(d + "/rgba.png");
  CHECK(rgba.channels() == 4);
  CHECK(int(rgba(30, 7, 3)) == 60);
  const auto asRGB = io::readImage(d + "/rgba.png", 3);  // channel conversion on request
  CHECK(asRGB.channels() == 3);
  const auto g16 = io::readImage16(d + "/g16.png");
  const auto g16ref = io::readNpy(d + "/g16.npy").toVector<int>();
  CHECK(std::vector<int>(g16.pixels().begin(), g16.pixels().end()) == g16ref);
  CHECK(io::readImageInfo(d + "/g16.png").bitDepth == 16);
  const auto pal = io::readImage(d + "/pal.png");
  const auto palRef = io::readNpy(d + "/pal.npy").toVector<int>();
  CHECK(pal.channels() == 3);
  CHECK(std::vector<int>(pal.pixels().begin(), pal.pixels().end()) == palRef);
  // JPEG: stb's and libjpeg's decoders may differ by rounding in the IDCT and upsampling.
  for (const char* name : {"rgb", "gray", "prog"}) {
    INFO(name);
    const auto jpg = io::readImage(d + "/" + name + ".jpg");
    const std::string npyName = std::string(name) == "rgb" ? "jpg" : std::string(name) == "gray" ? "grayjpg" : "prog";
    const auto jref = io::readNpy(d + "/" + npyName + ".npy").toVector<int>();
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
    CHECK(io::readImageInfo(d + "/" + name + ".jpg").format == "jpeg");
  }
}

TEST_CASE("PNG: corrupt files raise ParseError with a byte offset", "[io][png][corrupt]") {
  const std::string good = io::encodePNG(pattern8(16, 8, 3).view());
  REQUIRE_NOTHROW(io::parseImage(good, "ok.png"));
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
  const std::vector<Corrupt> cases = {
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
  for (const auto& c : cases) expectCorrupt(c, [](const std::string& d) { return io::parseImage(d, "bad.png"); });
  CHECK_THROWS_AS(io::readImage(tmpPath("missing.png")), morphage::IOError);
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
  const auto back = io::parseImage(jpg, "ok.jpg");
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
  const std::vector<Corrupt> cases = {
      {"no SOI", "\xFF\xD9" + jpg.substr(2), 0},
      {"truncated before the scan", jpg.substr(0, sof + 4), -1},
      {"zero height", zero, std::int64_t(sof + 5)},
      {"huge size", huge, std::int64_t(sof + 5)},
      {"segment length past the end", badLen, 4},
      {"garbage instead of a marker", jpg.substr(0, 2) + "garbage" + jpg.substr(2), 2},
  };
  for (const auto& c : cases) expectCorrupt(c, [](const std::string& d) { return io::parseImage(d, "bad.jpg"); });
}

TEST_CASE("CLI: morphage info on images and NPY files", "[io][cli]") {
  if (!fileExists(cli())) {
    WARN("morphage CLI not built: " << cli());
    return;
  }
  io::writePNG(tmpPath("cli16.png"), pattern16(33, 21, 3));
  std::vector<float> a(2 * 3 * 4, 1.0f);
  io::writeNpy(tmpPath("cli.npy"), a.data(), {2, 3, 4}, true);
  const std::string out1 = tmpPath("cli_info_png.txt"), out2 = tmpPath("cli_info_npy.txt");
  REQUIRE(run("\"" + cli() + "\" info \"" + tmpPath("cli16.png") + "\" >" + out1) == 0);
  const std::string s1 = readTestFile(out1);
  CHECK(s1.find("width: 33\n") != std::string::npos);
  CHECK(s1.find("height: 21\n") != std::string::npos);
  CHECK(s1.find("channels: 3\n") != std::string::npos);
  CHECK(s1.find("bit depth: 16\n") != std::string::npos);
  REQUIRE(run("\"" + cli() + "\" info \"" + tmpPath("cli.npy") + "\" >" + out2) == 0);
  const std::string s2 = readTestFile(out2);
  CHECK(s2.find("dtype: float32\n") != std::string::npos);
  CHECK(s2.find("shape: (2, 3, 4)\n") != std::string::npos);
  CHECK(s2.find("order: F") != std::string::npos);
  writeTestFile(tmpPath("cli_bad.png"), "\x89PNG\r\n\x1a\n\x00\x00");
  CHECK(run("\"" + cli() + "\" info \"" + tmpPath("cli_bad.png") + "\" >/dev/null 2>&1") != 0);
}
