// The CPU clocks: the thread clock counts the calling thread only, the
// process clock every thread. Asserted through CPU time that a worker
// measures itself, never through wall time.
#include <doctest/doctest.h>

#include <crvios/core/time/cpu_clock.hpp>

#include <cstdint>
#include <thread>

using crvios::core::process_cpu_ns;
using crvios::core::thread_cpu_ns;

namespace {

/// Spins until the calling thread has used at least `ns` of CPU; returns
/// what it used by its own clock.
int64_t burn_cpu(int64_t ns) {
  const int64_t start = thread_cpu_ns();
  volatile double sink = 0;
  while (thread_cpu_ns() - start < ns)
    for (int k = 0; k < 1000; ++k) sink = sink + 1.0;
  return thread_cpu_ns() - start;
}

}  // namespace

TEST_CASE("cpu clocks: non-decreasing, and the process clock includes the calling thread") {
  const int64_t t0 = thread_cpu_ns(), p0 = process_cpu_ns();
  const int64_t used = burn_cpu(5'000'000);
  const int64_t t1 = thread_cpu_ns(), p1 = process_cpu_ns();
  CHECK(t0 >= 0);
  CHECK(t1 - t0 >= used);
  CHECK(p1 - p0 >= used);
}

TEST_CASE("cpu clocks: another thread's work counts for the process, not for this thread") {
  const int64_t t0 = thread_cpu_ns(), p0 = process_cpu_ns();
  int64_t worker_used = 0;
  std::thread worker([&] { worker_used = burn_cpu(50'000'000); });
  worker.join();
  const int64_t this_thread = thread_cpu_ns() - t0, process = process_cpu_ns() - p0;
  REQUIRE(worker_used >= 50'000'000);
  CHECK(process >= worker_used);
  // Waiting in join() costs this thread far less CPU than the worker used.
  CHECK(this_thread < worker_used / 2);
}
