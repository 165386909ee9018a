// Process-wide memory settings for the programs (the command line, the viewer, the benchmark).
#pragma once

#include <string>

namespace fdof {

// Keeps freed memory in the process for the next allocation instead of returning it to the
// system. A render allocates and frees the same image-sized buffers pass after pass and frame
// after frame (the viewer re-renders on every focus drag); memory handed back to the system
// comes back as fresh pages, each zeroed on a page fault. On the 2-core VMs this project is
// measured on, a first touch costs about 9 us per 4 KiB page (25-50 times a typical desktop's):
// the kitchen's first image at 640x480 faulted ~10,000 pages (90 ms of its 230 ms) without this.
// See docs/adaptive.md ("First image"). Call once, at the start of main, before any thread starts:
// an arena a thread made before the call stays in use, for it and for threads started later.
void keep_freed_memory_for_reuse();

// Has the heap grow in transparent huge pages (2 MiB): one page fault where there were 512.
// glibc does this only when told by its `glibc.malloc.hugetlb` tunable, which it reads from the
// environment at start-up alone; so this sets it and starts the program again in place (execv of
// /proc/self/exe with the same arguments), once; the second start puts the environment back as
// the user had it. It returns, and the program goes on as it was, where there is nothing to gain
// or it cannot be done: no huge pages for the heap (heap_huge_pages_available), the tunable set
// already (a user's GLIBC_TUNABLES=glibc.malloc.hugetlb=0 keeps 4 KiB pages), a sanitizer's or
// valgrind's allocator, the program started through the dynamic loader, or the exec refused. Call
// first thing in main, before any thread starts. See docs/adaptive.md ("First image").
void use_transparent_huge_pages(char** argv);

// The GLIBC_TUNABLES the restart sets: the user's (null or empty: none), then the hugetlb one
// (tunables are separated by ':').
std::string glibc_tunables_with_huge_pages(const char* user_tunables);

// Whether glibc's heap can get huge pages here: the kernel's mode is madvise (glibc advises its
// heap in that mode only) and they are not turned off for this process (PR_SET_THP_DISABLE).
bool heap_huge_pages_available();

// Bytes of the heap in transparent huge pages now (AnonHugePages of the [heap] mappings in
// /proc/self/smaps); 0 where the kernel does not say.
long long heap_huge_page_bytes();

}  // namespace fdof
