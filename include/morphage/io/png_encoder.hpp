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
#include <utility>
#include <vector>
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

/// A zlib stream of one fixed-Huffman deflate block with greedy LZ77 matching (RFC 1950/1951):
/// one hash probe per position (4-byte hash, 32 KiB window), no lazy matching. Several times
/// faster than stb's compressor for a somewhat larger output; for big maps where time matters.
inline std::string zlibFast(const unsigned char* data, std::size_t n) {
  std::string out;
  out.reserve(n / 2 + 64);
  out.push_back(char(0x78));
  out.push_back(char(0x01));
  std::uint64_t bits = 0;
  int nbits = 0;
  const auto put = [&](std::uint32_t v, int k) {  // k <= 32 bits, LSB first
    bits |= std::uint64_t(v) << nbits;
    nbits += k;
    while (nbits >= 8) {
      out.push_back(char(bits & 0xFF));
      bits >>= 8;
      nbits -= 8;
    }
  };
  const auto reversed = [](std::uint32_t code, int len) {
    std::uint32_t r = 0;
    for (int i = 0; i < len; ++i) r |= ((code >> i) & 1u) << (len - 1 - i);
    return r;
  };
  // Fixed literal/length codes (RFC 1951 3.2.6), stored bit-reversed for LSB-first output.
  static const auto lit = [] {
    std::array<std::uint32_t, 288> c{};
    std::array<std::uint8_t, 288> l{};
    for (int v = 0; v < 288; ++v) {
      std::uint32_t code;
      int len;
      if (v < 144) { code = 0x30u + unsigned(v); len = 8; }
      else if (v < 256) { code = 0x190u + unsigned(v - 144); len = 9; }
      else if (v < 280) { code = unsigned(v - 256); len = 7; }
      else { code = 0xC0u + unsigned(v - 280); len = 8; }
      std::uint32_t r = 0;
      for (int i = 0; i < len; ++i) r |= ((code >> i) & 1u) << (len - 1 - i);
      c[std::size_t(v)] = r;
      l[std::size_t(v)] = std::uint8_t(len);
    }
    return std::make_pair(c, l);
  }();
  static const unsigned short lenBase[29] = {3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31,
                                             35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
  static const unsigned char lenExtra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
  static const unsigned short distBase[30] = {1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193,
                                              257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
  static const unsigned char distExtra[30] = {0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};
  const auto literal = [&](unsigned v) { put(lit.first[v], lit.second[v]); };
  put(1, 1);  // BFINAL
  put(1, 2);  // BTYPE = 01, fixed Huffman
  constexpr int hashBits = 16;
  std::vector<std::int64_t> head(std::size_t(1) << hashBits, -1);
  const auto hash4 = [&](std::size_t i) {
    std::uint32_t v;
    std::memcpy(&v, data + i, 4);
    return (v * 2654435761u) >> (32 - hashBits);
  };
  std::size_t i = 0;
  while (i < n) {
    std::size_t best = 0, dist = 0;
    if (i + 4 <= n) {
      const std::uint32_t h = hash4(i);
      const std::int64_t cand = head[h];
      head[h] = std::int64_t(i);
      if (cand >= 0 && i - std::size_t(cand) <= 32768) {
        const unsigned char* a = data + cand;
        const unsigned char* b = data + i;
        const std::size_t maxLen = std::min<std::size_t>(258, n - i);
        std::size_t L = 0;
        while (L < maxLen && a[L] == b[L]) ++L;
        if (L >= 4) {
          best = L;
          dist = i - std::size_t(cand);
        }
      }
    }
    if (!best) {
      literal(data[i]);
      ++i;
      continue;
    }
    int lc = 28;
    while (lenBase[lc] > best) --lc;
    literal(257u + unsigned(lc));
    if (lenExtra[lc]) put(std::uint32_t(best - lenBase[lc]), lenExtra[lc]);
    int dc = 29;
    while (distBase[dc] > dist) --dc;
    put(reversed(std::uint32_t(dc), 5), 5);
    if (distExtra[dc]) put(std::uint32_t(dist - distBase[dc]), distExtra[dc]);
    // Index the positions inside the match too (cheap, keeps long runs matching).
    const std::size_t end = std::min(i + best, n >= 4 ? n - 3 : 0);
    for (std::size_t k = i + 1; k < end; ++k) head[hash4(k)] = std::int64_t(k);
    i += best;
  }
  literal(256);  // end of block
  if (nbits > 0) put(0, 8 - nbits);
  const std::uint32_t ad = adler32(data, n);
  for (int sh = 24; sh >= 0; sh -= 8) out.push_back(char((ad >> sh) & 0xFF));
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

/// How the filtered rows are deflated.
enum class PngDeflate { Stored, Best, Fast };

/// PNG encoder for 8- or 16-bit samples with per-row adaptive filtering (minimum sum of
/// absolute filtered bytes, the usual heuristic). Best: stb's compressor (stored blocks when it
/// is not available); Fast: zlibFast; Stored: no compression.
template <class T>
std::string encodePNG(const ImageView<const T>& img, PngDeflate deflate = PngDeflate::Best) {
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
  std::vector<unsigned char> cur(rowBytes), prev(rowBytes, 0), filtered(5 * rowBytes);
  for (std::size_t y = 0; y < h; ++y) {
    const T* src = img.row(y);
    for (std::size_t i = 0; i < w * c; ++i) {
      if (bps == 1) {
        cur[i] = static_cast<unsigned char>(src[i]);
      } else {  // PNG stores 16-bit samples big-endian
        cur[2 * i] = static_cast<unsigned char>((unsigned(src[i]) >> 8) & 0xFF);
        cur[2 * i + 1] = static_cast<unsigned char>(unsigned(src[i]) & 0xFF);
      }
    }
    // All five filters in one pass over the row (each byte and its neighbours read once); the
    // first with the least sum of |filtered byte as signed| wins. On row 0 Up equals None and
    // Paeth equals Sub, and ties keep the earlier filter.
    const unsigned char* X = cur.data();
    const unsigned char* B = prev.data();
    unsigned char *F0 = filtered.data(), *F1 = F0 + rowBytes, *F2 = F1 + rowBytes, *F3 = F2 + rowBytes, *F4 = F3 + rowBytes;
    std::uint64_t score[5] = {0, 0, 0, 0, 0};
    const auto cost = [](unsigned v) { return v < 128 ? v : 256 - v; };
    const auto filterByte = [&](std::size_t i, int xa, int xc) {
      const int x = X[i], b = B[i];
      const int pa = std::abs(b - xc), pb = std::abs(xa - xc), pc = std::abs(xa + b - 2 * xc);
      const int pred = (pa <= pb && pa <= pc) ? xa : (pb <= pc ? b : xc);
      const unsigned f0 = unsigned(x), f1 = unsigned(x - xa) & 0xFFu, f2 = unsigned(x - b) & 0xFFu,
                     f3 = unsigned(x - ((xa + b) >> 1)) & 0xFFu, f4 = unsigned(x - pred) & 0xFFu;
      F0[i] = static_cast<unsigned char>(f0);
      F1[i] = static_cast<unsigned char>(f1);
      F2[i] = static_cast<unsigned char>(f2);
      F3[i] = static_cast<unsigned char>(f3);
      F4[i] = static_cast<unsigned char>(f4);
      score[0] += cost(f0);
      score[1] += cost(f1);
      score[2] += cost(f2);
      score[3] += cost(f3);
      score[4] += cost(f4);
    };
    const std::size_t k0 = std::min(bpp, rowBytes);
    for (std::size_t i = 0; i < k0; ++i) filterByte(i, 0, 0);  // no left neighbour: a = c = 0
    for (std::size_t i = k0; i < rowBytes; ++i) filterByte(i, X[i - bpp], B[i - bpp]);
    int bestFilter = 0;
    for (int f = 1; f < 5; ++f)
      if (score[f] < score[bestFilter]) bestFilter = f;
    raw[y * (rowBytes + 1)] = char(bestFilter);
    std::memcpy(&raw[y * (rowBytes + 1) + 1], filtered.data() + std::size_t(bestFilter) * rowBytes, rowBytes);
    prev.swap(cur);
  }
  std::string idat;
  if (deflate == PngDeflate::Fast) idat = zlibFast(reinterpret_cast<const unsigned char*>(raw.data()), raw.size());
#if MORPHAGE_STB_WRITE_PRIVATE
  if (deflate == PngDeflate::Best) {
    int zlen = 0;
    unsigned char* z = stbi_zlib_compress(reinterpret_cast<unsigned char*>(&raw[0]), int(raw.size()), &zlen, 8);
    if (z && zlen > 0) idat.assign(reinterpret_cast<const char*>(z), std::size_t(zlen));
    std::free(z);
  }
#else
  // stbi_zlib_compress is not declared by an external stb_image_write.h: Best falls back to stored.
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
/// The same with the fast deflate (detail::zlibFast): several times faster, files somewhat
/// larger. For big maps written in bulk (`morphage age`).
inline std::string encodePNGFast(const ImageView<const std::uint8_t>& img) {
  return detail::encodePNG(img, detail::PngDeflate::Fast);
}
inline std::string encodePNGFast(const ImageView<const std::uint16_t>& img) {
  return detail::encodePNG(img, detail::PngDeflate::Fast);
}


}  // namespace morphage
