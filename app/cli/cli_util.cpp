#include "app/cli/cli_util.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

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


OutputFiles::~OutputFiles() {
  for (const auto& [temporary, path] : staged_) discard_temporary(temporary);
}

void OutputFiles::write(const std::string& path, const std::function<void(const std::string& temporary)>& write) {
  const std::string temporary = temporary_path_for(path);
  staged_.emplace_back(temporary, path);
  try {
    write(temporary);
  } catch (const InputError& e) {
    // The writers name the file they were given; the user gave `path`.
    std::string why = e.what();
    if (why.rfind(temporary, 0) == 0) why = why.substr(temporary.size() + (why.compare(temporary.size(), 2, ": ") == 0 ? 2 : 0));
    throw InputError(path, "", why);
  }
}

void OutputFiles::commit() {
  for (const auto& [temporary, path] : staged_) commit_temporary(temporary, path);
  staged_.clear();
}

std::string format_figure(const char* format, double v, const char* missing) {
  if (!std::isfinite(v)) return missing;
  char text[64];
  std::snprintf(text, sizeof text, format, v);
  return text;
}

void check_output_folder(const std::string& flag, const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path folder = fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
  std::error_code error;
  if (fs::is_directory(fs::path(path), error)) throw InputError(flag, path, "is a folder, not a file");
  if (!fs::is_directory(folder, error)) throw InputError(flag, path, "its folder " + folder.string() + " does not exist");
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    const int error_number = errno;
    throw InputError(flag, path, "cannot write into its folder " + folder.string() + ": " + std::strerror(error_number));
  }
}

}  // namespace fdof::cli
