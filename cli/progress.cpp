#include "cli/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace unihm::cli {

ProgressBar::ProgressBar(bool wanted)
    : enabled_(wanted && isatty(STDERR_FILENO)), start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() {
  if (enabled_) std::fprintf(stderr, "\r\033[K");
}

void ProgressBar::update(int done, int total, const std::string& what) {
  if (!enabled_ || total <= 0) return;
  constexpr int kWidth = 30;
  const int filled = done * kWidth / total;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "\r\033[K[%.*s%*s] %3d%% %5.1fs  %s", filled, "##############################",
               kWidth - filled, "", done * 100 / total, elapsed, what.c_str());
  std::fflush(stderr);
}

}  // namespace unihm::cli
