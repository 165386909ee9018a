#include "core/memory.h"

#include <malloc.h>
#include <unistd.h>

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

// "always [madvise] never": the mode in brackets. madvise (Debian's default) and always both
// give huge pages to the memory glibc advises.
bool kernel_gives_huge_pages() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  if (!std::getline(in, modes)) return false;
  return modes.find("[never]") == std::string::npos && modes.find('[') != std::string::npos;
}

}  // namespace

void use_transparent_huge_pages(char** argv) {
  // Set on the way into the second start; it stops a third where glibc drops the tunable (as it
  // does for a set-user-ID program).
  constexpr const char* kStarted = "FDOF_HUGE_PAGES_STARTED";
  if (argv == nullptr || argv[0] == nullptr || std::getenv(kStarted) != nullptr) return;
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables != nullptr && std::strstr(tunables, "glibc.malloc.hugetlb") != nullptr) return;
  if (!kernel_gives_huge_pages()) return;
  const std::string previous = tunables != nullptr ? tunables : "";
  const std::string value = previous.empty() ? "glibc.malloc.hugetlb=1" : previous + ":glibc.malloc.hugetlb=1";
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0 || setenv(kStarted, "1", 1) != 0) return;
  execv("/proc/self/exe", argv);
  // Refused: go on with ordinary pages and the environment as it was.
  if (tunables != nullptr)
    setenv("GLIBC_TUNABLES", previous.c_str(), 1);
  else
    unsetenv("GLIBC_TUNABLES");
  unsetenv(kStarted);
}

long long huge_page_bytes() {
  std::ifstream in("/proc/self/smaps_rollup");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("AnonHugePages:", 0) == 0) return std::atoll(line.c_str() + 14) * 1024;
  return 0;
}

}  // namespace fdof
