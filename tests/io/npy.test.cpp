// NPY against numpy in both directions (dtypes, C/Fortran order, big endian, bool masks,
// scalars), direct and transposed reads, streamed writes of expressions, and corrupt files
// (ParseError with a byte offset).
#include <morphage/core/error.hpp>
#include <morphage/io/npy.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "io/io_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using iotest::BinaryCorrupt;
using iotest::expectBinaryCorrupt;
using iotest::py;
using morphage_test::havePeer;
using morphage_test::run;
using morphage_test::tmpPath;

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
  const auto f4 = readNpyMatrix<float>(d + "/f4.npy");
  REQUIRE(f4.rows() == 3);
  REQUIRE(f4.cols() == 4);
  for (int i = 0; i < 12; ++i) CHECK(f4(i / 4, i % 4) == float(i) * 1.5f - 3.0f);
  const auto f8 = readNpy(d + "/f8F.npy");
  CHECK(f8.fortranOrder);
  const auto f8m = readNpyMatrix<double>(d + "/f8F.npy");
  for (int i = 0; i < 10; ++i) CHECK(f8m(i / 2, i % 2) == double(i) / 7.0);
  const auto i4 = readNpyVector<std::int32_t>(d + "/i4.npy");
  REQUIRE(i4.size() == 7);
  CHECK(i4(6) == -18);
  const auto i8 = readNpy(d + "/i8.npy");
  CHECK(i8.shapeString() == "(2, 3, 4)");
  const auto i8v = i8.toVector<std::int64_t>();
  for (int i = 0; i < 24; ++i) CHECK(i8v[std::size_t(i)] == (std::int64_t(i) - 5) * 1000000000000LL);
  const auto u1 = readNpyMatrix<int>(d + "/u1F.npy");
  for (int i = 0; i < 16; ++i) CHECK(u1(i / 4, i % 4) == (i * 16) % 256);
  const auto be = readNpyMatrix<double>(d + "/be.npy");
  for (int i = 0; i < 9; ++i) CHECK(be(i / 3, i % 3) == i + 0.25);
  const auto f3 = readNpy(d + "/i4F3.npy").toVector<int>();
  for (int i = 0; i < 24; ++i) CHECK(f3[std::size_t(i)] == i);  // C order whatever the file's order
  const auto sc = readNpy(d + "/scalar.npy");
  CHECK(sc.shape.empty());
  CHECK(sc.element<double>(0) == 2.5);
  const auto b1 = readNpy(d + "/b1.npy");  // numpy bool masks
  CHECK(b1.type == NpyType::Bool);
  const auto b1m = readNpyMatrix<int>(d + "/b1.npy");
  for (int i = 0; i < 6; ++i) CHECK(b1m(i / 3, i % 3) == i % 2);
}

TEST_CASE("NPY: files written by morphage load in numpy", "[io][npy]") {
  if (!havePeer("python:numpy")) return;
  const std::string d = tmpPath("npy_ours");
  run("mkdir -p " + d);
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic> f(3, 5);
  for (int i = 0; i < 15; ++i) f(i / 5, i % 5) = float(i) * 0.5f - 1.0f;
  writeNpy(d + "/f.npy", f);
  Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(6, -1.0, 1.0);
  writeNpy(d + "/v.npy", v);
  std::vector<std::int64_t> i8 = {1, -2, 3000000000000LL, 4, 5, 6};
  writeNpy(d + "/i8.npy", i8.data(), {2, 3});
  std::vector<std::uint8_t> u1 = {0, 1, 2, 3, 4, 5, 6, 255};
  writeNpy(d + "/u1F.npy", u1.data(), {2, 4}, true);
  std::vector<std::int32_t> i4 = {7, 8, 9};
  writeNpy(d + "/i4.npy", i4.data(), {3});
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
    const auto M = readNpyMatrix<double>(d + "/" + name + ".npy");
    REQUIRE(M.rows() == 3);
    REQUIRE(M.cols() == 4);
    for (int i = 0; i < 12; ++i) CHECK((M(i / 4, i % 4) == double(float(i) / 3.0f) || M(i / 4, i % 4) == i / 3.0));
    const Eigen::MatrixXd T = readNpyTransposed<double>(d + "/" + name + ".npy");
    CHECK(T == M.transpose());
  }
  const auto v = readNpyTransposed<double>(d + "/v.npy");
  CHECK((v.rows() == 1 && v.cols() == 5));
  const auto big = readNpyMatrix<double>(d + "/big.npy");
  const Eigen::MatrixXd bigT = readNpyTransposed<double>(d + "/big.npy");
  CHECK(bigT == big.transpose());
  // Column-major matrices and expressions are written in C order unless asked for their storage
  // order; numpy loads each as the same matrix.
  Eigen::MatrixXd cm(3, 4);
  for (int i = 0; i < 12; ++i) cm(i / 4, i % 4) = i / 3.0;
  writeNpy(d + "/cm.npy", cm);
  writeNpy(d + "/cmF.npy", cm, true);
  writeNpy(d + "/expr.npy", (2.0 * cm).block(1, 1, 2, 3));
  writeNpy(d + "/bigT.npy", bigT.transpose());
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
  REQUIRE_NOTHROW(parseNpy(npy(good, 48), "ok.npy"));
  std::string version9 = npy(good, 48);
  version9[6] = 9;
  std::string longHeader = npy(good, 48);
  longHeader[8] = char(0xFF);
  longHeader[9] = char(0x7F);
  const std::vector<BinaryCorrupt> cases = {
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
  for (const auto& c : cases) expectBinaryCorrupt(c, [](const std::string& d) { return parseNpy(d, "bad.npy"); });
  CHECK_THROWS_AS(readNpy(tmpPath("missing.npy")), IOError);
}
