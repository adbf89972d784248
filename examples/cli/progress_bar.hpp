// A progress bar on stderr for long subcommands: pass bar.callback() wherever the library takes
// a morphage::ProgressCallback. Redraws at most ~10 times a second; on a non-terminal (a log
// file, a job runner) it prints one start line and one end line with the time instead.
#pragma once

#include <morphage/core/progress.hpp>

#include <chrono>
#include <cstdio>
#include <string>
#include <unistd.h>

namespace morphage_cli {

class ProgressBar {
public:
  explicit ProgressBar(std::string label, bool enabled = true)
      : label_(std::move(label)), enabled_(enabled), tty_(::isatty(2) != 0) {}
  ~ProgressBar() { finish(); }

  morphage::ProgressCallback callback() {
    return [this](const morphage::Progress& p) {
      draw(p);
      return true;
    };
  }

  void draw(const morphage::Progress& p) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const bool last = p.total && p.done >= p.total;
    const int decile = p.total ? int(10.0 * p.fraction()) : -1;
    if (tty_) {
      if (!last && p.stage == stage_ && now - lastDraw_ < std::chrono::milliseconds(100)) return;
      const int width = 30, filled = int(width * p.fraction());
      std::string bar(std::size_t(filled), '#');
      bar.append(std::size_t(width - filled), '-');
      if (p.total)
        std::fprintf(stderr, "\r%s [%s] %3d%% %s (%zu/%zu)\x1b[K", label_.c_str(), bar.c_str(),
                     int(100 * p.fraction()), p.stage.c_str(), p.done, p.total);
      else
        std::fprintf(stderr, "\r%s %s (%zu)\x1b[K", label_.c_str(), p.stage.c_str(), p.done);
      drawn_ = true;
    } else if (!started_) {
      std::fprintf(stderr, "%s: started\n", label_.c_str());
      started_ = true;
      start_ = now;
    }
    std::fflush(stderr);
    stage_ = p.stage;
    lastDecile_ = decile;
    lastDraw_ = now;
  }

  void finish() {
    if (drawn_ && tty_) std::fprintf(stderr, "\n");
    if (started_ && !tty_)
      std::fprintf(stderr, "%s: finished in %.2f s\n", label_.c_str(),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
    drawn_ = started_ = false;
  }

private:
  std::string label_, stage_;
  bool enabled_, tty_, drawn_ = false, started_ = false;
  std::chrono::steady_clock::time_point start_{};
  int lastDecile_ = -2;
  std::chrono::steady_clock::time_point lastDraw_{};
};

}  // namespace morphage_cli
