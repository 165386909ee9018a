// Process-wide memory settings for the programs (the command line, the viewer, the benchmark).
#pragma once

namespace fdof {

// Keeps freed memory in the process for the next allocation instead of returning it to the
// system. A render allocates and frees the same image-sized buffers pass after pass and frame
// after frame (the viewer re-renders on every focus drag); memory handed back to the system
// comes back as fresh pages, each zeroed on a page fault. On the 2-core VMs this project is
// measured on, a first touch costs about 9 us per 4 KiB page (25-50 times a typical desktop's):
// the kitchen's first image at 640x480 faulted ~10,000 pages (90 ms of its 230 ms) without this.
// See docs/adaptive.md ("First image"). Call once, at the start of main.
void keep_freed_memory_for_reuse();

}  // namespace fdof
