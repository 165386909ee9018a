#include "core/memory.h"

#include <malloc.h>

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

}  // namespace fdof
