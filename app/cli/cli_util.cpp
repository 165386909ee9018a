#include "app/cli/cli_util.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "core/error.h"
#include "core/exr_io.h"

namespace fdof::cli {

ProgressBar::ProgressBar(bool quiet, std::string label)
    : quiet_(quiet || !isatty(fileno(stderr))), label_(std::move(label)), start_(std::chrono::steady_clock::now()) {}

void ProgressBar::update(float fraction) {
  if (quiet_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (elapsed < 1.0) return;
  const int percent = std::clamp(int(fraction * 100.0f), 0, 100);
  if (percent == last_percent_) return;
  last_percent_ = percent;
  const int width = 30, filled = percent * width / 100;
  std::fprintf(stderr, "\r%s%s[%.*s%*s] %3d%% %6.1fs", label_.c_str(), label_.empty() ? "" : " ", filled,
               "==============================", width - filled, "", percent, elapsed);
  std::fflush(stderr);
  shown_ = true;
}

void ProgressBar::finish() {
  if (shown_) std::fprintf(stderr, "\n");
  shown_ = false;
}


}  // namespace fdof::cli
