/// \file inr.hpp
/// Reader of Inrimage volumes (.inr, the format of CGAL's sample CT volumes such as
/// skull_2.9.inr): an ASCII header of a multiple of 256 bytes that starts with "#INRIMAGE-4#{",
/// holds KEY=VALUE lines (XDIM, YDIM, ZDIM, VDIM, TYPE, PIXSIZE, SCALE, CPU, VX, VY, VZ), is padded
/// with newlines and ends with "##}\n"; then the raw voxels, x fastest, then y, then z.
/// CPU=decm/pc/alpha means little endian, sun/sgi big endian.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "morphage/core/atomic_file.hpp"
#include "morphage/core/error.hpp"

namespace morphage {

/// A scalar volume read from an Inrimage file. Voxel (x, y, z) is values[x + dims[0] * (y + dims[1] * z)].
struct InrVolume {
  std::array<std::size_t, 3> dims{{0, 0, 0}};          ///< XDIM, YDIM, ZDIM (voxels)
  Eigen::Vector3d voxelSize = Eigen::Vector3d::Ones();  ///< VX, VY, VZ (file units, usually mm)
  std::vector<float> values;                            ///< dims[0]*dims[1]*dims[2] samples, converted to float
  /// Number of voxels.
  std::size_t size() const noexcept { return dims[0] * dims[1] * dims[2]; }
  /// Sample at voxel (x, y, z); no bounds check.
  float at(std::size_t x, std::size_t y, std::size_t z) const { return values[x + dims[0] * (y + dims[1] * z)]; }
};

namespace detail {

inline std::int64_t inrParseInt(const std::string& file, std::int64_t off, const std::string& key,
                                const std::string& v, std::int64_t lo, std::int64_t hi) {
  std::size_t pos = 0;
  long long r = 0;
  try {
    r = std::stoll(v, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (pos == 0 || pos != v.size() || r < lo || r > hi)
    throw ParseError::atByte(file, off, "Inrimage: " + key + "=" + v + " is not an integer in [" +
                                            std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return std::int64_t(r);
}

inline double inrParseReal(const std::string& file, std::int64_t off, const std::string& key, const std::string& v) {
  std::istringstream is(v);
  is.imbue(std::locale::classic());
  double r = 0;
  is >> r;
  if (!is || !is.eof() || !(r > 0) || !(r < std::numeric_limits<double>::infinity()))
    throw ParseError::atByte(file, off, "Inrimage: " + key + "=" + v + " is not a positive finite number");
  return r;
}

template <class T>
T inrLoad(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(T)];
  for (std::size_t i = 0; i < sizeof(T); ++i) b[i] = swap ? p[sizeof(T) - 1 - i] : p[i];
  T t;
  std::memcpy(&t, b, sizeof(T));
  return t;
}

inline bool hostIsLittleEndian() {
  const std::uint16_t one = 1;
  unsigned char c;
  std::memcpy(&c, &one, 1);
  return c == 1;
}

}  // namespace detail

/// Parses an Inrimage file held in memory (`bytes`, the whole file). `name` is used in error
/// messages. Supported voxel types: TYPE=float with PIXSIZE 32/64, TYPE=unsigned fixed and
/// signed fixed with PIXSIZE 8/16/32; VDIM must be 1. Throws ParseError (with the byte offset
/// of the offending header line, or of the voxel data) when the header is malformed, a key is
/// missing or unsupported, or the file length differs from header + XDIM*YDIM*ZDIM*PIXSIZE/8.
inline InrVolume parseInr(const std::string& bytes, const std::string& name = "<memory>") {
  static const char magic[] = "#INRIMAGE-4#{";
  const std::size_t magicLen = sizeof(magic) - 1;
  if (bytes.size() < 256 || bytes.compare(0, magicLen, magic) != 0)
    throw ParseError::atByte(name, 0, "Inrimage: file does not start with \"#INRIMAGE-4#{\" and a 256-byte header (" +
                                          std::to_string(bytes.size()) + " bytes)");
  // The header ends with the first "##}\n" whose end is at a multiple of 256 bytes.
  std::size_t headerEnd = 0;
  for (std::size_t end = 256; end <= bytes.size(); end += 256)
    if (bytes.compare(end - 4, 4, "##}\n") == 0) {
      headerEnd = end;
      break;
    }
  if (headerEnd == 0)
    throw ParseError::atByte(name, 252, "Inrimage: no header terminator \"##}\\n\" at the end of a 256-byte block");

  std::map<std::string, std::pair<std::string, std::int64_t>> kv;  // key -> (value, byte offset)
  std::size_t pos = magicLen;
  while (pos < headerEnd - 4) {
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos || eol > headerEnd - 4) eol = headerEnd - 4;
    const std::string line = bytes.substr(pos, eol - pos);
    const std::int64_t off = std::int64_t(pos);
    pos = eol + 1;
    if (line.empty() || line[0] == '#') continue;  // padding and comments
    const auto eq = line.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ParseError::atByte(name, off, "Inrimage: header line \"" + line + "\" is not KEY=VALUE");
    const std::string key = line.substr(0, eq);
    if (kv.count(key)) throw ParseError::atByte(name, off, "Inrimage: key " + key + " given twice");
    kv[key] = {line.substr(eq + 1), off};
  }
  auto need = [&](const std::string& key) -> const std::pair<std::string, std::int64_t>& {
    auto it = kv.find(key);
    if (it == kv.end()) throw ParseError::atByte(name, std::int64_t(magicLen), "Inrimage: header lacks " + key);
    return it->second;
  };

  InrVolume vol;
  const char* dimKeys[3] = {"XDIM", "YDIM", "ZDIM"};
  for (int d = 0; d < 3; ++d) {
    const auto& e = need(dimKeys[d]);
    vol.dims[std::size_t(d)] = std::size_t(detail::inrParseInt(name, e.second, dimKeys[d], e.first, 1, 1 << 20));
  }
  if (kv.count("VDIM")) {
    const auto& e = kv["VDIM"];
    if (detail::inrParseInt(name, e.second, "VDIM", e.first, 1, 1 << 20) != 1)
      throw ParseError::atByte(name, e.second, "Inrimage: VDIM=" + e.first + " unsupported (expected 1, a scalar volume)");
  }
  const auto& type = need("TYPE");
  const auto& pix = need("PIXSIZE");
  std::string pixs = pix.first;
  if (pixs.size() > 5 && pixs.compare(pixs.size() - 5, 5, " bits") == 0) pixs = pixs.substr(0, pixs.size() - 5);
  const std::int64_t bits = detail::inrParseInt(name, pix.second, "PIXSIZE", pixs, 1, 64);
  enum class Kind { Float, Unsigned, Signed } kind;
  if (type.first == "float") kind = Kind::Float;
  else if (type.first == "unsigned fixed") kind = Kind::Unsigned;
  else if (type.first == "signed fixed") kind = Kind::Signed;
  else
    throw ParseError::atByte(name, type.second,
                             "Inrimage: TYPE=" + type.first + " unsupported (float, unsigned fixed, signed fixed)");
  const bool okBits = kind == Kind::Float ? (bits == 32 || bits == 64) : (bits == 8 || bits == 16 || bits == 32);
  if (!okBits)
    throw ParseError::atByte(name, pix.second, "Inrimage: PIXSIZE=" + pix.first + " unsupported for TYPE=" + type.first);
  if (kv.count("SCALE")) {
    const auto& e = kv["SCALE"];
    if (e.first != "2**0")
      throw ParseError::atByte(name, e.second, "Inrimage: SCALE=" + e.first + " unsupported (expected 2**0)");
  }
  bool little = true;
  if (kv.count("CPU")) {
    const auto& e = kv["CPU"];
    if (e.first == "decm" || e.first == "pc" || e.first == "alpha") little = true;
    else if (e.first == "sun" || e.first == "sgi") little = false;
    else
      throw ParseError::atByte(name, e.second, "Inrimage: CPU=" + e.first + " unknown (decm, pc, alpha, sun, sgi)");
  }
  const char* vKeys[3] = {"VX", "VY", "VZ"};
  for (int d = 0; d < 3; ++d)
    if (kv.count(vKeys[d])) {
      const auto& e = kv[vKeys[d]];
      vol.voxelSize(d) = detail::inrParseReal(name, e.second, vKeys[d], e.first);
    }

  const std::size_t bytesPer = std::size_t(bits / 8);
  const std::size_t n = vol.size();
  // Validate before allocating: n * bytesPer must equal what follows the header.
  const std::size_t avail = bytes.size() - headerEnd;
  if (n > avail / bytesPer || n * bytesPer != avail)
    throw ParseError::atByte(name, std::int64_t(headerEnd),
                             "Inrimage: voxel data has " + std::to_string(avail) + " bytes, expected " +
                                 std::to_string(vol.dims[0]) + "*" + std::to_string(vol.dims[1]) + "*" +
                                 std::to_string(vol.dims[2]) + "*" + std::to_string(bytesPer) + " = " +
                                 (n > avail / bytesPer ? std::string("more") : std::to_string(n * bytesPer)));
  const bool swap = little != detail::hostIsLittleEndian();
  vol.values.resize(n);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data()) + headerEnd;
  for (std::size_t i = 0; i < n; ++i, p += bytesPer) {
    double v = 0;
    if (kind == Kind::Float) v = bits == 32 ? double(detail::inrLoad<float>(p, swap)) : detail::inrLoad<double>(p, swap);
    else if (kind == Kind::Unsigned)
      v = bits == 8 ? double(*p) : bits == 16 ? double(detail::inrLoad<std::uint16_t>(p, swap)) : double(detail::inrLoad<std::uint32_t>(p, swap));
    else
      v = bits == 8 ? double(std::int8_t(*p)) : bits == 16 ? double(detail::inrLoad<std::int16_t>(p, swap)) : double(detail::inrLoad<std::int32_t>(p, swap));
    if (!std::isfinite(v))
      throw ParseError::atByte(name, std::int64_t(headerEnd + i * bytesPer), "Inrimage: voxel " + std::to_string(i) + " is not finite");
    vol.values[i] = float(v);
  }
  return vol;
}

/// Reads an Inrimage file (see parseInr). Throws IOError when it cannot be read.
inline InrVolume readInr(const std::string& path) {
  requireRegularFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IOError(path, "cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IOError(path, "read failed");
  return parseInr(ss.str(), path);
}

}  // namespace morphage
