#include "app/cli/cli_util.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "core/error.h"
#include "core/exr_io.h"
#include "core/made_files.h"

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
  track_made_file(temporary);
  staged_.emplace_back(temporary, path);
  try {
    write(temporary);
  } catch (const InputError& e) {
    // The writers name the file they were given, and the temporaries of their own beside it
    // (whose names begin with it); the user gave `path`. (Anything else is a bug, as it was.)
    std::string why = e.what();
    if (why.rfind(temporary + ": ", 0) == 0) why = why.substr(temporary.size() + 2);
    throw InputError(path, "", replace_temporary_names(why, temporary, path));
  }
}

std::vector<std::string> OutputFiles::paths() const {
  std::vector<std::string> paths;
  for (const auto& staged : staged_) paths.push_back(staged.second);
  return paths;
}

void OutputFiles::commit() {
  namespace fs = std::filesystem;
  std::error_code error;
  for (const auto& [temporary, path] : staged_)
    if (const std::string why = output_refusal(path); !why.empty()) throw InputError(path, "", why);
  // A Ctrl-C now waits for the renames, or their undoing, to end: the handler would remove the
  // backups while they are the only copies of the files replaced.
  const MadeFilesCommit deferring_signals;
  // The files already there, kept under a second name (a hard link) until every rename has
  // succeeded; where one cannot be linked, the set is committed without its safety net.
  std::vector<std::string> kept(staged_.size());
  std::vector<bool> existed(staged_.size(), false);
  for (size_t i = 0; i < staged_.size(); ++i) {
    const std::string& path = staged_[i].second;
    existed[i] = fs::exists(fs::symlink_status(fs::path(path), error));
    if (!existed[i] || !fs::is_regular_file(fs::path(path), error)) continue;
    const std::string backup = temporary_path_for(path) + ".old";
    track_made_file(backup);
    if (::link(path.c_str(), backup.c_str()) == 0)
      kept[i] = backup;
    else
      untrack_made_file(backup);
  }
  size_t done = 0;
  try {
    for (; done < staged_.size(); ++done) commit_temporary(staged_[done].first, staged_[done].second);
  } catch (...) {
    // Undone: each file replaced goes back, each made anew goes; a file that was there and
    // could not be kept stays replaced (its new version is better than none).
    for (size_t i = 0; i < done; ++i) {
      const std::string& path = staged_[i].second;
      if (!kept[i].empty())
        std::rename(kept[i].c_str(), path.c_str());
      else if (!existed[i])
        std::remove(path.c_str());
    }
    for (size_t i = done; i < kept.size(); ++i)
      if (!kept[i].empty()) std::remove(kept[i].c_str());
    for (const std::string& backup : kept) untrack_made_file(backup);
    throw;
  }
  for (const std::string& backup : kept)
    if (!backup.empty()) {
      std::remove(backup.c_str());
      untrack_made_file(backup);
    }
  staged_.clear();
}

OutputFolder::OutputFolder(const std::string& flag, const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code error;
  // The folders to be made, the deepest first: each is removed again if left empty.
  for (fs::path p = fs::path(path).lexically_normal(); !p.empty() && !fs::exists(p, error); p = p.parent_path()) {
    made_.push_back(p.string());
    track_made_file(made_.back());
    if (p == p.parent_path()) break;
  }
  fs::create_directories(fs::path(path), error);
  if (error || !fs::is_directory(fs::path(path), error)) {
    for (const std::string& folder : made_) untrack_made_file(folder);
    made_.clear();
    throw InputError(flag, path, "cannot create the folder" + (error ? ": " + error.message() : std::string()));
  }
}

OutputFolder::~OutputFolder() {
  std::error_code error;
  for (const std::string& folder : made_)
    if (!std::filesystem::remove(std::filesystem::path(folder), error)) break;  // only an empty one goes
  for (const std::string& folder : made_) untrack_made_file(folder);
}

void check_output_names(const std::string& flag, const std::string& folder, const std::vector<std::string>& names) {
  namespace fs = std::filesystem;
  std::error_code error;
  for (const std::string& name : names) {
    const fs::path path = fs::path(folder) / name;
    if (const std::string why = output_refusal(path.string()); !why.empty()) throw InputError(flag, path.string(), why);
  }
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
  if (const std::string why = output_refusal(path); !why.empty()) throw InputError(flag, path, why);
  if (!fs::is_directory(folder, error)) {
    const bool exists = fs::exists(folder, error);
    throw InputError(flag, path, "its folder " + folder.string() + (exists ? " is not a folder" : " does not exist"));
  }
  // A file made there and removed tells whether one can be written, for every user: access()
  // answered for the permissions alone, and root learnt only after the render that /sys or a
  // read-only mount takes no file.
  const std::string probe = temporary_path_for(path) + ".probe";
  track_made_file(probe);
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    const int error_number = errno;
    untrack_made_file(probe);
    throw InputError(flag, path, "cannot write into its folder " + folder.string() + ": " + std::strerror(error_number));
  }
  ::close(fd);
  ::unlink(probe.c_str());
  untrack_made_file(probe);
}

}  // namespace fdof::cli
