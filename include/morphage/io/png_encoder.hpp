/// \file png_encoder.hpp
/// PNG encoding of 8- and 16-bit images (1-4 channels) with per-row adaptive filtering and
/// stb's deflate (stored blocks when stb's compressor is not available), plus the CRC-32 and
/// Adler-32 checksums the PNG format uses. io/image_io.hpp writes files with it; the stb
/// inclusion rules of that header apply here too (a private static copy unless
/// MORPHAGE_STB_EXTERNAL is defined or stb_image_write.h was included first).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>

#include <assert.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "morphage/core/error.hpp"
#include "morphage/image/image.hpp"

#include "morphage/io/detail/stb_diagnostics_push.hpp"

#if defined(INCLUDE_STB_IMAGE_WRITE_H)
#define MORPHAGE_STB_WRITE_PRIVATE 0
#elif defined(MORPHAGE_STB_EXTERNAL)
#define MORPHAGE_STB_WRITE_PRIVATE 0
#pragma push_macro("STB_IMAGE_WRITE_IMPLEMENTATION")
#undef STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>
#pragma pop_macro("STB_IMAGE_WRITE_IMPLEMENTATION")
#else
#define MORPHAGE_STB_WRITE_PRIVATE 1
#pragma push_macro("STB_IMAGE_WRITE_IMPLEMENTATION")
#pragma push_macro("STB_IMAGE_WRITE_STATIC")
#undef STB_IMAGE_WRITE_IMPLEMENTATION
#undef STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#include <stb_image_write.h>
#undef STBIWDEF
#pragma pop_macro("STB_IMAGE_WRITE_STATIC")
#pragma pop_macro("STB_IMAGE_WRITE_IMPLEMENTATION")
#endif

#include "morphage/io/detail/stb_diagnostics_pop.hpp"

namespace morphage {
namespace detail {

inline const std::array<std::uint32_t, 256>& crcTable() {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  return table;
}
/// CRC-32 as PNG defines it (ISO 3309), over `n` bytes, continuing from `crc`.
inline std::uint32_t crc32(const unsigned char* p, std::size_t n, std::uint32_t crc = 0) {
  const auto& t = crcTable();
  std::uint32_t c = crc ^ 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = t[(c ^ p[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}
/// Adler-32 checksum of the zlib format.
inline std::uint32_t adler32(const unsigned char* p, std::size_t n) {
  std::uint32_t a = 1, b = 0;
  while (n > 0) {
    const std::size_t chunk = std::min<std::size_t>(n, 5552);  // keeps b below 2^32
    for (std::size_t i = 0; i < chunk; ++i) {
      a += p[i];
      b += a;
    }
    a %= 65521u;
    b %= 65521u;
    p += chunk;
    n -= chunk;
  }
  return (b << 16) | a;
}
/// A zlib stream of stored (uncompressed) deflate blocks: always valid, used when stb's
/// compressor is not available (external stb) or fails.
inline std::string zlibStored(const unsigned char* data, std::size_t n) {
  std::string out;
  out.reserve(n + n / 65535 * 5 + 16);
  out.push_back(char(0x78));
  out.push_back(char(0x01));
  std::size_t pos = 0;
  do {
    const std::size_t len = std::min<std::size_t>(n - pos, 65535);
    const bool last = pos + len == n;
    out.push_back(char(last ? 1 : 0));
    out.push_back(char(len & 0xFF));
    out.push_back(char(len >> 8));
    out.push_back(char(~len & 0xFF));
    out.push_back(char((~len >> 8) & 0xFF));
    out.append(reinterpret_cast<const char*>(data) + pos, len);
    pos += len;
  } while (pos < n);
  const std::uint32_t ad = adler32(data, n);
  for (int s = 24; s >= 0; s -= 8) out.push_back(char((ad >> s) & 0xFF));
  return out;
}

inline void putBE32(std::string& s, std::uint32_t v) {
  for (int sh = 24; sh >= 0; sh -= 8) s.push_back(char((v >> sh) & 0xFF));
}
inline void putChunk(std::string& png, const char* type, const std::string& payload) {
  putBE32(png, std::uint32_t(payload.size()));
  const std::size_t start = png.size();
  png.append(type, 4);
  png += payload;
  putBE32(png, crc32(reinterpret_cast<const unsigned char*>(png.data()) + start, png.size() - start));
}

inline int paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

/// PNG encoder for 8- or 16-bit samples with per-row adaptive filtering (minimum sum of
/// absolute filtered bytes, the usual heuristic). `compressed` = false writes stored blocks.
template <class T>
std::string encodePNG(const ImageView<const T>& img, bool compressed = true) {
  static_assert(std::is_same<T, std::uint8_t>::value || std::is_same<T, std::uint16_t>::value,
                "encodePNG: pixels must be std::uint8_t or std::uint16_t");
  const std::size_t w = img.width(), h = img.height(), c = img.channels();
  if (w == 0 || h == 0) throw InvalidArgument("writePNG: empty image (" + std::to_string(w) + "x" + std::to_string(h) + ")");
  if (c < 1 || c > 4) throw InvalidArgument("writePNG: " + std::to_string(c) + " channels, expected 1 to 4");
  if (w > 0x7FFFFFFFu || h > 0x7FFFFFFFu) throw InvalidArgument("writePNG: image too large for PNG");
  const std::size_t bps = sizeof(T);          // bytes per sample
  const std::size_t bpp = bps * c;            // bytes per pixel (filter distance)
  const std::size_t rowBytes = w * bpp;
  if (rowBytes + 1 > std::size_t(std::numeric_limits<int>::max()) / h)
    throw InvalidArgument("writePNG: image of " + std::to_string(w) + "x" + std::to_string(h) + " too large");
  std::string raw(h * (rowBytes + 1), '\0');
  std::string cur(rowBytes, '\0'), prev(rowBytes, '\0'), trial(rowBytes, '\0'), best(rowBytes, '\0');
  for (std::size_t y = 0; y < h; ++y) {
    const T* src = img.row(y);
    for (std::size_t i = 0; i < w * c; ++i) {
      if (bps == 1) {
        cur[i] = char(src[i]);
      } else {  // PNG stores 16-bit samples big-endian
        cur[2 * i] = char((unsigned(src[i]) >> 8) & 0xFF);
        cur[2 * i + 1] = char(unsigned(src[i]) & 0xFF);
      }
    }
    int bestFilter = 0;
    std::uint64_t bestScore = std::numeric_limits<std::uint64_t>::max();
    for (int f = 0; f < 5; ++f) {
      if (y == 0 && (f == 2 || f == 4)) continue;  // same as Sub/None on the first row
      std::uint64_t score = 0;
      for (std::size_t i = 0; i < rowBytes; ++i) {
        const int x = (unsigned char)cur[i];
        const int a = i >= bpp ? (unsigned char)cur[i - bpp] : 0;
        const int b = (unsigned char)prev[i];
        const int cc = i >= bpp ? (unsigned char)prev[i - bpp] : 0;
        int pred = 0;
        switch (f) {
          case 1: pred = a; break;
          case 2: pred = b; break;
          case 3: pred = (a + b) >> 1; break;
          case 4: pred = paeth(a, b, cc); break;
          default: break;
        }
        const unsigned char v = (unsigned char)((x - pred) & 0xFF);
        trial[i] = char(v);
        score += v < 128 ? v : 256 - v;
      }
      if (score < bestScore) {
        bestScore = score;
        bestFilter = f;
        best.swap(trial);
      }
    }
    raw[y * (rowBytes + 1)] = char(bestFilter);
    std::memcpy(&raw[y * (rowBytes + 1) + 1], best.data(), rowBytes);
    prev.swap(cur);
  }
  std::string idat;
#if MORPHAGE_STB_WRITE_PRIVATE
  if (compressed) {
    int zlen = 0;
    unsigned char* z = stbi_zlib_compress(reinterpret_cast<unsigned char*>(&raw[0]), int(raw.size()), &zlen, 8);
    if (z && zlen > 0) idat.assign(reinterpret_cast<const char*>(z), std::size_t(zlen));
    std::free(z);
  }
#else
  (void)compressed;  // stbi_zlib_compress is not declared by an external stb_image_write.h
#endif
  if (idat.empty()) idat = zlibStored(reinterpret_cast<const unsigned char*>(raw.data()), raw.size());

  static const int colorTypes[5] = {0, 0, 4, 2, 6};
  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  putBE32(ihdr, std::uint32_t(w));
  putBE32(ihdr, std::uint32_t(h));
  ihdr.push_back(char(bps * 8));
  ihdr.push_back(char(colorTypes[c]));
  ihdr.push_back(0);  // deflate
  ihdr.push_back(0);  // adaptive filtering
  ihdr.push_back(0);  // no interlace
  putChunk(png, "IHDR", ihdr);
  putChunk(png, "IDAT", idat);
  putChunk(png, "IEND", std::string());
  return png;
}

}  // namespace detail

/// PNG bytes of an 8-bit image (1-4 channels, any row stride).
inline std::string encodePNG(const ImageView<const std::uint8_t>& img) { return detail::encodePNG(img); }
/// PNG bytes of a 16-bit image (1-4 channels); samples are stored big-endian as PNG requires.
inline std::string encodePNG(const ImageView<const std::uint16_t>& img) { return detail::encodePNG(img); }


}  // namespace morphage
