/// \file radiance_hdr.hpp
/// Radiance RGBE (.hdr) images: reading (flat and new-style run-length encoded scanlines,
/// "-Y H +X W" orientation, FORMAT=32-bit_rle_rgbe) into a W x H x 3 float Image, and writing
/// (flat scanlines). Row 0 of the Image is the file's first scanline (the top of the picture).
///
/// Decoding follows the format (and stb_image's stbi__hdr_load): value = mantissa * 2^(e - 136)
/// for e != 0, else 0. Errors are ParseError with the byte offset.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "morphage/core/atomic_file.hpp"
#include "morphage/core/error.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

/// Parses the bytes of a Radiance .hdr file; `name` appears in error messages.
inline Image<float> parseRadianceHDR(std::string_view d, const std::string& name = "<hdr>",
                                     std::size_t maxPixels = std::size_t(1) << 28) {
  std::size_t pos = 0;
  const auto line = [&]() {
    const std::size_t e = d.find('\n', pos);
    if (e == std::string_view::npos) throw ParseError::atByte(name, std::int64_t(pos), "unexpected end of header");
    std::string s(d.substr(pos, e - pos));
    pos = e + 1;
    return s;
  };
  const std::string magic = line();
  if (magic != "#?RADIANCE" && magic != "#?RGBE")
    throw ParseError::atByte(name, 0, "not a Radiance HDR file (expected #?RADIANCE, got '" + magic.substr(0, 20) + "')");
  bool formatOk = false;
  for (;;) {
    const std::size_t at = pos;
    const std::string s = line();
    if (s.empty()) break;
    if (s.rfind("FORMAT=", 0) == 0) {
      if (s != "FORMAT=32-bit_rle_rgbe")
        throw ParseError::atByte(name, std::int64_t(at), "unsupported " + s + " (only 32-bit_rle_rgbe)");
      formatOk = true;
    }
  }
  if (!formatOk) throw ParseError::atByte(name, std::int64_t(pos), "missing FORMAT=32-bit_rle_rgbe");
  const std::size_t resAt = pos;
  const std::string res = line();
  long long H = 0, W = 0;
  {
    std::istringstream in(res);
    std::string a, b;
    in >> a >> H >> b >> W;
    if (!in || a != "-Y" || b != "+X")
      throw ParseError::atByte(name, std::int64_t(resAt), "unsupported resolution line '" + res + "' (expected -Y H +X W)");
  }
  if (W <= 0 || H <= 0 || double(W) * double(H) > double(maxPixels))
    throw ParseError::atByte(name, std::int64_t(resAt), "bad image size " + std::to_string(W) + "x" + std::to_string(H));
  // Each pixel needs at least 4 bytes flat or about 4 bytes / 127 run-length encoded.
  if (double(d.size() - pos) * 128.0 < double(W) * double(H))
    throw ParseError::atByte(name, std::int64_t(pos), "file too short for " + std::to_string(W) + "x" + std::to_string(H));
  Image<float> img(std::size_t(W), std::size_t(H), 3);
  std::vector<unsigned char> scan(std::size_t(W) * 4);
  const auto need = [&](std::size_t n) {
    if (pos + n > d.size()) throw ParseError::atByte(name, std::int64_t(pos), "unexpected end of pixel data");
  };
  const auto u8 = [&](std::size_t i) { return static_cast<unsigned char>(d[i]); };
  for (long long y = 0; y < H; ++y) {
    need(4);
    const bool rle = W >= 8 && W < 32768 && u8(pos) == 2 && u8(pos + 1) == 2 && !(u8(pos + 2) & 0x80);
    if (rle) {
      const long long w = (static_cast<long long>(u8(pos + 2)) << 8) | u8(pos + 3);
      if (w != W)
        throw ParseError::atByte(name, std::int64_t(pos), "scanline width " + std::to_string(w) + ", expected " + std::to_string(W));
      pos += 4;
      for (int c = 0; c < 4; ++c) {
        long long x = 0;
        while (x < W) {
          need(1);
          unsigned count = u8(pos++);
          if (count > 128) {
            count -= 128;
            need(1);
            const unsigned char v = u8(pos++);
            if (x + count > W) throw ParseError::atByte(name, std::int64_t(pos), "run overflows the scanline");
            for (unsigned k = 0; k < count; ++k) scan[std::size_t(x++) * 4 + std::size_t(c)] = v;
          } else {
            if (count == 0 || x + count > W) throw ParseError::atByte(name, std::int64_t(pos), "bad run length");
            need(count);
            for (unsigned k = 0; k < count; ++k) scan[std::size_t(x++) * 4 + std::size_t(c)] = u8(pos++);
          }
        }
      }
    } else {
      need(std::size_t(W) * 4);
      for (std::size_t k = 0; k < std::size_t(W) * 4; ++k) scan[k] = u8(pos++);
    }
    for (long long x = 0; x < W; ++x) {
      const unsigned char* p = &scan[std::size_t(x) * 4];
      const float f = p[3] ? std::ldexp(1.0f, int(p[3]) - 136) : 0.0f;
      for (int c = 0; c < 3; ++c) img(std::size_t(x), std::size_t(y), std::size_t(c)) = float(p[c]) * f;
    }
  }
  return img;
}

/// Reads a Radiance .hdr file. Throws IOError or ParseError.
inline Image<float> readRadianceHDR(const std::string& path) { return parseRadianceHDR(readFileBytes(path), path); }

/// Encodes a W x H x 3 float image (finite, >= 0) as a flat Radiance .hdr file.
inline std::string encodeRadianceHDR(const ImageView<const float>& img) {
  if (img.empty() || img.channels() != 3) throw InvalidArgument("encodeRadianceHDR: need a W x H x 3 image");
  std::string out = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y " + std::to_string(img.height()) + " +X " +
                    std::to_string(img.width()) + "\n";
  out.reserve(out.size() + img.width() * img.height() * 4);
  for (std::size_t y = 0; y < img.height(); ++y)
    for (std::size_t x = 0; x < img.width(); ++x) {
      float c[3];
      for (std::size_t k = 0; k < 3; ++k) {
        c[k] = img(x, y, k);
        if (!(c[k] >= 0) || !std::isfinite(c[k]))
          throw InvalidArgument("encodeRadianceHDR: pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                                ") is negative or not finite");
      }
      const float m = std::max({c[0], c[1], c[2]});
      unsigned char e[4] = {0, 0, 0, 0};
      if (m >= 1e-32f) {
        int ex;
        const float s = std::frexp(m, &ex) * 256.0f / m;
        for (int k = 0; k < 3; ++k) e[k] = static_cast<unsigned char>(std::min(255.0f, c[k] * s));
        e[3] = static_cast<unsigned char>(ex + 128);
      }
      out.append(reinterpret_cast<const char*>(e), 4);
    }
  return out;
}

/// Writes a W x H x 3 float image as a Radiance .hdr file, atomically.
inline void writeRadianceHDR(const std::string& path, const ImageView<const float>& img) {
  const std::string bytes = encodeRadianceHDR(img);
  writeAtomically(path, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
}

}  // namespace morphage
