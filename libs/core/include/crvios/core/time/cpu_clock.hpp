// CPU-time clocks for measuring the cost of work independently of how busy
// the machine is: wall time would also count the time a thread spends
// preempted. Nanoseconds, int64 like every time in crvios; only differences
// between two readings of the same clock mean anything.
#pragma once

#include <cstdint>

namespace crvios::core {

/// CPU time consumed so far by the calling thread (CLOCK_THREAD_CPUTIME_ID).
int64_t thread_cpu_ns();

/// CPU time consumed so far by all threads of the process
/// (CLOCK_PROCESS_CPUTIME_ID).
int64_t process_cpu_ns();

}  // namespace crvios::core
