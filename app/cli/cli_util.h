// Pieces every command shares: the progress bar and reading a reference image.
#pragma once
#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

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

// The files one command writes, all or none: each is written to a temporary beside its path, and
// commit() renames them all into place. A command that fails before commit() (a file that
// cannot be written, after others were) leaves none of them; commit() checks every path before
// it replaces any, and a rename that fails puts back the files it had replaced.
class OutputFiles {
 public:
  OutputFiles() = default;
  OutputFiles(const OutputFiles&) = delete;
  OutputFiles& operator=(const OutputFiles&) = delete;
  ~OutputFiles();  // discards the temporaries of a set not committed
  // Writes `path` by write(temporary); an error names `path`, not the temporary.
  void write(const std::string& path, const std::function<void(const std::string& temporary)>& write);
  void commit();
  // The paths written so far, in order (until commit).
  std::vector<std::string> paths() const;

 private:
  std::vector<std::pair<std::string, std::string>> staged_;  // temporary, path
};

// The folder a command writes into, made if it is not there (InputError(flag, ...) if it cannot
// be), and removed again, with the folders made for it, if the command leaves them empty (a
// failure before its files were committed).
class OutputFolder {
 public:
  OutputFolder(const std::string& flag, const std::string& path);
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  ~OutputFolder();

 private:
  std::vector<std::string> made_;  // the folders this made, the deepest first
};

// Throws InputError(flag, ...) where folder/name, for any of the names, is a folder, a device, a
// FIFO or a socket (output_refusal): the outputs of a command that writes into a folder,
// checked before its work.
void check_output_names(const std::string& flag, const std::string& folder, const std::vector<std::string>& names);

// `v` printed with `format` (one double), or `missing` where it is not finite (a figure with
// nothing to measure it on).
std::string format_figure(const char* format, double v, const char* missing);

// Throws InputError naming `flag` where `path`'s folder does not exist or cannot be written
// into, before any work that would be lost.
void check_output_folder(const std::string& flag, const std::string& path);

}  // namespace fdof::cli
