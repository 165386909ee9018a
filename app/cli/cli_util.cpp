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

Image read_reference_rgb(const std::string& flag, const std::string& path, int width, int height) {
  ExrFile ref;
  try {
    ref = read_exr(path);
  } catch (const InputError& e) {
    throw InputError(flag, "", e.what());
  }
  const ExrChannel* r = ref.find("R");
  const ExrChannel* g = ref.find("G");
  const ExrChannel* b = ref.find("B");
  if (!r || !g || !b) throw InputError(flag, path, "has no R, G, B channels");
  if (ref.width != width || ref.height != height)
    throw InputError(flag, path,
                     "is " + std::to_string(ref.width) + "x" + std::to_string(ref.height) + ", the image is " +
                         std::to_string(width) + "x" + std::to_string(height) + " (set --width/--height to match)");
  Image img(width, height, 3);
  for (size_t p = 0; p < img.pixel_count(); ++p) {
    img.pixels[p * 3 + 0] = r->values[p];
    img.pixels[p * 3 + 1] = g->values[p];
    img.pixels[p * 3 + 2] = b->values[p];
  }
  return img;
}

}  // namespace fdof::cli
