// The self-contained progression page of `morphage age`: one HTML file with every frame's textured
// render and shading-only render inlined as base64 PNG data URIs (no network, no external script or
// style sheet), an age slider (<input type=range id="age">, arrow keys work through it) with the
// current age beside it (id="age-label"), and a "shading only" checkbox (id="shading"). Switching
// only changes the src of the one visible <img id="face">. tests/browser drives it in headless
// Chromium; tests/cli/progression_page.test.cpp checks its text.
#pragma once

#include <morphage/core/error.hpp>

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

namespace morphage_cli {

/// One target age: the PNG file bytes of its textured render and of its shading-only render.
struct ProgressionFrame {
  double age = 0.0;
  std::string renderPng;
  std::string shadingPng;
};

namespace detail {

/// Base64 of `bytes` in the standard alphabet of RFC 4648 section 4, with '=' padding, no line breaks.
inline std::string base64Encode(std::string_view bytes) {
  static const char alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const unsigned v = (unsigned(static_cast<unsigned char>(bytes[i])) << 16) |
                       (unsigned(static_cast<unsigned char>(bytes[i + 1])) << 8) |
                       unsigned(static_cast<unsigned char>(bytes[i + 2]));
    out += alphabet[(v >> 18) & 63u];
    out += alphabet[(v >> 12) & 63u];
    out += alphabet[(v >> 6) & 63u];
    out += alphabet[v & 63u];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    unsigned v = unsigned(static_cast<unsigned char>(bytes[i])) << 16;
    if (rest == 2) v |= unsigned(static_cast<unsigned char>(bytes[i + 1])) << 8;
    out += alphabet[(v >> 18) & 63u];
    out += alphabet[(v >> 12) & 63u];
    out += rest == 2 ? alphabet[(v >> 6) & 63u] : '=';
    out += '=';
  }
  return out;
}

/// `s` with the five HTML-special characters (& < > " ') replaced by character references, so it
/// can stand in element text and in quoted attribute values.
inline std::string htmlEscape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

/// A short decimal text that reads back as exactly `age`: 70 -> "70", 42.5 -> "42.5" (fixed
/// notation with up to 6 decimals when that is exact, else the shortest %g form, at most 17
/// significant digits). Plain ASCII, safe in HTML and in a JavaScript string literal.
inline std::string progressionAgeText(double age) {
  char buf[64];
  if (std::fabs(age) < 1e15) {
    for (int decimals = 0; decimals <= 6; ++decimals) {
      std::snprintf(buf, sizeof buf, "%.*f", decimals, age);
      if (std::strtod(buf, nullptr) == age) return buf;
    }
  }
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, age);
    if (std::strtod(buf, nullptr) == age) break;
  }
  return buf;
}

/// The PNG file signature every frame image must start with.
inline bool progressionLooksLikePng(std::string_view bytes) {
  static const char signature[] = "\x89PNG\r\n\x1a\n";
  return bytes.size() > 8 && bytes.compare(0, 8, std::string_view(signature, 8)) == 0;
}

}  // namespace detail

/// The progression page for `frames` (in the given order, the slider's positions 0..n-1), titled
/// `title`, with `note` (e.g. "synthetic model") shown under the title; both are HTML-escaped.
/// Every image is embedded exactly once, as a data URI in the page's script, and the page loads
/// nothing else (its Content-Security-Policy forbids any other source). Throws
/// morphage::InvalidArgument on zero frames, a non-finite age, or an image that is empty or not a PNG.
inline std::string progressionHtml(const std::vector<ProgressionFrame>& frames, const std::string& title,
                                   const std::string& note) {
  morphage::require(!frames.empty(), "progression page: no frames (expected at least one target age)");
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const ProgressionFrame& f = frames[i];
    const std::string where = "progression page: frame " + std::to_string(i);
    morphage::require(std::isfinite(f.age), where + ": age is not finite");
    const char* names[2] = {"textured render", "shading render"};
    const std::string* pngs[2] = {&f.renderPng, &f.shadingPng};
    for (int k = 0; k < 2; ++k) {
      morphage::require(!pngs[k]->empty(), where + " (age " + detail::progressionAgeText(f.age) + "): " +
                                               names[k] + " PNG is empty");
      morphage::require(detail::progressionLooksLikePng(*pngs[k]),
                        where + " (age " + detail::progressionAgeText(f.age) + "): " + names[k] +
                            " is not a PNG file (expected the signature 89 50 4E 47 0D 0A 1A 0A, " +
                            std::to_string(pngs[k]->size()) + " bytes given)");
    }
  }
  const std::string t = detail::htmlEscape(title);
  const std::string n = detail::htmlEscape(note);
  const std::string first = detail::progressionAgeText(frames.front().age);
  const std::string last = detail::progressionAgeText(frames.back().age);
  const std::string maxIndex = std::to_string(frames.size() - 1);

  std::string h;
  h.reserve(4096 + [&] {
    std::size_t bytes = 0;
    for (const auto& f : frames) bytes += (f.renderPng.size() + f.shadingPng.size()) * 4 / 3 + 64;
    return bytes;
  }());
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  // Nothing but the inline script and style and data: images may load, not even a favicon.
  h += "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; "
       "style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += "<link rel=\"icon\" href=\"data:,\">\n";
  h += "<title>" + t + "</title>\n";
  h += "<style>\n"
       "body { font-family: sans-serif; margin: 1.5em; background: #f4f4f4; color: #222; }\n"
       "h1 { font-size: 1.4em; margin: 0 0 0.2em 0; }\n"
       "#note { color: #555; margin: 0 0 1em 0; }\n"
       "#face { display: block; max-width: 100%; height: auto; background: #000; }\n"
       ".controls { display: flex; flex-wrap: wrap; align-items: center; gap: 0.6em 1.2em; margin-top: 0.8em; }\n"
       "#age { width: 20em; max-width: 80vw; }\n"
       "#age-label { font-weight: bold; min-width: 3em; display: inline-block; }\n"
       "</style>\n</head>\n<body>\n";
  h += "<h1>" + t + "</h1>\n";
  h += "<p id=\"note\">" + n + "</p>\n";
  h += "<img id=\"face\" alt=\"\">\n";
  h += "<noscript><p>This page needs JavaScript to show the renders.</p></noscript>\n";
  h += "<div class=\"controls\">\n";
  h += "<label for=\"age\">Age</label>\n";
  h += "<span>" + first + "</span>\n";
  h += "<input type=\"range\" id=\"age\" min=\"0\" max=\"" + maxIndex + "\" step=\"1\" value=\"0\" "
       "aria-valuetext=\"age " + first + "\">\n";
  h += "<span>" + last + "</span>\n";
  h += "<span>current age: <output id=\"age-label\" for=\"age\">" + first + "</output></span>\n";
  h += "<label><input type=\"checkbox\" id=\"shading\"> shading only</label>\n";
  h += "</div>\n";
  h += "<script>\n\"use strict\";\n";
  h += "const frames = [\n";
  for (const ProgressionFrame& f : frames) {
    h += "{age: \"" + detail::progressionAgeText(f.age) + "\",\n render: \"data:image/png;base64,";
    h += detail::base64Encode(f.renderPng);
    h += "\",\n shading: \"data:image/png;base64,";
    h += detail::base64Encode(f.shadingPng);
    h += "\"},\n";
  }
  h += "];\n";
  h += "const face = document.getElementById(\"face\");\n"
       "const slider = document.getElementById(\"age\");\n"
       "const label = document.getElementById(\"age-label\");\n"
       "const shading = document.getElementById(\"shading\");\n"
       "function show() {\n"
       "  const i = Math.min(frames.length - 1, Math.max(0, parseInt(slider.value, 10) || 0));\n"
       "  const f = frames[i];\n"
       "  const src = shading.checked ? f.shading : f.render;\n"
       "  if (face.getAttribute(\"src\") !== src) face.src = src;\n"
       "  face.alt = \"face at age \" + f.age + (shading.checked ? \" (shading only)\" : \" (textured)\");\n"
       "  label.textContent = f.age;\n"
       "  slider.setAttribute(\"aria-valuetext\", \"age \" + f.age);\n"
       "}\n"
       "slider.addEventListener(\"input\", show);\n"
       "slider.addEventListener(\"change\", show);\n"
       "shading.addEventListener(\"change\", show);\n"
       "show();\n";
  h += "</script>\n</body>\n</html>\n";
  return h;
}

}  // namespace morphage_cli
