#include "core/memory.h"

#include <malloc.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace fdof {

void keep_freed_memory_for_reuse() {
  // Every block from the main heap, none from a mapping of its own (which free would unmap: glibc
  // maps blocks from 128 KiB, and at most 32 MiB may be kept off mappings by the threshold)...
  mallopt(M_MMAP_MAX, 0);
  // ... and the heap never trimmed: what a render frees, the next pass or frame reuses. This is
  // the usual setting of real-time programs that must not fault on allocation.
  mallopt(M_TRIM_THRESHOLD, -1);
  // One arena for every thread. A thread's own arena is made of 64 MiB heaps: a block larger
  // than that is mapped whatever the settings above, and a heap left empty is unmapped. The
  // viewer renders on a worker thread, and TBB's workers allocate too.
  mallopt(M_ARENA_MAX, 1);
}

namespace {

// The path of the file the running code was mapped from (the executable this is linked into),
// read off /proc/self/maps; empty if not found.
std::string file_of_this_code() {
  const auto here = reinterpret_cast<uintptr_t>(&use_transparent_huge_pages);
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    // start-end perms offset dev inode path
    unsigned long long start = 0, end = 0;
    if (std::sscanf(line.c_str(), "%llx-%llx", &start, &end) != 2 || here < start || here >= end) continue;
    const size_t slash = line.find('/');
    return slash == std::string::npos ? std::string() : line.substr(slash);
  }
  return {};
}

// Whether /proc/self/exe is this program: not so when it was started through the dynamic loader
// (`ld.so fdof ...`: the exe is ld.so, which would take the first argument for the program) or
// another loader of its own.
bool running_executable_is_this_program() {
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n <= 0) return false;
  exe[n] = '\0';
  const std::string code = file_of_this_code();
  return !code.empty() && code == exe;
}

}  // namespace

bool heap_huge_pages_available() {
  // "always [madvise] never": glibc 2.36 advises its heap only in madvise mode (under always the
  // kernel gives huge pages unasked; under never, none).
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  if (!std::getline(in, modes) || modes.find("[madvise]") == std::string::npos) return false;
  // Turned off for this process and its children (some container runtimes do).
  return prctl(PR_GET_THP_DISABLE, 0, 0, 0, 0) == 0;
}

std::string glibc_tunables_with_huge_pages(const char* user_tunables) {
  const std::string user = user_tunables != nullptr ? user_tunables : "";
  return user.empty() ? "glibc.malloc.hugetlb=1" : user + ":glibc.malloc.hugetlb=1";
}

void use_transparent_huge_pages(char** argv) {
  // Set on the way into the second start (to the user's own tunables, to be put back): it stops a
  // third start where glibc drops the tunable (as it does for a set-user-ID program).
  constexpr const char* kStarted = "FDOF_HUGE_PAGES_STARTED";
  if (const char* started = std::getenv(kStarted)) {
    // The second start. glibc has read its tunables: the environment is the user's again, for the
    // processes this one starts (they make their own choice).
    const std::string user = started;
    if (user.rfind("set:", 0) == 0)
      setenv("GLIBC_TUNABLES", user.c_str() + 4, 1);
    else
      unsetenv("GLIBC_TUNABLES");
    unsetenv(kStarted);
    return;
  }
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  return;  // the sanitizers' allocators are not glibc's: nothing to gain
#endif
  if (argv == nullptr || argv[0] == nullptr) return;
  // Under valgrind /proc/self/exe is valgrind's tool, which cannot be started alone.
  const char* preload = std::getenv("LD_PRELOAD");
  if (preload != nullptr && std::strstr(preload, "vgpreload") != nullptr) return;
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables != nullptr && std::strstr(tunables, "glibc.malloc.hugetlb") != nullptr) return;
  if (!heap_huge_pages_available() || !running_executable_is_this_program()) return;
  const std::string previous = tunables != nullptr ? tunables : "";
  const std::string value = glibc_tunables_with_huge_pages(tunables);
  const std::string marker = tunables != nullptr ? "set:" + previous : "unset";
  if (setenv(kStarted, marker.c_str(), 1) != 0) return;
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) == 0) execv("/proc/self/exe", argv);
  // Refused: go on with ordinary pages and the environment as it was.
  if (tunables != nullptr)
    setenv("GLIBC_TUNABLES", previous.c_str(), 1);
  else
    unsetenv("GLIBC_TUNABLES");
  unsetenv(kStarted);
}

long long heap_huge_page_bytes() {
  // /proc/self/smaps: a header line per mapping ("start-end perms ... [heap]"), then its fields.
  std::ifstream in("/proc/self/smaps");
  std::string line;
  bool in_heap = false;
  long long bytes = 0;
  while (std::getline(in, line)) {
    unsigned long long start = 0, end = 0;
    char dash = 0;
    if (std::sscanf(line.c_str(), "%llx%c%llx", &start, &dash, &end) == 3 && dash == '-') {
      in_heap = line.size() >= 6 && line.compare(line.size() - 6, 6, "[heap]") == 0;
    } else if (in_heap && line.rfind("AnonHugePages:", 0) == 0) {
      bytes += std::atoll(line.c_str() + 14) * 1024;
    }
  }
  return bytes;
}

}  // namespace fdof
