// Writes a progression page (examples/cli/progression_page.hpp) with three frames, ages 25, 47.5
// and 70, to argv[1], for check_progression_page.js. Every one of the six PNGs has its own size
// (textured render 24+4i x 16+2i RGB, shading 20+4i x 18+2i grey for frame i), so the checker can
// tell from the decoded image's natural size which frame the browser shows.
#include <morphage/image/image.hpp>
#include <morphage/io/png_encoder.hpp>

#include "../../examples/cli/progression_page.hpp"

#include <cstdint>
#include <exception>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: progression_page_fixture OUT.html\n";
    return 2;
  }
  try {
    const double ages[3] = {25.0, 47.5, 70.0};
    std::vector<morphage_cli::ProgressionFrame> frames;
    for (std::size_t i = 0; i < 3; ++i) {
      morphage::Image<std::uint8_t> render(24 + 4 * i, 16 + 2 * i, 3);
      for (std::size_t y = 0; y < render.height(); ++y)
        for (std::size_t x = 0; x < render.width(); ++x) {
          render(x, y, 0) = std::uint8_t(i == 0 ? 200 : 10 * x);
          render(x, y, 1) = std::uint8_t(i == 1 ? 200 : 10 * y);
          render(x, y, 2) = std::uint8_t(i == 2 ? 200 : 5 * (x + y));
        }
      morphage::Image<std::uint8_t> shading(20 + 4 * i, 18 + 2 * i, 1);
      for (std::size_t y = 0; y < shading.height(); ++y)
        for (std::size_t x = 0; x < shading.width(); ++x) shading(x, y) = std::uint8_t(40 + 60 * i + 3 * x + y);
      frames.push_back({ages[i], morphage::encodePNG(render.view()), morphage::encodePNG(shading.view())});
    }
    const std::string html =
        morphage_cli::progressionHtml(frames, "Progression <fixture> & \"test\"", "synthetic model, 3 ages");
    std::ofstream out(argv[1], std::ios::binary | std::ios::trunc);
    out << html;
    out.close();
    if (!out) {
      std::cerr << "progression_page_fixture: cannot write " << argv[1] << "\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "progression_page_fixture: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
