// CPU time of the calling thread, for per-stage timings that stay meaningful
// on a loaded machine (wall time there mostly measures the other processes).
#pragma once

#include <ctime>

namespace skelcap {

// Seconds of CPU time consumed by the calling thread so far.
inline double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace skelcap
