// Pieces every command shares: the progress bar and reading a reference image.
#pragma once
#include <chrono>
#include <mutex>
#include <string>

#include "core/image.h"

namespace fdof::cli {

// A progress bar on stderr, shown only on a terminal and once the work has run for a second.
class ProgressBar {
 public:
  explicit ProgressBar(bool quiet, std::string label = "");
  ~ProgressBar() { finish(); }
  void update(float fraction);  // thread-safe
  void finish();

 private:
  bool quiet_;
  std::string label_;
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
  int last_percent_ = -1;
  bool shown_ = false;
};

}  // namespace fdof::cli
