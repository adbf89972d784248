// The Inrimage volume reader: round trip, endianness and header errors with byte offsets.
#include <morphage/io/inr.hpp>

#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;
namespace {

/// An Inrimage header holding `lines`, padded to a multiple of 256 bytes as the format requires.
std::string inrHeader(const std::string& lines) {
  std::string h = "#INRIMAGE-4#{\n" + lines;
  const std::size_t len = ((h.size() + 4 + 255) / 256) * 256;
  h.append(len - h.size() - 4, '\n');
  return h + "##}\n";
}

}  // namespace

TEST_CASE("Inrimage: round trip, endianness, and header errors", "[io][inr]") {
  // A 3x2x2 float volume, x fastest, little endian (CPU=decm).
  std::vector<float> vals(12);
  for (std::size_t i = 0; i < vals.size(); ++i) vals[i] = float(i) * 0.5f - 1.0f;
  const std::string hdr = "XDIM=3\nYDIM=2\nZDIM=2\nVDIM=1\nTYPE=float\nPIXSIZE=32 bits\nSCALE=2**0\nCPU=decm\nVX=0.5\nVY=0.75\nVZ=2\n";
  std::string file = inrHeader(hdr);
  REQUIRE(file.size() == 256);
  std::string data(vals.size() * 4, '\0');
  for (std::size_t i = 0; i < vals.size(); ++i) {
    std::uint32_t u;
    std::memcpy(&u, &vals[i], 4);
    for (int b = 0; b < 4; ++b) data[4 * i + std::size_t(b)] = char((u >> (8 * b)) & 0xff);  // little endian
  }
  const auto v = parseInr(file + data);
  CHECK(v.dims == std::array<std::size_t, 3>{{3, 2, 2}});
  CHECK(v.voxelSize.isApprox(Eigen::Vector3d(0.5, 0.75, 2)));
  REQUIRE(v.values.size() == 12);
  CHECK(v.at(2, 1, 1) == vals[11]);
  CHECK(v.at(1, 0, 1) == vals[7]);

  // Big endian 16-bit signed (CPU=sun): bytes 0xff 0xfe = -2.
  std::string be = inrHeader("XDIM=2\nYDIM=1\nZDIM=1\nTYPE=signed fixed\nPIXSIZE=16 bits\nCPU=sun\n");
  be += std::string("\xff\xfe\x01\x00", 4);
  const auto w = parseInr(be);
  CHECK(w.values[0] == -2.0f);
  CHECK(w.values[1] == 256.0f);

  auto offsetOf = [](const std::string& bytes) -> std::int64_t {
    try {
      parseInr(bytes, "t.inr");
    } catch (const ParseError& e) {
      return e.byteOffset();
    }
    return -100;  // did not throw
  };
  // Bad magic, truncated, and overlong data.
  CHECK(offsetOf("#INRIMAGE-3#{\n" + file.substr(14) + data) == 0);
  CHECK(offsetOf(file + data.substr(0, 40)) == 256);
  CHECK(offsetOf(file + data + "x") == 256);
  CHECK(offsetOf(file.substr(0, 200)) == 0);
  // Missing terminator.
  std::string noEnd = file;
  noEnd[253] = '\n';
  CHECK(offsetOf(noEnd + data) >= 0);
  // Bad values: the offset is the one of the offending header line.
  const std::string badType = inrHeader("XDIM=3\nYDIM=2\nZDIM=2\nTYPE=complex\nPIXSIZE=32 bits\n");
  CHECK(offsetOf(badType + data) == std::int64_t(badType.find("TYPE=")));
  const std::string badCpu = inrHeader("XDIM=3\nYDIM=2\nZDIM=2\nTYPE=float\nPIXSIZE=32 bits\nCPU=vax\n");
  CHECK(offsetOf(badCpu + data) == std::int64_t(badCpu.find("CPU=")));
  const std::string badDim = inrHeader("XDIM=3x\nYDIM=2\nZDIM=2\nTYPE=float\nPIXSIZE=32 bits\n");
  CHECK(offsetOf(badDim + data) == std::int64_t(badDim.find("XDIM=")));
  const std::string noZ = inrHeader("XDIM=3\nYDIM=2\nTYPE=float\nPIXSIZE=32 bits\n");
  CHECK(offsetOf(noZ + data) >= 0);
  const std::string badPix = inrHeader("XDIM=3\nYDIM=2\nZDIM=2\nTYPE=float\nPIXSIZE=16 bits\n");
  CHECK(offsetOf(badPix + data) == std::int64_t(badPix.find("PIXSIZE=")));
  CHECK_THROWS_AS(readInr(morphage_test::tmpPath("does_not_exist.inr")), IOError);
}
