// The build's instruction set (FDOF_ARCH_FLAGS in CMakeLists.txt, x86-64-v2 by default) checked
// before anything else runs: on an older processor the first SSE4 instruction would stop the
// program with "Illegal instruction" and no word of why. This file alone is compiled for the
// baseline x86-64, and its constructor runs before every other static initialiser (priority 101,
// the first one open to programs). It is linked into each executable as an object, not from the
// core library, where nothing would pull it in.
#include <cstdio>
#include <unistd.h>

namespace {

__attribute__((constructor(101))) void check_processor() {
#if defined(__x86_64__) && defined(FDOF_NEEDS_X86_64_V2)
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("x86-64-v2")) {
    std::fputs("fdof: this build needs an x86-64-v2 processor (SSE4.2 and POPCNT, as every x86-64 processor "
               "since 2009 has); configure a build for any x86-64 with -DFDOF_ARCH_FLAGS= (empty), e.g. "
               "make BUILD=build-any CMAKE_FLAGS=-DFDOF_ARCH_FLAGS=\n",
               stderr);
    _exit(1);
  }
#endif
}

}  // namespace
