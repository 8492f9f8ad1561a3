#pragma once
// A one-line progress bar on stderr, shown only when stderr is a terminal (never in logs or CI).
#include <chrono>
#include <string>

namespace unihm::cli {

class ProgressBar {
 public:
  explicit ProgressBar(bool wanted);
  ~ProgressBar();
  void update(int done, int total, const std::string& what);

 private:
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace unihm::cli
