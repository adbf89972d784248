// A contact sheet: RGB images side by side with a caption under each, in a built-in 5x7 pixel
// font (digits, lower-case letters, space and . - : ( ) /), scaled up for legibility.
#pragma once

#include <morphage/core/error.hpp>
#include <morphage/image/image.hpp>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace morphage_cli {

namespace detail {

/// Rows (top first) of a 5x7 glyph, bit 4 = leftmost column; unknown characters draw as '?'.
inline const std::uint8_t* glyph5x7(char ch) {
  static const struct { char c; std::uint8_t r[7]; } font[] = {
      {'0', {14, 17, 19, 21, 25, 17, 14}}, {'1', {4, 12, 4, 4, 4, 4, 14}},     {'2', {14, 17, 1, 2, 4, 8, 31}},
      {'3', {31, 2, 4, 2, 1, 17, 14}},     {'4', {2, 6, 10, 18, 31, 2, 2}},    {'5', {31, 16, 30, 1, 1, 17, 14}},
      {'6', {6, 8, 16, 30, 17, 17, 14}},   {'7', {31, 1, 2, 4, 8, 8, 8}},      {'8', {14, 17, 17, 14, 17, 17, 14}},
      {'9', {14, 17, 17, 15, 1, 2, 12}},   {'a', {0, 0, 14, 1, 15, 17, 15}},   {'b', {16, 16, 22, 25, 17, 17, 30}},
      {'c', {0, 0, 14, 16, 16, 17, 14}},   {'d', {1, 1, 13, 19, 17, 17, 15}},  {'e', {0, 0, 14, 17, 31, 16, 14}},
      {'f', {6, 9, 8, 28, 8, 8, 8}},       {'g', {0, 0, 15, 17, 15, 1, 14}},  {'h', {16, 16, 22, 25, 17, 17, 17}},
      {'i', {4, 0, 12, 4, 4, 4, 14}},      {'j', {2, 0, 6, 2, 2, 18, 12}},     {'k', {16, 16, 18, 20, 24, 20, 18}},
      {'l', {12, 4, 4, 4, 4, 4, 14}},      {'m', {0, 0, 26, 21, 21, 17, 17}},  {'n', {0, 0, 22, 25, 17, 17, 17}},
      {'o', {0, 0, 14, 17, 17, 17, 14}},   {'p', {0, 0, 30, 17, 30, 16, 16}},  {'q', {0, 0, 13, 19, 15, 1, 1}},
      {'r', {0, 0, 22, 25, 16, 16, 16}},   {'s', {0, 0, 14, 16, 14, 1, 30}},   {'t', {8, 8, 28, 8, 8, 9, 6}},
      {'u', {0, 0, 17, 17, 17, 19, 13}},   {'v', {0, 0, 17, 17, 17, 10, 4}},   {'w', {0, 0, 17, 17, 21, 21, 10}},
      {'x', {0, 0, 17, 10, 4, 10, 17}},    {'y', {0, 0, 17, 17, 15, 1, 14}},   {'z', {0, 0, 31, 2, 4, 8, 31}},
      {' ', {0, 0, 0, 0, 0, 0, 0}},        {'.', {0, 0, 0, 0, 0, 12, 12}},     {'-', {0, 0, 0, 14, 0, 0, 0}},
      {':', {0, 12, 12, 0, 12, 12, 0}},    {'(', {2, 4, 8, 8, 8, 4, 2}},       {')', {8, 4, 2, 2, 2, 4, 8}},
      {'/', {1, 1, 2, 4, 8, 16, 16}},      {'?', {14, 17, 1, 2, 4, 0, 4}},
  };
  for (const auto& g : font)
    if (g.c == ch) return g.r;
  return font[sizeof(font) / sizeof(font[0]) - 1].r;
}

}  // namespace detail

/// Draws `text` (lower-cased) into `img` (RGB) at (x, y) with glyph pixels of `scale` x `scale`.
inline void drawText(morphage::Image<std::uint8_t>& img, const std::string& text, int x, int y, int scale,
                     const std::uint8_t rgb[3]) {
  int cx = x;
  for (char ch : text) {
    const char c = (ch >= 'A' && ch <= 'Z') ? char(ch - 'A' + 'a') : ch;
    const std::uint8_t* rows = detail::glyph5x7(c);
    for (int r = 0; r < 7; ++r)
      for (int col = 0; col < 5; ++col) {
        if (!(rows[r] & (16 >> col))) continue;
        for (int dy = 0; dy < scale; ++dy)
          for (int dx = 0; dx < scale; ++dx) {
            const int px = cx + col * scale + dx, py = y + r * scale + dy;
            if (px < 0 || py < 0 || px >= int(img.width()) || py >= int(img.height())) continue;
            for (int k = 0; k < 3; ++k) img(std::size_t(px), std::size_t(py), std::size_t(k)) = rgb[k];
          }
      }
    cx += 6 * scale;
  }
}

/// Width in pixels of `text` drawn at `scale`.
inline int textWidth(const std::string& text, int scale) { return int(text.size()) * 6 * scale - scale; }

/// Images (RGB, any sizes) in one row, each downscaled to `tile` pixels high, with its caption
/// centred below; a footer line (e.g. "synthetic model") at the bottom left when not empty.
inline morphage::Image<std::uint8_t> contactSheet(const std::vector<const morphage::Image<std::uint8_t>*>& images,
                                                  const std::vector<std::string>& captions, int tile,
                                                  const std::string& footer) {
  if (images.empty() || images.size() != captions.size())
    throw morphage::InvalidArgument("contactSheet: need one caption per image and at least one image");
  const int scale = std::max(2, tile / 128), pad = 4 * scale, capH = 7 * scale + 2 * pad;
  const int footH = footer.empty() ? 0 : 7 * scale + pad;
  const int W = int(images.size()) * (tile + pad) + pad, H = tile + 2 * pad + capH + footH;
  morphage::Image<std::uint8_t> out(std::size_t(W), std::size_t(H), 3);
  std::fill(out.data(), out.data() + out.size(), std::uint8_t(24));
  const std::uint8_t white[3] = {235, 235, 235}, grey[3] = {170, 170, 170};
  for (std::size_t i = 0; i < images.size(); ++i) {
    const morphage::Image<std::uint8_t>& im = *images[i];
    if (im.empty() || im.channels() != 3) throw morphage::InvalidArgument("contactSheet: images must be RGB");
    const int x0 = pad + int(i) * (tile + pad), y0 = pad;
    // Box-filtered downscale (square tile; the image is stretched to it only if not square).
    for (int y = 0; y < tile; ++y)
      for (int x = 0; x < tile; ++x) {
        const std::size_t sx0 = std::size_t(x) * im.width() / std::size_t(tile), sx1 = std::max(sx0 + 1, std::size_t(x + 1) * im.width() / std::size_t(tile));
        const std::size_t sy0 = std::size_t(y) * im.height() / std::size_t(tile), sy1 = std::max(sy0 + 1, std::size_t(y + 1) * im.height() / std::size_t(tile));
        unsigned acc[3] = {0, 0, 0}, n = 0;
        for (std::size_t sy = sy0; sy < sy1; ++sy)
          for (std::size_t sx = sx0; sx < sx1; ++sx, ++n)
            for (int k = 0; k < 3; ++k) acc[k] += im(sx, sy, std::size_t(k));
        for (int k = 0; k < 3; ++k) out(std::size_t(x0 + x), std::size_t(y0 + y), std::size_t(k)) = std::uint8_t((acc[k] + n / 2) / n);
      }
    const int tw = textWidth(captions[i], scale);
    drawText(out, captions[i], x0 + (tile - tw) / 2, y0 + tile + pad, scale, white);
  }
  if (!footer.empty()) drawText(out, footer, pad, tile + 2 * pad + capH - pad / 2, std::max(1, scale / 2 + 1), grey);
  return out;
}

}  // namespace morphage_cli
