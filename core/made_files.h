#pragma once
// The files and folders a command has made but not yet put in place or removed: the hidden
// temporaries its outputs are written to, the backups of the files they replace, the folders
// made for them. A command stopped by SIGINT, SIGTERM or SIGHUP removes them on its way out, as
// one that fails does, so that a Ctrl-C leaves nothing half-written behind. A folder goes only
// if it is empty once the files tracked are gone.

#include <cstddef>
#include <string>

namespace fdof {

// Installs the handlers (once, first thing in main): each removes what is tracked, then lets the
// signal end the process as it would have (the shell sees 130 for a Ctrl-C).
void remove_made_files_on_signals();
// Before the path is made. Paths longer than PATH_MAX, or more than kMaxMadeFiles at once, go
// untracked (and are left behind by a signal, as before).
void track_made_file(const std::string& path);
// Once the path is renamed into place, removed or kept. A path not tracked is ignored.
void untrack_made_file(const std::string& path);
// What a handler would remove now (for tests).
size_t made_files_tracked();

// While one lives, a signal waits: a set of files being renamed into place (whose replaced
// files live on only as their backups until the renames are done or undone) is not cut short.
// The last one to go acts on a signal that came meanwhile.
class MadeFilesCommit {
 public:
  MadeFilesCommit();
  ~MadeFilesCommit();
  MadeFilesCommit(const MadeFilesCommit&) = delete;
  MadeFilesCommit& operator=(const MadeFilesCommit&) = delete;
};

constexpr int kMaxMadeFiles = 256;

}  // namespace fdof
