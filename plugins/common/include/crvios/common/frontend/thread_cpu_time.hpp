// CPU time of the calling thread: the cost of a stage independent of how
// busy the machine is (wall time would count time spent preempted).
#pragma once

#include <cstdint>
#include <ctime>

namespace crvios::common {

inline int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace crvios::common
