#include <doctest/doctest.h>
#include <sched.h>

#include <vector>

#include "crvios/host/resources/monitor.hpp"

using namespace crvios::resources;

namespace {

constexpr int64_t kT0 = 1403715273262142976LL;  // an EuRoC-like epoch time
constexpr int64_t kFrameNs = 50000000;          // 20 Hz

struct Sampled {
  int frame;
  crvios_resource_sample sample;
};

std::vector<Sampled> run(ResourceMonitor& m, int frames, int64_t cpu_ns_per_frame) {
  std::vector<Sampled> out;
  for (int k = 0; k < frames; ++k)
    if (auto s = m.poll(kT0 + k * kFrameNs, cpu_ns_per_frame)) out.push_back({k, *s});
  return out;
}

}  // namespace

TEST_CASE("scripted monitor: samples every period of sequence time, chi from the table") {
  ResourceSettings s;
  s.mode = Mode::Scripted;
  s.scripted.points = {{0.0, 30.0}, {2.0, 95.0}, {3.5, 40.0}};
  auto m = ResourceMonitor::create(s);
  const auto samples = run(*m, 100, 0);  // 5 s
  REQUIRE(samples.size() == 5);
  const double expected[] = {30, 30, 95, 95, 40};
  for (size_t i = 0; i < samples.size(); ++i) {
    CHECK(samples[i].frame == static_cast<int>(20 * i));
    CHECK(samples[i].sample.t_ns == kT0 + static_cast<int64_t>(i) * 1000000000LL);
    CHECK(samples[i].sample.core_usage_percent == expected[i]);
    CHECK(samples[i].sample.core_index == UINT32_MAX);
  }
}

TEST_CASE("scripted monitor: a gap in the data gives one sample, not a burst") {
  ResourceSettings s;
  s.mode = Mode::Scripted;
  s.scripted.points = {{0.0, 10.0}};
  s.sample_period_s = 0.5;
  auto m = ResourceMonitor::create(s);
  CHECK(m->poll(kT0, 0));
  CHECK_FALSE(m->poll(kT0 + 400000000, 0));
  CHECK(m->poll(kT0 + 3200000000LL, 0));  // 3.2 s: due, next at 3.5
  CHECK_FALSE(m->poll(kT0 + 3400000000LL, 0));
  CHECK(m->poll(kT0 + 3500000000LL, 0));
}

TEST_CASE("virtual monitor: scaled estimator CPU + external load + stress, clamped") {
  ResourceSettings s;
  s.mode = Mode::Virtual;
  s.core = 0;
  s.cpu.freq_max_ghz = 1.0;
  s.reference_freq_ghz = 2.0;  // this machine counted twice as fast as the board
  s.external_load.points = {{0.0, 10.0}, {3.0, 25.0}};
  s.stress.enabled = true;
  s.stress.start_s = 4.0;
  s.stress.duration_s = 1.0;
  s.stress.load_percent = 50;
  s.stress.method = "threads";
  auto m = ResourceMonitor::create(s);
  CHECK(m->cpu_spec().freq_max_ghz == 1.0);
  std::vector<double> chi, proc;
  std::vector<bool> stress;
  for (int k = 0; k < 120; ++k) {  // 6 s at 20 Hz, 10 ms per frame on this machine
    auto sample = m->poll(kT0 + k * kFrameNs, 10000000);
    if (sample) {
      chi.push_back(sample->core_usage_percent);
      proc.push_back(sample->process_usage_percent);
      stress.push_back(m->stress_active());
      CHECK(sample->core_index == 0);
    }
  }
  REQUIRE(chi.size() == 6);
  // 20 frames x 10 ms x scale 2 over 1 s = 40 %; the first sample covers no
  // interval. A sample reads the others' load over the second it covers:
  // the external load's step at 3 s shows at 4 s, the stress window [4, 5)
  // at 5 s.
  CHECK(chi[0] == doctest::Approx(10.0));
  CHECK(chi[1] == doctest::Approx(50.0));
  CHECK(chi[2] == doctest::Approx(50.0));
  CHECK(chi[3] == doctest::Approx(50.0));
  CHECK(chi[4] == doctest::Approx(65.0));
  CHECK(chi[5] == doctest::Approx(100.0));  // 40 + 25 + 50, clamped
  CHECK(proc[1] == doctest::Approx(40.0));
  CHECK(stress == std::vector<bool>{false, false, false, false, true, false});
  CHECK_FALSE(m->stress_active());
}

TEST_CASE("virtual monitor: a frame takes the emulated board's time, stretched by the load of others") {
  ResourceSettings s;
  s.mode = Mode::Virtual;
  s.cpu.freq_max_ghz = 1.0;
  s.reference_freq_ghz = 2.0;  // the board is half as fast
  s.external_load.points = {{0.0, 0.0}, {2.0, 50.0}, {4.0, 99.0}};
  auto m = ResourceMonitor::create(s);
  m->poll(kT0, 10000000);
  CHECK(m->emulated_frame_wall_ns(10000000) == 20000000);  // 10 ms here = 20 ms there
  m->poll(kT0 + 2100000000LL, 10000000);
  CHECK(m->emulated_frame_wall_ns(10000000) == 40000000);  // half the core left to the estimator
  m->poll(kT0 + 4100000000LL, 10000000);
  CHECK(m->emulated_frame_wall_ns(10000000) == 400000000);  // load capped at 95 %: x 20
  CHECK(m->emulated_frame_wall_ns(-5) == 0);

  ResourceSettings scripted;
  scripted.mode = Mode::Scripted;
  scripted.cpu.freq_max_ghz = 1.0;
  CHECK(ResourceMonitor::create(scripted)->emulated_frame_wall_ns(10000000) == 10000000);  // real timing
}

TEST_CASE("virtual monitor: a window covering part of a sample's interval counts for that part; relative IPC") {
  ResourceSettings s;
  s.mode = Mode::Virtual;
  s.cpu.freq_max_ghz = 1.0;
  s.reference_freq_ghz = 1.0;
  s.relative_ipc = 0.5;  // the board does half the work per cycle: scale 2
  s.stress.enabled = true;
  s.stress.start_s = 1.5;
  s.stress.duration_s = 1.0;
  s.stress.load_percent = 80;
  s.stress.method = "emulated";
  auto m = ResourceMonitor::create(s);
  std::vector<double> chi;
  for (int k = 0; k < 100; ++k)  // 5 s, 5 ms per frame here = 10 ms there = 20 % at 20 Hz
    if (auto sample = m->poll(kT0 + k * kFrameNs, 5000000)) chi.push_back(sample->core_usage_percent);
  REQUIRE(chi.size() == 5);
  CHECK(chi[1] == doctest::Approx(20.0));         // [0, 1]
  CHECK(chi[2] == doctest::Approx(20.0 + 40.0));  // [1, 2]: stressed from 1.5
  CHECK(chi[3] == doctest::Approx(20.0 + 40.0));  // [2, 3]: until 2.5
  CHECK(chi[4] == doctest::Approx(20.0));
  CHECK(m->emulated_frame_wall_ns(5000000) == 10000000);
  REQUIRE(m->virtual_scale());
  CHECK(*m->virtual_scale() == doctest::Approx(2.0));
  REQUIRE(m->virtual_reference_ghz());
  CHECK(*m->virtual_reference_ghz() == doctest::Approx(1.0));
  ResourceSettings scripted;
  scripted.mode = Mode::Scripted;
  CHECK_FALSE(ResourceMonitor::create(scripted)->virtual_scale());
}

TEST_CASE("virtual monitor: deterministic for the same inputs") {
  ResourceSettings s;
  s.mode = Mode::Virtual;
  s.cpu.freq_max_ghz = 1.5;
  s.reference_freq_ghz = 2.1;
  auto a = ResourceMonitor::create(s), b = ResourceMonitor::create(s);
  for (int k = 0; k < 200; ++k) {
    const int64_t cpu = 3000000 + (k * 7919 % 5000000);
    auto sa = a->poll(kT0 + k * kFrameNs, cpu), sb = b->poll(kT0 + k * kFrameNs, cpu);
    REQUIRE(sa.has_value() == sb.has_value());
    if (sa) CHECK(sa->core_usage_percent == sb->core_usage_percent);
  }
}

TEST_CASE("proc monitor: real usage in range; pinning") {
  // Pin to a CPU this process may use: CPU 0 is not always in the allowed set
  // (taskset, cgroups, CI runners); the affinity is restored for later tests.
  cpu_set_t allowed;
  REQUIRE(sched_getaffinity(0, sizeof(allowed), &allowed) == 0);
  int first_allowed = -1;
  for (int c = 0; c < CPU_SETSIZE && first_allowed < 0; ++c)
    if (CPU_ISSET(c, &allowed)) first_allowed = c;
  REQUIRE(first_allowed >= 0);
  struct RestoreAffinity {
    cpu_set_t set;
    ~RestoreAffinity() { sched_setaffinity(0, sizeof(set), &set); }
  } restore{allowed};

  ResourceSettings s;
  s.core = first_allowed;
  auto m = ResourceMonitor::create(s);
  CHECK(m->pin_current_thread());
  cpu_set_t pinned;
  REQUIRE(sched_getaffinity(0, sizeof(pinned), &pinned) == 0);
  CHECK(CPU_COUNT(&pinned) == 1);
  CHECK(CPU_ISSET(first_allowed, &pinned));
  volatile double x = 0;
  for (int i = 0; i < 2000000; ++i) x = x + 1e-9 * i;
  auto first = m->poll(kT0, 0);
  REQUIRE(first);
  CHECK(first->core_usage_percent >= 0.0);
  CHECK(first->core_usage_percent <= 100.0);
  CHECK(first->process_usage_percent > 0.0);

  ResourceSettings far;
  far.core = 1000;
  CHECK_FALSE(ResourceMonitor::create(far)->pin_current_thread());
  ResourceSettings none;
  CHECK(ResourceMonitor::create(none)->pin_current_thread());
}

TEST_CASE("stress threads load the machine during a window and stop after") {
  ResourceSettings s;
  s.mode = Mode::Scripted;
  s.scripted.points = {{0.0, 0.0}};
  s.stress.enabled = true;
  s.stress.start_s = 0.0;
  s.stress.duration_s = 1.0;
  s.stress.load_percent = 50;
  auto m = ResourceMonitor::create(s);
  m->poll(kT0, 0);
  CHECK(m->stress_active());
  m->poll(kT0 + 1000000000LL, 0);
  CHECK_FALSE(m->stress_active());
}
