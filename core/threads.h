// The thread count a task arena is made with, for the user's --threads.
#pragma once
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <algorithm>

namespace fdof {

// An arena's concurrency for `threads` (0 = all cores): at most the cores there are. TBB warns of
// a request for more workers than it has and ignores it; no result depends on the count.
inline int arena_concurrency(int threads) {
  return threads > 0 ? std::min(threads, tbb::info::default_concurrency()) : int(tbb::task_arena::automatic);
}

}  // namespace fdof
