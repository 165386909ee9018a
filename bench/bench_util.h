// What every benchmark measures with: wall time, the process's CPU time and the machine's load
// (the cores are shared, so a figure comes with the load it was taken at).
#pragma once
#include <chrono>
#include <cstdio>
#include <ctime>

namespace fdof::bench {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU seconds of the whole process (all threads): unlike wall time, this barely moves with what
// else runs on the machine.
inline double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// One-minute load average, -1 if unknown.
inline double load_average() {
  double load = -1.0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1.0;
    std::fclose(f);
  }
  return load;
}

}  // namespace fdof::bench
