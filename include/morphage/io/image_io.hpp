/// \file image_io.hpp
/// PNG and JPEG reading (8-bit, and 16-bit PNG) through stb, and PNG writing (8 and 16 bit,
/// encoded by io/png_encoder.hpp).
///
/// stb is compiled into every translation unit that includes this header as a private
/// (`static`) copy, so several TUs may include it and a program may also use stb itself:
/// - if `stb_image.h` / `stb_image_write.h` were already included when this header is reached,
///   their declarations are used and the program must provide the stb implementation as usual;
/// - defining `MORPHAGE_STB_EXTERNAL` before including this header does the same on purpose
///   (no private copy; link your own `STB_IMAGE_IMPLEMENTATION`);
/// - a TU that defines `STB_IMAGE_IMPLEMENTATION` itself must include stb *before* this header.
///
/// Readers check the file's structure (PNG chunks, lengths, CRCs, IHDR; JPEG markers and frame
/// header) before stb decodes it, and refuse images whose pixel data could not fit in the file,
/// so a tiny file claiming a huge image throws instead of allocating. Errors are
/// `morphage::ParseError` with a byte offset (`IOError` for files that cannot be read).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>

// Headers stb includes, included here first so stb sees them already guarded.
#include <assert.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "morphage/core/error.hpp"
#include "morphage/image/image.hpp"
#include "morphage/core/atomic_file.hpp"
#include "morphage/io/png_encoder.hpp"

#include "morphage/io/detail/stb_diagnostics_push.hpp"

#if defined(STBI_INCLUDE_STB_IMAGE_H)
#define MORPHAGE_STB_IMAGE_PRIVATE 0  // the program's own stb (its implementation section may be here already)
#elif defined(MORPHAGE_STB_EXTERNAL)
#define MORPHAGE_STB_IMAGE_PRIVATE 0
#pragma push_macro("STB_IMAGE_IMPLEMENTATION")
#undef STB_IMAGE_IMPLEMENTATION  // declarations only
#include <stb_image.h>
#pragma pop_macro("STB_IMAGE_IMPLEMENTATION")
#else
#define MORPHAGE_STB_IMAGE_PRIVATE 1
#pragma push_macro("STB_IMAGE_IMPLEMENTATION")
#pragma push_macro("STB_IMAGE_STATIC")
#undef STB_IMAGE_IMPLEMENTATION
#undef STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_STATIC
#if !defined(STBI_ONLY_PNG) && !defined(STBI_ONLY_JPEG)
#define MORPHAGE_DEFINED_STBI_ONLY
#define STBI_ONLY_PNG
#define STBI_ONLY_JPEG
#endif
#include <stb_image.h>
#ifdef MORPHAGE_DEFINED_STBI_ONLY
#undef STBI_ONLY_PNG
#undef STBI_ONLY_JPEG
#undef MORPHAGE_DEFINED_STBI_ONLY
#endif
#undef STBIDEF  // so a later include by the user declares its own (extern) functions
#pragma pop_macro("STB_IMAGE_STATIC")
#pragma pop_macro("STB_IMAGE_IMPLEMENTATION")
#endif


#include "morphage/io/detail/stb_diagnostics_pop.hpp"

namespace morphage {

/// What an image file holds, read from its header without decoding the pixels.
struct ImageInfo {
  std::string format;        ///< "png" or "jpeg"
  std::size_t width = 0;     ///< pixels
  std::size_t height = 0;    ///< pixels
  std::size_t channels = 0;  ///< 1 gray, 2 gray+alpha, 3 RGB, 4 RGBA (as stb decodes it)
  int bitDepth = 8;          ///< bits per channel sample (1, 2, 4, 8 or 16; JPEG: 8)
};

/// Limits a reader applies on top of the format's own consistency checks.
struct ImageReadLimits {
  std::size_t maxPixels = std::size_t(1) << 28;  ///< width * height above this is refused
};

namespace detail {

inline std::uint32_t be32(const unsigned char* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) | std::uint32_t(p[3]);
}

/// Where stb's own errors are reported: the first pixel-data byte the structure check found.
struct Checked {
  ImageInfo info;
  std::int64_t dataOffset = 0;
};

/// Validates PNG structure: signature, chunk lengths and CRCs, IHDR fields, IDAT presence and
/// that the IDAT bytes can possibly inflate to the image the header claims.
inline Checked checkPNG(std::string_view d, const std::string& name, const ImageReadLimits& lim) {
  auto fail = [&](std::size_t off, const std::string& what) { return ParseError::atByte(name, std::int64_t(off), what); };
  const auto* u = reinterpret_cast<const unsigned char*>(d.data());
  if (d.size() < 8 || std::memcmp(d.data(), "\x89PNG\r\n\x1a\n", 8) != 0) throw fail(0, "not a PNG file (bad signature)");
  Checked ck;
  ck.info.format = "png";
  std::size_t pos = 8;
  bool haveIHDR = false, haveIEND = false, havePLTE = false;
  std::uint64_t idatBytes = 0;
  int colorType = 0, interlace = 0;
  std::int64_t firstIDAT = -1;
  while (pos < d.size() && !haveIEND) {
    if (d.size() - pos < 12) throw fail(pos, "truncated chunk header (" + std::to_string(d.size() - pos) + " bytes left)");
    const std::uint32_t len = be32(u + pos);
    if (len > 0x7FFFFFFFu) throw fail(pos, "chunk length " + std::to_string(len) + " exceeds 2^31-1");
    if (std::uint64_t(len) + 12 > d.size() - pos)
      throw fail(pos, "chunk length " + std::to_string(len) + " runs past the end of the file (" +
                          std::to_string(d.size() - pos - 12) + " bytes left)");
    const std::string type(d.data() + pos + 4, 4);
    for (char ch : type)
      if (!((ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z'))) throw fail(pos + 4, "bad chunk type");
    const unsigned char* payload = u + pos + 8;
    const std::uint32_t crc = be32(payload + len);
    if (crc32(u + pos + 4, std::size_t(len) + 4) != crc) throw fail(pos + 8 + len, "CRC mismatch in chunk " + type);
    if (!haveIHDR && type != "IHDR") throw fail(pos, "first chunk is " + type + ", expected IHDR");
    if (type == "IHDR") {
      if (haveIHDR) throw fail(pos, "second IHDR chunk");
      if (len != 13) throw fail(pos, "IHDR length " + std::to_string(len) + ", expected 13");
      haveIHDR = true;
      const std::uint32_t w = be32(payload), h = be32(payload + 4);
      const int depth = payload[8];
      colorType = payload[9];
      interlace = payload[12];
      if (w == 0 || h == 0 || w > 0x7FFFFFFFu || h > 0x7FFFFFFFu)
        throw fail(pos + 8, "bad image size " + std::to_string(w) + "x" + std::to_string(h));
      static const int channelsOf[7] = {1, 0, 3, 1, 2, 0, 4};
      if (colorType > 6 || channelsOf[colorType] == 0) throw fail(pos + 17, "bad color type " + std::to_string(colorType));
      const bool depthOk =
          (colorType == 0 && (depth == 1 || depth == 2 || depth == 4 || depth == 8 || depth == 16)) ||
          (colorType == 3 && (depth == 1 || depth == 2 || depth == 4 || depth == 8)) ||
          ((colorType == 2 || colorType == 4 || colorType == 6) && (depth == 8 || depth == 16));
      if (!depthOk)
        throw fail(pos + 16, "bit depth " + std::to_string(depth) + " not allowed for color type " + std::to_string(colorType));
      if (payload[10] != 0) throw fail(pos + 18, "unknown compression method " + std::to_string(payload[10]));
      if (payload[11] != 0) throw fail(pos + 19, "unknown filter method " + std::to_string(payload[11]));
      if (interlace > 1) throw fail(pos + 20, "unknown interlace method " + std::to_string(interlace));
      if (std::uint64_t(w) * h > lim.maxPixels)
        throw fail(pos + 8, "image of " + std::to_string(w) + "x" + std::to_string(h) + " exceeds the limit of " +
                                std::to_string(lim.maxPixels) + " pixels");
      ck.info.width = w;
      ck.info.height = h;
      ck.info.bitDepth = depth;
      ck.info.channels = colorType == 3 ? 3 : std::size_t(channelsOf[colorType]);
    } else if (type == "PLTE") {
      if (len == 0 || len % 3 != 0 || len > 768) throw fail(pos, "bad PLTE length " + std::to_string(len));
      havePLTE = true;
    } else if (type == "tRNS") {
      if (colorType == 3 || colorType == 0 || colorType == 2) ck.info.channels += 1;
    } else if (type == "IDAT") {
      if (firstIDAT < 0) firstIDAT = std::int64_t(pos + 8);
      idatBytes += len;
    } else if (type == "IEND") {
      haveIEND = true;
    } else if (!(type[0] & 0x20)) {
      throw fail(pos + 4, "unknown critical chunk " + type);
    }
    pos += std::size_t(len) + 12;
  }
  if (!haveIHDR) throw fail(pos, "no IHDR chunk");
  if (firstIDAT < 0) throw fail(pos, "no IDAT chunk (no pixel data)");
  if (colorType == 3 && !havePLTE) throw fail(std::size_t(firstIDAT), "palette image without PLTE chunk");
  if (!haveIEND) throw fail(d.size(), "missing IEND chunk (file truncated?)");
  // Deflate cannot expand data by more than 1032:1, so a too-short IDAT is corrupt.
  const std::uint64_t bitsPerPixel = std::uint64_t(ck.info.bitDepth) * std::uint64_t(colorType == 3 ? 1 :
      (colorType == 0 ? 1 : colorType == 2 ? 3 : colorType == 4 ? 2 : 4));
  const std::uint64_t rawBytes = std::uint64_t(ck.info.height) * ((std::uint64_t(ck.info.width) * bitsPerPixel + 7) / 8 + 1);
  if (interlace == 0 && rawBytes > idatBytes * 1032 + 64)
    throw fail(std::size_t(firstIDAT), std::to_string(idatBytes) + " bytes of IDAT cannot hold " +
                                           std::to_string(ck.info.width) + "x" + std::to_string(ck.info.height) +
                                           " pixels (" + std::to_string(rawBytes) + " bytes uncompressed)");
  ck.dataOffset = firstIDAT;
  return ck;
}

/// Validates JPEG structure: every marker segment's length; the frame header (SOF0/1/2); each
/// Huffman table (DHT: class, id, at most 256 codes that fit in the segment) and quantisation
/// table (DQT), also those between the scans of a progressive file; scan headers (SOS).
inline Checked checkJPEG(std::string_view d, const std::string& name, const ImageReadLimits& lim) {
  auto fail = [&](std::size_t off, const std::string& what) { return ParseError::atByte(name, std::int64_t(off), what); };
  const auto* u = reinterpret_cast<const unsigned char*>(d.data());
  if (d.size() < 4 || u[0] != 0xFF || u[1] != 0xD8) throw fail(0, "not a JPEG file (no SOI marker)");
  Checked ck;
  ck.info.format = "jpeg";
  std::size_t pos = 2;
  bool haveSOF = false, haveSOS = false;
  unsigned frameComps = 0;
  while (true) {
    if (pos >= d.size()) {
      if (!haveSOS) throw fail(pos, "file ends before the first scan (SOS)");
      return ck;  // no EOI: a truncated tail is tolerated as by most decoders
    }
    if (u[pos] != 0xFF) throw fail(pos, "expected a marker (0xFF), got byte " + std::to_string(u[pos]));
    while (pos < d.size() && u[pos] == 0xFF) ++pos;  // fill bytes
    if (pos >= d.size()) throw fail(pos, "file ends inside a marker");
    const unsigned m = u[pos];
    const std::size_t markerPos = pos - 1;
    ++pos;
    if (m == 0xD9) {
      if (!haveSOS) throw fail(markerPos, "end of image before any scan");
      return ck;
    }
    if (m == 0xD8 || (m >= 0xD0 && m <= 0xD7) || m == 0x01 || m == 0x00)
      throw fail(markerPos, "unexpected marker 0xFF" + std::to_string(m));
    if (d.size() - pos < 2) throw fail(pos, "truncated segment length");
    const std::size_t len = (std::size_t(u[pos]) << 8) | u[pos + 1];
    if (len < 2) throw fail(pos, "segment length " + std::to_string(len) + " < 2");
    if (len > d.size() - pos) throw fail(pos, "segment length " + std::to_string(len) + " runs past the end of the file");
    const unsigned char* seg = u + pos + 2;  // payload
    const std::size_t n = len - 2;
    if ((m >= 0xC0 && m <= 0xCF) && m != 0xC4 && m != 0xC8 && m != 0xCC) {
      if (m != 0xC0 && m != 0xC1 && m != 0xC2)
        throw fail(markerPos, "unsupported JPEG process (SOF" + std::to_string(m - 0xC0) + "); baseline and progressive only");
      if (haveSOF) throw fail(markerPos, "second frame header");
      if (n < 6) throw fail(pos, "frame header too short");
      const unsigned precision = seg[0];
      const std::size_t h = (std::size_t(seg[1]) << 8) | seg[2];
      const std::size_t w = (std::size_t(seg[3]) << 8) | seg[4];
      frameComps = seg[5];
      if (precision != 8) throw fail(pos + 2, "sample precision " + std::to_string(precision) + ", expected 8");
      if (w == 0 || h == 0) throw fail(pos + 3, "bad image size " + std::to_string(w) + "x" + std::to_string(h));
      if (frameComps != 1 && frameComps != 3 && frameComps != 4)
        throw fail(pos + 7, std::to_string(frameComps) + " components, expected 1, 3 or 4");
      if (n != 6 + 3 * std::size_t(frameComps)) throw fail(pos, "frame header length does not match its component count");
      for (unsigned c = 0; c < frameComps; ++c) {
        const unsigned hv = seg[6 + 3 * c + 1];
        if ((hv >> 4) < 1 || (hv >> 4) > 4 || (hv & 15) < 1 || (hv & 15) > 4)
          throw fail(pos + 2 + 6 + 3 * c + 1, "bad sampling factors");
        if (seg[6 + 3 * c + 2] > 3) throw fail(pos + 2 + 6 + 3 * c + 2, "bad quantisation table id");
      }
      if (w * h > lim.maxPixels)
        throw fail(pos + 3, "image of " + std::to_string(w) + "x" + std::to_string(h) + " exceeds the limit of " +
                                std::to_string(lim.maxPixels) + " pixels");
      ck.info.width = w;
      ck.info.height = h;
      ck.info.channels = frameComps == 1 ? 1 : 3;
      ck.info.bitDepth = 8;
      haveSOF = true;
    } else if (m == 0xC4) {  // DHT: one or more tables
      std::size_t q = 0;
      if (n == 0) throw fail(pos, "empty Huffman table segment");
      while (q < n) {
        if (n - q < 17) throw fail(pos + 2 + q, "truncated Huffman table");
        const unsigned tc = seg[q] >> 4, th = seg[q] & 15;
        if (tc > 1 || th > 3) throw fail(pos + 2 + q, "bad Huffman table class/id");
        std::size_t codes = 0;
        for (int i = 1; i <= 16; ++i) codes += seg[q + std::size_t(i)];
        if (codes > 256) throw fail(pos + 2 + q + 1, "Huffman table with " + std::to_string(codes) + " codes (at most 256)");
        if (codes > n - q - 17) throw fail(pos + 2 + q, "Huffman table runs past its segment");
        q += 17 + codes;
      }
    } else if (m == 0xDB) {  // DQT
      std::size_t q = 0;
      if (n == 0) throw fail(pos, "empty quantisation table segment");
      while (q < n) {
        const unsigned pq = seg[q] >> 4, tq = seg[q] & 15;
        if (pq > 1 || tq > 3) throw fail(pos + 2 + q, "bad quantisation table precision/id");
        const std::size_t tableBytes = pq ? 128 : 64;
        if (n - q - 1 < tableBytes) throw fail(pos + 2 + q, "quantisation table runs past its segment");
        q += 1 + tableBytes;
      }
    } else if (m == 0xDA) {  // SOS, then entropy-coded data up to the next marker
      if (!haveSOF) throw fail(markerPos, "scan (SOS) before the frame header (SOF)");
      if (n < 1) throw fail(pos, "scan header too short");
      const unsigned ns = seg[0];
      if (ns < 1 || ns > 4 || ns > frameComps) throw fail(pos + 2, "scan with " + std::to_string(ns) + " components");
      if (n != 4 + 2 * std::size_t(ns)) throw fail(pos, "scan header length does not match its component count");
      if (!haveSOS) ck.dataOffset = std::int64_t(pos + len);
      haveSOS = true;
      std::size_t e = pos + len;
      while (e < d.size()) {
        if (u[e] == 0xFF && e + 1 < d.size() && u[e + 1] != 0x00 && !(u[e + 1] >= 0xD0 && u[e + 1] <= 0xD7) && u[e + 1] != 0xFF)
          break;
        ++e;
      }
      pos = e;
      continue;
    }
    pos += len;
  }
}

inline Checked check(std::string_view d, const std::string& name, const ImageReadLimits& lim) {
  if (d.size() >= 8 && std::memcmp(d.data(), "\x89PNG", 4) == 0) return checkPNG(d, name, lim);
  if (d.size() >= 2 && (unsigned char)d[0] == 0xFF && (unsigned char)d[1] == 0xD8) return checkJPEG(d, name, lim);
  throw ParseError::atByte(name, 0, "not a PNG or JPEG file (unknown signature)");
}

template <class T>
Image<T> decode(std::string_view data, const std::string& name, int desiredChannels, const ImageReadLimits& lim) {
  if (desiredChannels < 0 || desiredChannels > 4)
    throw InvalidArgument("readImage: desired channels " + std::to_string(desiredChannels) + ", expected 0 to 4");
  if (data.size() > std::size_t(std::numeric_limits<int>::max()))
    throw ParseError::atByte(name, 0, "file larger than 2 GiB");
  const Checked ck = check(data, name, lim);
  int w = 0, h = 0, n = 0;
  const auto* buf = reinterpret_cast<const stbi_uc*>(data.data());
  void* px = std::is_same<T, std::uint16_t>::value
                 ? static_cast<void*>(stbi_load_16_from_memory(buf, int(data.size()), &w, &h, &n, desiredChannels))
                 : static_cast<void*>(stbi_load_from_memory(buf, int(data.size()), &w, &h, &n, desiredChannels));
  if (!px) {
    const char* why = stbi_failure_reason();
    throw ParseError::atByte(name, ck.dataOffset, std::string("cannot decode ") + ck.info.format + " data: " + (why ? why : "unknown error"));
  }
  const std::size_t ch = std::size_t(desiredChannels ? desiredChannels : n);
  Image<T> img;
  try {
    img = Image<T>(std::size_t(w), std::size_t(h), ch);
    std::memcpy(img.data(), px, img.size() * sizeof(T));
  } catch (...) {
    stbi_image_free(px);
    throw;
  }
  stbi_image_free(px);
  return img;
}

}  // namespace detail

/// Header facts of a PNG or JPEG held in memory (no pixel decoding). Throws ParseError.
inline ImageInfo parseImageInfo(std::string_view data, const std::string& name = "<image>",
                                const ImageReadLimits& limits = {}) {
  return detail::check(data, name, limits).info;
}
/// Header facts of a PNG or JPEG file. Throws IOError or ParseError.
inline ImageInfo readImageInfo(const std::string& path, const ImageReadLimits& limits = {}) {
  return parseImageInfo(readFileBytes(path), path, limits);
}

/// Decodes a PNG or JPEG held in memory to 8-bit samples (16-bit PNGs are reduced).
/// `desiredChannels` 0 keeps the file's channels, 1-4 converts (gray, gray+alpha, RGB, RGBA).
/// Result: width x height x channels, interleaved, rows top to bottom.
inline Image<std::uint8_t> parseImage(std::string_view data, const std::string& name = "<image>",
                                      int desiredChannels = 0, const ImageReadLimits& limits = {}) {
  return detail::decode<std::uint8_t>(data, name, desiredChannels, limits);
}
/// Decodes to 16-bit samples: 16-bit PNGs exactly, 8-bit files scaled by 257 (255 -> 65535).
inline Image<std::uint16_t> parseImage16(std::string_view data, const std::string& name = "<image>",
                                         int desiredChannels = 0, const ImageReadLimits& limits = {}) {
  return detail::decode<std::uint16_t>(data, name, desiredChannels, limits);
}
/// Reads a PNG or JPEG file as 8-bit samples. Throws IOError or ParseError.
inline Image<std::uint8_t> readImage(const std::string& path, int desiredChannels = 0,
                                     const ImageReadLimits& limits = {}) {
  return parseImage(readFileBytes(path), path, desiredChannels, limits);
}
/// Reads a PNG (8 or 16 bit) or JPEG file as 16-bit samples. Throws IOError or ParseError.
inline Image<std::uint16_t> readImage16(const std::string& path, int desiredChannels = 0,
                                        const ImageReadLimits& limits = {}) {
  return parseImage16(readFileBytes(path), path, desiredChannels, limits);
}

/// Writes an 8-bit image as PNG, atomically. Throws InvalidArgument or IOError.
inline void writePNG(const std::string& path, const ImageView<const std::uint8_t>& img) {
  const std::string bytes = encodePNG(img);
  writeAtomically(path, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
}
/// Writes a 16-bit image as a 16-bit PNG, atomically. Throws InvalidArgument or IOError.
inline void writePNG(const std::string& path, const ImageView<const std::uint16_t>& img) {
  const std::string bytes = encodePNG(img);
  writeAtomically(path, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
}
/// Writes any adapted image of std::uint8_t or std::uint16_t pixels (Image<T>, ImageView<T>,
/// user types with image_traits) as PNG.
template <class I, class = std::enable_if_t<!std::is_convertible<const I&, ImageView<const std::uint8_t>>::value &&
                                            !std::is_convertible<const I&, ImageView<const std::uint16_t>>::value>>
void writePNG(const std::string& path, const I& img) {
  const auto v = makeView(img);
  using P = typename std::remove_const<typename std::remove_pointer<decltype(v.data())>::type>::type;
  static_assert(std::is_same<P, std::uint8_t>::value || std::is_same<P, std::uint16_t>::value,
                "writePNG: pixels must be std::uint8_t or std::uint16_t (convert float images first)");
  writePNG(path, ImageView<const P>(v));
}

}  // namespace morphage
