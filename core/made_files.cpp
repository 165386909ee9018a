#include "core/made_files.h"

#include <cerrno>
#include <climits>
#include <csignal>
#include <cstring>

#include <atomic>
#include <mutex>

#include <unistd.h>

namespace fdof {
namespace {

// A signal handler may run on any thread at any moment, so it reads only these: fixed buffers,
// each published by its state (free, or holding a path) with release and read with acquire. A
// slot is written only while free, under the mutex, which the handler never takes.
struct Slot {
  std::atomic<bool> held{false};
  char path[PATH_MAX];
};
Slot g_slots[kMaxMadeFiles];
std::mutex g_mutex;

void remove_tracked_and_reraise(int signal_number) {
  // A folder empties as the files in it go: pass again while a pass removes something (a folder
  // nested d deep goes by pass d + 1). unlink and rmdir are async-signal-safe; errno is restored.
  const int saved_errno = errno;
  bool removed = true;
  for (int pass = 0; removed && pass <= kMaxMadeFiles; ++pass) {
    removed = false;
    for (Slot& slot : g_slots) {
      if (!slot.held.load(std::memory_order_acquire)) continue;
      if (::unlink(slot.path) == 0 || ::rmdir(slot.path) == 0) {
        slot.held.store(false, std::memory_order_release);
        removed = true;
      }
    }
  }
  errno = saved_errno;
  // SA_RESETHAND put the default action back; the signal, blocked while this runs, ends the
  // process once the handler returns.
  ::raise(signal_number);
}

}  // namespace

void remove_made_files_on_signals() {
  struct sigaction action = {};
  action.sa_handler = remove_tracked_and_reraise;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  for (const int signal_number : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction previous = {};
    // A signal the process was started ignoring (nohup's SIGHUP) stays ignored.
    if (::sigaction(signal_number, nullptr, &previous) == 0 && previous.sa_handler == SIG_IGN) continue;
    ::sigaction(signal_number, &action, nullptr);
  }
}

void track_made_file(const std::string& path) {
  if (path.empty() || path.size() >= PATH_MAX) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  for (Slot& slot : g_slots) {
    if (slot.held.load(std::memory_order_relaxed)) continue;
    std::memcpy(slot.path, path.c_str(), path.size() + 1);
    slot.held.store(true, std::memory_order_release);
    return;
  }
}

void untrack_made_file(const std::string& path) {
  if (path.empty() || path.size() >= PATH_MAX) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  for (Slot& slot : g_slots)
    if (slot.held.load(std::memory_order_relaxed) && std::strcmp(slot.path, path.c_str()) == 0) {
      slot.held.store(false, std::memory_order_release);
      return;
    }
}

size_t made_files_tracked() {
  std::lock_guard<std::mutex> lock(g_mutex);
  size_t n = 0;
  for (const Slot& slot : g_slots) n += slot.held.load(std::memory_order_relaxed) ? 1 : 0;
  return n;
}

}  // namespace fdof
