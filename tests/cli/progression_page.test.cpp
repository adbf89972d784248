// examples/cli/progression_page.hpp, the self-contained page of `morphage age`: its base64 encoder
// against the RFC 4648 test vectors, python's base64 module and a decoder written here, the age
// text, HTML escaping, the page's structure (the controls the browser test drives, every PNG
// embedded exactly once in render/shading order and decoding back to its bytes, nothing external),
// and its argument errors. tests/browser/check_progression_page.js runs the page in Chromium.
#include <morphage/image/image.hpp>
#include <morphage/io/png_encoder.hpp>

#include "../../examples/cli/progression_page.hpp"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_support.hpp"

namespace {

// Base64 decoder written from RFC 4648 section 4, independently of the encoder.
std::string progressionPageDecode64(const std::string& s) {
  REQUIRE(s.size() % 4 == 0);
  std::string out;
  unsigned acc = 0;
  int bits = 0;
  for (const char c : s) {
    if (c == '=') break;
    int v = 0;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    else if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    else if (c >= '0' && c <= '9') v = c - '0' + 52;
    else if (c == '+') v = 62;
    else if (c == '/') v = 63;
    else FAIL("not a base64 character: " << int(c));
    acc = (acc << 6) | unsigned(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += char((acc >> bits) & 0xFFu);
    }
  }
  return out;
}

std::size_t progressionPageCount(const std::string& hay, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t p = hay.find(needle); p != std::string::npos; p = hay.find(needle, p + needle.size())) ++n;
  return n;
}

// A small PNG of its own size and content.
std::string progressionPagePng(std::size_t w, std::size_t h, std::size_t c, int seed) {
  morphage::Image<std::uint8_t> img(w, h, c);
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x)
      for (std::size_t k = 0; k < c; ++k) img(x, y, k) = std::uint8_t(seed * 37 + 11 * x + 5 * y + 70 * k);
  return morphage::encodePNG(img.view());
}

std::vector<morphage_cli::ProgressionFrame> progressionPageFrames() {
  std::vector<morphage_cli::ProgressionFrame> f;
  const double ages[3] = {30.0, 42.5, 80.0};
  for (int i = 0; i < 3; ++i)
    f.push_back({ages[i], progressionPagePng(8 + std::size_t(i), 6, 3, i), progressionPagePng(7, 5 + std::size_t(i), 1, 10 + i)});
  return f;
}

// The data:image/png URIs of the page, in document order, decoded.
std::vector<std::string> progressionPageImages(const std::string& html) {
  const std::string prefix = "data:image/png;base64,";
  std::vector<std::string> out;
  for (std::size_t p = html.find(prefix); p != std::string::npos; p = html.find(prefix, p + 1)) {
    std::size_t e = p + prefix.size();
    while (e < html.size() && (std::isalnum(static_cast<unsigned char>(html[e])) || html[e] == '+' ||
                               html[e] == '/' || html[e] == '='))
      ++e;
    out.push_back(progressionPageDecode64(html.substr(p + prefix.size(), e - p - prefix.size())));
  }
  return out;
}

}  // namespace

TEST_CASE("progression page base64: RFC 4648 test vectors", "[cli][progression_page]") {
  using morphage_cli::detail::base64Encode;
  CHECK(base64Encode("") == "");
  CHECK(base64Encode("f") == "Zg==");
  CHECK(base64Encode("fo") == "Zm8=");
  CHECK(base64Encode("foo") == "Zm9v");
  CHECK(base64Encode("foob") == "Zm9vYg==");
  CHECK(base64Encode("fooba") == "Zm9vYmE=");
  CHECK(base64Encode("foobar") == "Zm9vYmFy");
  // Bytes with the high bit set and the last two alphabet characters.
  CHECK(base64Encode(std::string("\xFB\xFF\xBF", 3)) == "+/+/");
  CHECK(base64Encode(std::string("\x00\x00\x00\x00", 4)) == "AAAAAA==");
}

TEST_CASE("progression page base64: random bytes against a decoder and python's base64", "[cli][progression_page]") {
  using morphage_cli::detail::base64Encode;
  std::mt19937 rng(20261216);
  std::vector<std::string> inputs;
  std::string all;
  for (int b = 0; b < 256; ++b) all += char(b);
  inputs.push_back(all);
  for (std::size_t n = 0; n < 40; ++n) {
    std::string s;
    for (std::size_t i = 0; i < n; ++i) s += char(rng() & 0xFFu);
    inputs.push_back(s);
  }
  for (const std::string& s : inputs) {
    const std::string e = base64Encode(s);
    CHECK(e.size() == (s.size() + 2) / 3 * 4);
    CHECK(progressionPageDecode64(e) == s);
  }
  if (morphage_test::havePeer("python:base64")) {
    const std::string dir = morphage_test::tmpPath("progression_page_b64");
    std::filesystem::create_directories(dir);
    for (std::size_t k = 0; k < inputs.size(); k += 7) {
      const std::string in = dir + "/in.bin", out = dir + "/out.txt";
      morphage_test::writeTestFile(in, inputs[k]);
      REQUIRE(morphage_test::run("'" + morphage_test::python() +
                                 "' -c 'import base64,sys; sys.stdout.write(base64.b64encode(open(sys.argv[1],\"rb\").read()).decode())' '" +
                                 in + "' > '" + out + "'") == 0);
      CHECK(base64Encode(inputs[k]) == morphage_test::readTestFile(out));
    }
  }
}

TEST_CASE("progression page: ages as short exact text, HTML escaping", "[cli][progression_page]") {
  using morphage_cli::detail::htmlEscape;
  using morphage_cli::detail::progressionAgeText;
  CHECK(progressionAgeText(70.0) == "70");
  CHECK(progressionAgeText(0.0) == "0");
  CHECK(progressionAgeText(42.5) == "42.5");
  CHECK(progressionAgeText(0.1) == "0.1");
  CHECK(progressionAgeText(-3.25) == "-3.25");
  for (const double a : {1.0 / 3.0, 61.123456789, 1e-9, 2.5e20}) CHECK(std::strtod(progressionAgeText(a).c_str(), nullptr) == a);
  CHECK(progressionAgeText(1.0 / 3.0).size() <= 20);
  CHECK(htmlEscape("plain text 123") == "plain text 123");
  CHECK(htmlEscape("<a href=\"x\">Tom & Jerry's</a>") == "&lt;a href=&quot;x&quot;&gt;Tom &amp; Jerry&#39;s&lt;/a&gt;");
  CHECK(htmlEscape("caf\xC3\xA9") == "caf\xC3\xA9");  // UTF-8 passes through
}

TEST_CASE("progression page: structure, every image once in order, nothing external", "[cli][progression_page]") {
  const auto frames = progressionPageFrames();
  const std::string html = morphage_cli::progressionHtml(frames, "Ageing of <subject> & co", "synthetic \"model\"");
  CHECK(html.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(progressionPageCount(html, "</html>") == 1);
  // The controls the browser test drives.
  CHECK(progressionPageCount(html, "id=\"face\"") == 1);
  CHECK(progressionPageCount(html, "<img id=\"face\"") == 1);
  CHECK(progressionPageCount(html, "<input type=\"range\" id=\"age\" min=\"0\" max=\"2\" step=\"1\" value=\"0\"") == 1);
  CHECK(progressionPageCount(html, "id=\"age-label\"") == 1);
  CHECK(progressionPageCount(html, "<input type=\"checkbox\" id=\"shading\">") == 1);
  CHECK(progressionPageCount(html, "<output id=\"age-label\" for=\"age\">30</output>") == 1);
  // Title and note, escaped (the title in <title> and <h1>).
  CHECK(progressionPageCount(html, "Ageing of &lt;subject&gt; &amp; co") == 2);
  CHECK(progressionPageCount(html, "<subject>") == 0);
  CHECK(progressionPageCount(html, "<p id=\"note\">synthetic &quot;model&quot;</p>") == 1);
  // Ages in the script, in order.
  const std::size_t a0 = html.find("age: \"30\""), a1 = html.find("age: \"42.5\""), a2 = html.find("age: \"80\"");
  CHECK(a0 != std::string::npos);
  CHECK(a1 != std::string::npos);
  CHECK(a2 != std::string::npos);
  CHECK((a0 < a1 && a1 < a2));
  // Six images, each exactly once, in the order render 0, shading 0, render 1, ... (the order
  // check_progression_page.js relies on), decoding back to the given bytes.
  const auto images = progressionPageImages(html);
  REQUIRE(images.size() == 6);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(images[2 * i] == frames[i].renderPng);
    CHECK(images[2 * i + 1] == frames[i].shadingPng);
    CHECK(progressionPageCount(html, morphage_cli::detail::base64Encode(frames[i].renderPng)) == 1);
  }
  // Self-contained: no URL scheme but data:, no external script or style sheet, a CSP that forbids them.
  for (const char* bad : {"http:", "https:", "src=\"//", "href=\"//", "<script src", "rel=\"stylesheet\"", "@import", "url("})
    CHECK(progressionPageCount(html, bad) == 0);
  CHECK(progressionPageCount(html, "default-src 'none'; img-src data:") == 1);
  CHECK(progressionPageCount(html, "<script>") == 1);
  CHECK(progressionPageCount(html, "</script>") == 1);
}

TEST_CASE("progression page: a title that looks like markup or script stays text", "[cli][progression_page]") {
  const auto frames = progressionPageFrames();
  const std::string html = morphage_cli::progressionHtml({frames[0]}, "</script><script>alert(1)</script>", "<!-- x -->");
  CHECK(progressionPageCount(html, "<script>") == 1);
  CHECK(progressionPageCount(html, "</script>") == 1);
  CHECK(progressionPageCount(html, "<!--") == 0);
  CHECK(progressionPageCount(html, "&lt;/script&gt;&lt;script&gt;alert(1)&lt;/script&gt;") == 2);
  // One frame: the slider has a single position.
  CHECK(progressionPageCount(html, "min=\"0\" max=\"0\" step=\"1\"") == 1);
  CHECK(progressionPageImages(html).size() == 2);
}

TEST_CASE("progression page: bad input throws InvalidArgument naming the frame", "[cli][progression_page]") {
  using morphage_cli::progressionHtml;
  using Catch::Matchers::Contains;
  CHECK_THROWS_AS(progressionHtml({}, "t", "n"), morphage::InvalidArgument);
  CHECK_THROWS_WITH(progressionHtml({}, "t", "n"), Contains("no frames"));
  auto frames = progressionPageFrames();
  auto emptyRender = frames;
  emptyRender[1].renderPng.clear();
  CHECK_THROWS_AS(progressionHtml(emptyRender, "t", "n"), morphage::InvalidArgument);
  CHECK_THROWS_WITH(progressionHtml(emptyRender, "t", "n"), Contains("frame 1") && Contains("textured render PNG is empty"));
  auto emptyShading = frames;
  emptyShading[2].shadingPng.clear();
  CHECK_THROWS_WITH(progressionHtml(emptyShading, "t", "n"), Contains("frame 2") && Contains("shading render PNG is empty"));
  auto notPng = frames;
  notPng[0].shadingPng = "GIF89a not a png";
  CHECK_THROWS_AS(progressionHtml(notPng, "t", "n"), morphage::InvalidArgument);
  CHECK_THROWS_WITH(progressionHtml(notPng, "t", "n"), Contains("frame 0") && Contains("not a PNG") && Contains("16 bytes"));
  auto nanAge = frames;
  nanAge[1].age = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(progressionHtml(nanAge, "t", "n"), Contains("frame 1") && Contains("not finite"));
  CHECK_NOTHROW(progressionHtml(frames, "", ""));
}
