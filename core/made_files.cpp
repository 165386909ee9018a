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
// each published by its state with release and read with acquire. A slot is written only while
// free, under the mutex, which the handler never takes; the handler claims a held slot (a
// compare-and-swap) before it reads the path, so that an untrack and a new track on another
// thread cannot rewrite it under the handler.
enum SlotState : int { kFree = 0, kHeld = 1, kClaimed = 2 };
struct Slot {
  std::atomic<int> state{kFree};
  char path[PATH_MAX];
};
Slot g_slots[kMaxMadeFiles];
std::mutex g_mutex;
// While a set of files is being renamed into place: a signal is recorded, not acted on, until
// the renames (or their undoing) are over (MadeFilesCommit).
std::atomic<int> g_deferring{0};
volatile std::sig_atomic_t g_deferred_signal = 0;

void remove_tracked() {
  // A folder empties as the files in it go: pass again while a pass removes something (a folder
  // nested d deep goes by pass d + 1). unlink and rmdir are async-signal-safe.
  bool removed = true;
  for (int pass = 0; removed && pass <= kMaxMadeFiles; ++pass) {
    removed = false;
    for (Slot& slot : g_slots) {
      int held = kHeld;
      if (slot.state.load(std::memory_order_acquire) == kClaimed ||
          slot.state.compare_exchange_strong(held, kClaimed, std::memory_order_acq_rel)) {
        if (::unlink(slot.path) == 0 || ::rmdir(slot.path) == 0) {
          slot.state.store(kFree, std::memory_order_release);
          removed = true;
        }
      }
    }
  }
}

void remove_tracked_and_reraise(int signal_number) {
  const int saved_errno = errno;
  if (g_deferring.load() > 0) {
    g_deferred_signal = signal_number;  // acted on when the commit ends
    errno = saved_errno;
    return;
  }
  remove_tracked();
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
    if (slot.state.load(std::memory_order_acquire) != kFree) continue;
    std::memcpy(slot.path, path.c_str(), path.size() + 1);
    slot.state.store(kHeld, std::memory_order_release);
    return;
  }
}

void untrack_made_file(const std::string& path) {
  if (path.empty() || path.size() >= PATH_MAX) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  for (Slot& slot : g_slots) {
    int held = kHeld;
    if (slot.state.load(std::memory_order_acquire) == kHeld && std::strcmp(slot.path, path.c_str()) == 0 &&
        slot.state.compare_exchange_strong(held, kFree, std::memory_order_acq_rel))
      return;
  }
}

size_t made_files_tracked() {
  std::lock_guard<std::mutex> lock(g_mutex);
  size_t n = 0;
  for (const Slot& slot : g_slots) n += slot.state.load(std::memory_order_acquire) == kHeld ? 1 : 0;
  return n;
}

MadeFilesCommit::MadeFilesCommit() { g_deferring.fetch_add(1); }

MadeFilesCommit::~MadeFilesCommit() {
  if (g_deferring.fetch_sub(1) != 1) return;
  if (const int signal_number = g_deferred_signal; signal_number != 0) {
    // The handler ran and returned (SA_RESETHAND left the default action): do what it would have.
    remove_tracked();
    ::raise(signal_number);
  }
}

}  // namespace fdof
