#include "core/memory.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

namespace fdof {
namespace {

long minor_page_faults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// A buffer of `bytes`, every page written (as an image's constructor does).
long faults_to_fill(size_t bytes) {
  const long before = minor_page_faults();
  std::vector<unsigned char> buffer(bytes, 1);
  const long after = minor_page_faults();
  EXPECT_EQ(buffer[bytes / 2], 1);
  return after - before;
}

TEST(Memory, AFreedImageSizedBufferIsReusedWithoutPageFaults) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the sanitizers' allocators hold freed blocks back on purpose (quarantine)";
#endif
  keep_freed_memory_for_reuse();
  // 1280x720 pixels of 13 float channels (the fourier render packs 10): more than the 32 MiB up
  // to which glibc can be told to keep blocks off mappings of their own.
  constexpr size_t kBytes = 48u << 20;
  constexpr long kPages = long(kBytes / 4096);
  // The first fill faults its pages in (or reuses what the process already freed).
  faults_to_fill(kBytes);
  // Freed and asked for again, as a render does pass after pass: the same pages, no faults.
  // Without the setting glibc maps a block this size afresh each time (every page faults).
  const long again = faults_to_fill(kBytes);
  EXPECT_LT(again, kPages / 20) << "of " << kPages << " pages";
}

// As the viewer's render thread and TBB's workers allocate: on a thread other than main, with
// another block alive. Without one arena for all threads, glibc serves such a thread from 64 MiB
// heaps of its own, maps a larger block apart, and unmaps a heap once it is empty.
// The setting holds for threads started after it, as the programs call it first thing in main:
// an arena a thread made before it stays, and a later thread may be given it. So the check runs
// in a fresh process of its own (a death test's, re-executed), where no other test has started
// threads; run after the suite's TBB tests in one process, it read a fault for every page
// (a review measured 20,481 faults of 20,480 pages at 80 MiB).
void fill_on_a_worker_and_exit() {
  keep_freed_memory_for_reuse();
  bool reused = true;
  for (const size_t bytes : {size_t(40u << 20), size_t(80u << 20)}) {
    const long pages = long(bytes / 4096);
    long again = -1;
    std::thread worker([&] {
      const std::vector<unsigned char> alive(bytes, 2);
      faults_to_fill(bytes);
      again = faults_to_fill(bytes);
      if (alive[bytes / 3] != 2) again = -1;
    });
    worker.join();
    std::fprintf(stderr, "%zu MiB: %ld faults of %ld pages\n", bytes >> 20, again, pages);
    reused = reused && again >= 0 && again < pages / 20;
  }
  std::exit(reused ? 0 : 1);
}

TEST(Memory, AThreadsFreedBufferIsReusedWithoutPageFaults) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the sanitizers' allocators hold freed blocks back on purpose (quarantine)";
#endif
  GTEST_FLAG_SET(death_test_style, "threadsafe");  // the child is this program run afresh, not a fork
  EXPECT_EXIT(fill_on_a_worker_and_exit(), ::testing::ExitedWithCode(0), "80 MiB: [0-9]+ faults");
}

TEST(Memory, TheRestartAddsTheHugePagesTunableToTheUsers) {
  EXPECT_EQ(glibc_tunables_with_huge_pages(nullptr), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(glibc_tunables_with_huge_pages(""), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(glibc_tunables_with_huge_pages("glibc.malloc.tcache_count=0"),
            "glibc.malloc.tcache_count=0:glibc.malloc.hugetlb=1");
}

// The second start puts the environment back as the user had it (the first start recorded it in
// the marker), for the processes the program starts; it does not start a third time.
TEST(Memory, TheSecondStartRestoresTheUsersTunables) {
  const char* runner = std::getenv("GLIBC_TUNABLES");
  const std::string runner_tunables = runner ? runner : "";
  char name[] = "fdof";
  char* argv[] = {name, nullptr};
  setenv("GLIBC_TUNABLES", "glibc.malloc.tcache_count=0:glibc.malloc.hugetlb=1", 1);
  setenv("FDOF_HUGE_PAGES_STARTED", "set:glibc.malloc.tcache_count=0", 1);
  use_transparent_huge_pages(argv);  // returns: an exec would end the test here
  ASSERT_NE(std::getenv("GLIBC_TUNABLES"), nullptr);
  EXPECT_STREQ(std::getenv("GLIBC_TUNABLES"), "glibc.malloc.tcache_count=0");
  EXPECT_EQ(std::getenv("FDOF_HUGE_PAGES_STARTED"), nullptr);
  setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1);
  setenv("FDOF_HUGE_PAGES_STARTED", "unset", 1);
  use_transparent_huge_pages(argv);
  EXPECT_EQ(std::getenv("GLIBC_TUNABLES"), nullptr);
  EXPECT_EQ(std::getenv("FDOF_HUGE_PAGES_STARTED"), nullptr);
  if (runner) setenv("GLIBC_TUNABLES", runner_tunables.c_str(), 1);
}

}  // namespace
}  // namespace fdof
