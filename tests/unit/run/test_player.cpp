// The player: policy composition, the host's counters, never dropping while
// initializing, parameter changes, resource samples, and real-time loss.
#include <doctest/doctest.h>

#include <cmath>

#include "crvios/host/error.hpp"
#include "fakes.hpp"

using crvios::run::FrameOutcome;
using crvios::run::Player;
using crvios::run::PlayerConfig;

namespace {
constexpr int64_t kPeriod = 50000000;  // 20 Hz

size_t count(const std::vector<crvios::run::FrameRecord>& frames, FrameOutcome o) {
  size_t n = 0;
  for (const auto& f : frames) n += f.outcome == o ? 1 : 0;
  return n;
}
}  // namespace

TEST_CASE("offline without policies: every frame and IMU sample reaches the estimator in order") {
  fakes::Instances inst(R"({"init_frames": 2})", {});
  fakes::Recorder rec;
  fakes::Monitor monitor;
  Player player(inst.estimator, inst.policies, &monitor, PlayerConfig{}, &rec);
  fakes::Source source(20, kPeriod, 9);
  const auto stats = player.run(source);
  auto* est = fakes::Estimator::last();
  CHECK(stats.frames_total == 20);
  CHECK(stats.frames_processed == 20);
  CHECK(stats.frames_dropped_policy == 0);
  CHECK(stats.frames_lost_lag == 0);
  CHECK(stats.imu_samples == 180);
  CHECK(est->imu_times.size() == 180);
  CHECK(est->frame_times.size() == 20);
  CHECK(std::is_sorted(est->imu_times.begin(), est->imu_times.end()));
  // Poses only once the state is valid (after the 2 initializing frames).
  CHECK(rec.poses.size() == 18);
  REQUIRE(rec.frames.size() == 20);
  CHECK(rec.frames[0].status == CRVIOS_TRACKING_INITIALIZING);
  CHECK(rec.frames[5].status == CRVIOS_TRACKING_OK);
  CHECK(rec.frames[5].has_stats);
  CHECK(rec.frames[5].stats.features_tracked == 80);
  CHECK(rec.frames[5].frame_cpu_ns >= 0);
  // Logged parameters: canonical ids first, then other online ones; the
  // before-start "fake.fixed" is not logged per frame.
  REQUIRE(rec.logged == std::vector<std::string>{"frontend.max_features", "backend.window_size", "fake.gain"});
  CHECK(rec.frames[3].param_values == std::vector<double>{150, 10, 0.5});
  CHECK(stats.first_t_ns == 1000000000LL);
  CHECK(stats.pinned);
  CHECK(monitor.pinned_thread != std::this_thread::get_id());
}

TEST_CASE("a frame is dropped if any policy drops it; counters kappa_f and kappa_p") {
  fakes::Instances inst(R"({"init_frames": 0})",
                        {R"({"drop": [5, 8], "reason": "A", "changes": {"6": {"frontend.max_features": 100}}})",
                         R"({"drop": [8, 9], "reason": "B", "changes": {"9": {"frontend.max_features": 120}}})"});
  fakes::Recorder rec;
  Player player(inst.estimator, inst.policies, nullptr, PlayerConfig{}, &rec);
  fakes::Source source(12, kPeriod, 2);
  const auto stats = player.run(source);
  CHECK(stats.frames_total == 12);
  CHECK(stats.frames_dropped_policy == 3);
  CHECK(stats.frames_processed == 9);
  REQUIRE(rec.frames.size() == 12);
  CHECK(rec.frames[5].outcome == FrameOutcome::Dropped);
  CHECK(rec.frames[5].reason == "p0: A 5");
  CHECK(rec.frames[8].reason == "p0: A 8");  // the first dropping policy names the drop
  CHECK(rec.frames[9].reason == "p1: B 9");
  CHECK(rec.frames[7].outcome == FrameOutcome::Processed);
  CHECK(rec.frames[3].diagnostics == "p0.index=3;p1.index=3");

  std::string outcomes;
  for (const auto& f : rec.frames) outcomes += f.outcome == FrameOutcome::Processed ? 'P' : 'D';
  CHECK(outcomes == "PPPPPDPPDDPP");
  // kappa_f: processed frames since the last drop, as seen by decide.
  const std::vector<uint32_t> kf = {0, 1, 2, 3, 4, 5, 0, 1, 2, 0, 0, 1};
  // kappa_p: processed frames since the last update (Algorithm 1): the
  // dropped frame 5 adds nothing; the update at frame 6 restarts it and frame
  // 6 itself counts (frame 7 sees 1); the change asked on the dropped frame
  // 9 is not applied and restarts nothing.
  const std::vector<uint32_t> kp = {0, 1, 2, 3, 4, 5, 5, 1, 2, 2, 2, 3};
  for (auto* policy : fakes::Policy::all()) {
    REQUIRE(policy->contexts.size() == 12);
    for (size_t k = 0; k < 12; ++k) {
      CAPTURE(k);
      CHECK(policy->contexts[k].frames_since_drop == kf[k]);
      CHECK(policy->contexts[k].frames_since_param_change == kp[k]);
      CHECK(policy->contexts[k].frame_index == k);
    }
    // Outcomes go to every policy, the same for all.
    REQUIRE(policy->outcomes.size() == 12);
    CHECK(policy->outcomes[5].processed == 0);
    CHECK(policy->outcomes[8].processed == 0);
    CHECK(policy->outcomes[9].processed == 0);
    CHECK(policy->outcomes[4].processed == 1);
    CHECK(policy->outcomes[6].changes_applied == 1);
    CHECK(policy->outcomes[7].changes_applied == 0);
    CHECK(policy->outcomes[9].changes_applied == 0);
    CHECK(policy->values_seen[10][0] == 100);
    // The change is visible in the values of the next frame's context.
    CHECK(policy->values_seen[6][0] == 150);
    CHECK(policy->values_seen[7][0] == 100);
  }
  CHECK(rec.frames[6].changes == "frontend.max_features=100");
  CHECK(rec.frames[6].param_values[0] == 100);
  CHECK(rec.frames[9].changes.empty());
  CHECK(rec.frames[9].reason == "p1: B 9");
  // The estimator sees the change at frame 6 itself (applied before add_frame).
  auto* est = fakes::Estimator::last();
  REQUIRE(est->features_seen.size() == 9);
  CHECK(est->features_seen[4] == 150);  // frame 4
  CHECK(est->features_seen[5] == 100);  // frame 6 (5 was dropped)
  CHECK(player.final_params()[0].second == 100);
}

TEST_CASE("no frame is dropped while the estimator initializes") {
  std::string all = "[";
  for (int i = 0; i < 10; ++i) all += (i ? "," : "") + std::to_string(i);
  all += "]";
  fakes::Instances inst(R"({"init_frames": 3})", {R"({"drop": )" + all + "}"});
  fakes::Recorder rec;
  Player player(inst.estimator, inst.policies, nullptr, PlayerConfig{}, &rec);
  fakes::Source source(10, kPeriod, 1);
  const auto stats = player.run(source);
  // Frames 0..2 processed while initializing (status from the previous
  // frame: frames 0, 1, 2 and 3 see INITIALIZING), the rest dropped.
  CHECK(stats.frames_processed == 4);
  CHECK(stats.frames_dropped_policy == 6);
  CHECK(stats.drops_refused_initializing == 4);
  for (int k = 0; k < 4; ++k) {
    CHECK(rec.frames[k].outcome == FrameOutcome::Processed);
    CHECK(rec.frames[k].reason.find("drop refused while initializing") == 0);
  }
  CHECK(rec.frames[4].outcome == FrameOutcome::Dropped);
  auto* policy = fakes::Policy::all().at(0);
  CHECK(policy->contexts[0].estimator_status == CRVIOS_TRACKING_INITIALIZING);
  CHECK(policy->contexts[4].estimator_status == CRVIOS_TRACKING_OK);
}

TEST_CASE("start: policies get the context and their initial changes apply before the estimator starts") {
  fakes::Instances inst("{}", {R"({"initial": {"backend.window_size": 7, "frontend.max_features": 9999}})",
                               R"({"initial": {"fake.fixed": 1}})"});
  fakes::Recorder rec;
  fakes::Monitor monitor;
  PlayerConfig config;
  config.frame_rate_hz = 20;
  Player player(inst.estimator, inst.policies, &monitor, config, &rec);
  fakes::Source source(3, kPeriod, 1);
  const auto stats = player.run(source);
  auto* est = fakes::Estimator::last();
  CHECK(est->window_at_start == 7);
  CHECK(est->features_at_start == 150);  // 9999 is out of range: refused, logged, not fatal
  CHECK(stats.param_changes_refused == 1);
  REQUIRE_FALSE(rec.messages.empty());
  CHECK(rec.messages[0].find("frontend.max_features=9999") != std::string::npos);
  CHECK(rec.messages[0].find("CRVIOS_ERR_OUT_OF_RANGE") != std::string::npos);
  auto* p0 = fakes::Policy::all().at(0);
  auto* p1 = fakes::Policy::all().at(1);
  CHECK(p0->context.cpu.cores == 4);
  CHECK(p0->context.cpu.freq_max_ghz == 1.5);
  CHECK(p0->context.frame_rate_hz == 20);
  CHECK(std::string(p0->context.estimator_id) == "fake");
  CHECK(p0->start_ids == std::vector<std::string>{"frontend.max_features", "backend.window_size", "fake.gain",
                                                  "fake.fixed"});
  CHECK(p0->start_values == std::vector<double>{150, 10, 0.5, 0});
  // The second policy sees the first one's applied change.
  CHECK(p1->start_values == std::vector<double>{150, 7, 0.5, 0});
  // Initial changes do not reset kappa_p; nothing else changed.
  CHECK(p0->contexts[2].frames_since_param_change == 2);
  CHECK(player.final_params()[3].second == 1);
}

TEST_CASE("changes refused during the run are logged, not fatal") {
  fakes::Instances inst("{}", {R"({"changes": {"1": {"backend.window_size": 5}, "2": {"nope": 1},
                                               "3": {"fake.gain": 2}, "4": {"fake.gain": 0.25}}})"});
  fakes::Recorder rec;
  Player player(inst.estimator, inst.policies, nullptr, PlayerConfig{}, &rec);
  fakes::Source source(6, kPeriod, 1);
  const auto stats = player.run(source);
  CHECK(stats.frames_processed == 6);
  CHECK(stats.param_changes_refused == 3);
  CHECK(stats.param_changes_applied == 1);
  REQUIRE(rec.messages.size() == 3);
  CHECK(rec.messages[0].find("CRVIOS_ERR_BAD_STATE") != std::string::npos);
  CHECK(rec.messages[1].find("CRVIOS_ERR_UNKNOWN_ID") != std::string::npos);
  CHECK(rec.messages[2].find("CRVIOS_ERR_OUT_OF_RANGE") != std::string::npos);
  CHECK(rec.messages[0] == "policy p0 asked backend.window_size=5: refused by fake (CRVIOS_ERR_BAD_STATE: "
                           "parameter set refused: backend.window_size)");
  CHECK(rec.frames[4].changes == "fake.gain=0.25");
  CHECK(rec.frames[1].changes.empty());
  // A request is the policy's update, refused or not: kappa_p restarts at
  // each of frames 1..4, and the frame after sees 1.
  auto* policy = fakes::Policy::all().at(0);
  std::vector<uint32_t> kp;
  for (const auto& c : policy->contexts) kp.push_back(c.frames_since_param_change);
  CHECK(kp == std::vector<uint32_t>{0, 1, 1, 1, 1, 1});
}

TEST_CASE("a change to the current value is not applied") {
  fakes::Instances inst("{}", {R"({"changes": {"1": {"frontend.max_features": 150}}})"});
  Player player(inst.estimator, inst.policies, nullptr, PlayerConfig{}, nullptr);
  fakes::Source source(4, kPeriod, 1);
  const auto stats = player.run(source);
  CHECK(stats.param_changes_applied == 0);
  // Not applied, but asked: the update branch ran, kappa_p restarted.
  CHECK(fakes::Policy::all().at(0)->contexts[3].frames_since_param_change == 2);
}

TEST_CASE("resource samples reach every policy; frame CPU time goes to poll and the next context") {
  fakes::Instances inst(R"({"busy_us": 2000})", {R"({"drop": [4]})", "{}"});
  fakes::Recorder rec;
  fakes::Monitor monitor(5);
  Player player(inst.estimator, inst.policies, &monitor, PlayerConfig{}, &rec);
  fakes::Source source(12, kPeriod, 1);
  player.run(source);
  REQUIRE(monitor.polls.size() == 12);
  CHECK(monitor.polls[3].second >= 1000000);  // >= 1 ms of the 2 ms busy loop, thread CPU
  CHECK(monitor.polls[4].second == 0);        // dropped
  for (auto* policy : fakes::Policy::all()) {
    REQUIRE(policy->resources.size() == 3);  // polls 1, 6, 11
    CHECK(policy->resources[1].core_usage_percent == 6);
    CHECK(policy->contexts[0].last_frame_cpu_ns == -1);
    CHECK(policy->contexts[1].last_frame_cpu_ns == rec.frames[0].frame_cpu_ns);
    CHECK(policy->contexts[5].last_frame_cpu_ns == rec.frames[3].frame_cpu_ns);  // 4 was dropped
    CHECK(policy->imu_times.size() == 12);
  }
  CHECK(rec.frames[0].has_resource);
  CHECK(rec.frames[7].resource.core_usage_percent == 6);
  CHECK_FALSE(rec.frames[9].stress_active);
  CHECK(rec.frames[11].stress_active);
}

TEST_CASE("an estimator error on a frame is a failed frame, not a crash") {
  fakes::Instances inst("{}", {});
  fakes::Recorder rec;
  Player player(inst.estimator, inst.policies, nullptr, PlayerConfig{}, &rec);
  fakes::Source source(3, kPeriod, 1, /*width=*/16, /*height=*/4);  // disagrees with the calibration
  const auto stats = player.run(source);
  CHECK(stats.frames_failed == 3);
  CHECK(stats.frames_processed == 0);
  CHECK(rec.frames[0].outcome == FrameOutcome::Failed);
  CHECK(rec.frames[0].reason.find("image size differs") != std::string::npos);
}

TEST_CASE("an estimator that refuses to start is a PluginError") {
  fakes::Instances inst(R"({"fail_start": true})", {});
  Player player(inst.estimator, inst.policies, nullptr, PlayerConfig{}, nullptr);
  fakes::Source source(3, kPeriod, 1);
  CHECK_THROWS_AS(player.run(source), crvios::PluginError);
}

TEST_CASE("real time: a slow estimator loses frames to lag, never IMU samples") {
  fakes::Instances inst(R"({"sleep_ms": 40})", {"{}"});
  fakes::Recorder rec;
  PlayerConfig config;
  config.mode = crvios::profile::PlayerMode::Realtime;
  config.rate = 1.0;
  config.queue_size = 2;
  Player player(inst.estimator, inst.policies, nullptr, config, &rec);
  fakes::Source source(40, 10000000, 4);  // 100 Hz frames, 400 Hz IMU, 0.4 s
  const auto stats = player.run(source);
  MESSAGE("real time, 40 ms/frame at 100 Hz: processed " << stats.frames_processed << ", lost "
                                                          << stats.frames_lost_lag << ", wall " << stats.wall_seconds);
  CHECK(stats.frames_total == 40);
  CHECK(stats.frames_processed + stats.frames_lost_lag == 40);
  CHECK(stats.frames_lost_lag >= 20);
  CHECK(stats.frames_processed >= 3);
  CHECK(count(rec.frames, FrameOutcome::Lost) == stats.frames_lost_lag);
  CHECK(stats.imu_samples == 160);
  CHECK(fakes::Estimator::last()->imu_times.size() == 160);
  CHECK(fakes::Policy::all().at(0)->imu_times.size() == 160);
  // Lost frames are not decided on; the frame index keeps counting them.
  CHECK(fakes::Policy::all().at(0)->contexts.size() == stats.frames_processed);
  CHECK(rec.frames.back().frame_index == 39);
  CHECK(stats.wall_seconds >= 0.39);
  for (const auto& f : rec.frames)
    if (f.outcome == FrameOutcome::Lost) CHECK(f.reason.find("queue full") == 0);
  // Wall clock: a pose comes at least the 40 ms the estimator sleeps after
  // its frame arrived; a lost frame found the queue full, the others did not.
  for (const auto& f : rec.frames) {
    if (f.outcome == FrameOutcome::Processed) {
      CHECK(f.pose_latency_ns >= 40000000);
      CHECK(f.queue_depth < 2);
    } else {
      CHECK(f.queue_depth == 2);
    }
  }
  CHECK(stats.pose_latencies_ns.size() == stats.frames_processed);
}

TEST_CASE("real time: a fast estimator loses nothing, and the replay keeps the rate") {
  fakes::Instances inst("{}", {});
  PlayerConfig config;
  config.mode = crvios::profile::PlayerMode::Realtime;
  config.rate = 2.0;
  Player player(inst.estimator, inst.policies, nullptr, config, nullptr);
  fakes::Source source(11, kPeriod, 3);  // 0.5 s of sensor time at 2x: 0.25 s
  const auto stats = player.run(source);
  CHECK(stats.frames_lost_lag == 0);
  CHECK(stats.frames_processed == 11);
  // The replay never runs ahead of the sensor clock: a lower bound only, since
  // an upper bound on wall time fails on a loaded machine.
  CHECK(stats.wall_seconds >= 0.24);
  MESSAGE("0.25 s of replay at 2x took " << stats.wall_seconds << " s of wall time");
}

TEST_CASE("offline: a slow estimator loses nothing") {
  fakes::Instances inst(R"({"sleep_ms": 5})", {});
  PlayerConfig config;
  config.queue_size = 1;
  Player player(inst.estimator, inst.policies, nullptr, config, nullptr);
  fakes::Source source(20, 1000000, 2);
  const auto stats = player.run(source);
  CHECK(stats.frames_processed == 20);
  CHECK(stats.frames_lost_lag == 0);
}

TEST_CASE("an observer exception stops the run and is rethrown") {
  struct Throwing : crvios::run::PlayerObserver {
    void on_frame(const crvios::run::FrameRecord& r) override {
      if (r.frame_index == 2) throw std::runtime_error("disk full");
    }
  } observer;
  fakes::Instances inst("{}", {});
  Player player(inst.estimator, inst.policies, nullptr, PlayerConfig{}, &observer);
  fakes::Source source(1000, kPeriod, 1);
  CHECK_THROWS_WITH_AS(player.run(source), "disk full", std::runtime_error);
  CHECK(fakes::Estimator::last()->frame_times.size() < 1000);
}

TEST_CASE("deferred images are decoded only for frames to be processed") {
  fakes::Instances inst("{}", {R"({"drop": [2, 5, 6]})"});
  fakes::Recorder rec;
  Player player(inst.estimator, inst.policies, nullptr, PlayerConfig{}, &rec);
  fakes::DeferredSource source(10, kPeriod, 1);
  source.unreadable = {8};
  const auto stats = player.run(source);
  CHECK(source.loaded == std::vector<uint64_t>{0, 1, 3, 4, 7, 8, 9});
  CHECK(stats.frames_dropped_policy == 3);
  CHECK(stats.frames_failed == 1);
  CHECK(stats.frames_processed == 6);
  CHECK(fakes::Estimator::last()->frame_times.size() == 6);
  REQUIRE(rec.frames.size() == 10);
  CHECK(rec.frames[8].outcome == FrameOutcome::Failed);
  CHECK(rec.frames[8].reason == "images not loaded: unreadable");
}

namespace {
/// The real-time player on the virtual clock, `queue_size` frames may wait.
PlayerConfig virtual_clock_config(size_t queue_size) {
  PlayerConfig config;
  config.mode = crvios::profile::PlayerMode::Realtime;
  config.queue_size = queue_size;
  config.virtual_clock = true;
  return config;
}
}  // namespace

TEST_CASE("real time on the virtual clock: losses follow the monitored CPU's frame time exactly") {
  // Frames every 10 ms, each processed one occupies the estimator 25 ms,
  // one may wait. Arrival a, start s, end e (ms): f0 0/0/25, f1 10/25/50,
  // f2 20 lost (f1 waits), f3 30/50/75, f4 lost, f5 50/75/100, f6 and f7
  // lost (f5 waits until 75), f8 80/100/125, f9 lost, f10 100/125/150, ...
  fakes::Instances inst(R"({"sleep_ms": 1})", {"{}"});
  fakes::Recorder rec;
  fakes::Monitor monitor(1000);
  monitor.board_ns = 25000000;
  const PlayerConfig config = virtual_clock_config(1);
  Player player(inst.estimator, inst.policies, &monitor, config, &rec);
  fakes::DeferredSource source(40, 10000000, 3);
  const auto stats = player.run(source);
  REQUIRE(rec.frames.size() == 40);
  std::string outcomes;
  for (const auto& f : rec.frames) outcomes += f.outcome == FrameOutcome::Processed ? 'P' : f.outcome == FrameOutcome::Lost ? 'L' : '?';
  CHECK(outcomes.substr(0, 13) == "PPLPLPLLPLPLL");
  // From f0 on a frame always waits, so frames start every 25 ms: at 0, 25,
  // ..., 400 ms (the last one arrived at 390): 17 processed, each started at
  // most 25 ms after it arrived, the last done at 425 ms.
  CHECK(stats.frames_processed == 17);
  CHECK(stats.frames_lost_lag == 23);
  CHECK(stats.imu_samples == 120);  // IMU is never lost
  CHECK(stats.max_lag_seconds == doctest::Approx(0.025).epsilon(1e-9));
  CHECK(stats.virtual_seconds == doctest::Approx(0.425).epsilon(1e-9));
  // Lost frames cost no image decode.
  CHECK(source.loaded.size() == 17);
  // The monitor is polled at virtual time (origin: f0's t, 1.0075 s): f1 at
  // its start, 25 ms.
  REQUIRE(monitor.polls.size() == 40);
  CHECK(monitor.polls[1].first == 1007500000LL + 25000000);
  CHECK(monitor.polls[2].first == 1007500000LL + 25000000);  // f2, lost at 20 ms, after f1 started
  for (size_t i = 1; i < monitor.polls.size(); ++i) CHECK(monitor.polls[i].first >= monitor.polls[i - 1].first);
  // Faster than real time (0.4 s of sequence with 16 x 1 ms of sleeping): not
  // asserted, wall time on a loaded machine has no upper bound.
  MESSAGE("0.425 s on the virtual clock in " << stats.wall_seconds << " s of wall time");
}

TEST_CASE("real time on the virtual clock: queue depth, pose latency and what the policies are told") {
  // As above: frames every 10 ms, 25 ms each on the monitored CPU, one may
  // wait. Arrival a, start s, end e (ms): f0 0/0/25, f1 10/25/50, f2 lost
  // (f1 waits), f3 30/50/75, f4 lost, f5 50/75/100 (it arrives as f3
  // starts: f3 is not waiting any more, and f5 is waiting behind f3).
  fakes::Instances inst(R"({"sleep_ms": 0})", {"{}"});
  fakes::Recorder rec;
  fakes::Monitor monitor(1000);
  monitor.board_ns = 25000000;
  PlayerConfig config = virtual_clock_config(1);
  config.frame_rate_hz = 100;
  Player player(inst.estimator, inst.policies, &monitor, config, &rec);
  fakes::DeferredSource source(12, 10000000, 3);
  const auto stats = player.run(source);
  REQUIRE(rec.frames.size() == 12);
  const int64_t ms = 1000000;
  CHECK(rec.frames[0].queue_depth == 0);
  CHECK(rec.frames[0].pose_latency_ns == 25 * ms);
  CHECK(rec.frames[1].queue_depth == 0);
  CHECK(rec.frames[1].pose_latency_ns == 40 * ms);
  CHECK(rec.frames[2].outcome == FrameOutcome::Lost);
  CHECK(rec.frames[2].queue_depth == 1);
  CHECK(rec.frames[2].pose_latency_ns == -1);
  CHECK(rec.frames[3].queue_depth == 0);
  CHECK(rec.frames[3].pose_latency_ns == 45 * ms);
  CHECK(rec.frames[4].queue_depth == 1);
  CHECK(rec.frames[5].pose_latency_ns == 50 * ms);
  // Every pose is counted once, in order.
  REQUIRE(stats.pose_latencies_ns.size() == stats.frames_processed);
  CHECK(stats.pose_latencies_ns[0] == 25 * ms);
  CHECK(stats.pose_latencies_ns[2] == 45 * ms);
  CHECK(stats.max_pose_gap_seconds == doctest::Approx(0.03).epsilon(1e-9));  // f3 -> f5 ... every 20-30 ms
  // The frame contexts: the real-time fields, each about the frame before.
  const auto& contexts = fakes::Policy::all()[0]->contexts;
  REQUIRE(contexts.size() == stats.frames_processed);  // lost frames are not decided on
  CHECK(contexts[0].struct_size == sizeof(crvios_frame_context));
  CHECK(contexts[0].queue_capacity == 1);
  CHECK(contexts[0].frame_period_ns == 10 * ms);
  CHECK(contexts[0].last_pose_latency_ns == -1);
  CHECK(contexts[0].last_frame_busy_ns == -1);
  CHECK(contexts[0].frames_waiting == 0);
  CHECK(contexts[1].frames_waiting == 0);  // f2 arrives while f1 waits: lost, not waiting
  CHECK(contexts[1].last_pose_latency_ns == 25 * ms);
  CHECK(contexts[1].last_frame_busy_ns == 25 * ms);
  CHECK(contexts[2].frames_waiting == 1);  // at f3's start f5 has just arrived
  CHECK(contexts[2].last_pose_latency_ns == 40 * ms);
}

TEST_CASE("offline: no queue depth, no latency, and the policies are told there is no deadline") {
  fakes::Instances inst("{}", {"{}"});
  fakes::Recorder rec;
  PlayerConfig config;
  Player player(inst.estimator, inst.policies, nullptr, config, &rec);
  fakes::Source source(5, 50000000, 2);
  const auto stats = player.run(source);
  REQUIRE(rec.frames.size() == 5);
  for (const auto& f : rec.frames) {
    CHECK(f.queue_depth == -1);
    CHECK(f.pose_latency_ns == -1);
  }
  CHECK(stats.pose_latencies_ns.empty());
  for (const auto& c : fakes::Policy::all()[0]->contexts) CHECK(c.queue_capacity == 0);
}

TEST_CASE("a player can speak to its policies as an older host would") {
  fakes::Instances inst("{}", {"{}"});
  PlayerConfig config;
  config.frame_context_size = CRVIOS_FRAME_CONTEXT_SIZE_V1;
  Player player(inst.estimator, inst.policies, nullptr, config);
  fakes::Source source(3, 50000000, 2);
  player.run(source);
  for (const auto& c : fakes::Policy::all()[0]->contexts) {
    CHECK(c.struct_size == CRVIOS_FRAME_CONTEXT_SIZE_V1);
    CHECK_FALSE(crvios_frame_context_has_realtime(&c));
  }
}

namespace {
struct SplitRun {
  std::vector<crvios::run::FrameRecord> frames;
  std::vector<crvios_state> poses;
  std::vector<crvios_frame_context> contexts;
  int solves = 0;
};

/// The fake split into a 2 ms front-end and a 20 ms back-end, 12 frames
/// 100 ms apart (none waits), on the virtual clock when `realtime`.
SplitRun split_run(crvios::profile::PoseFirst mode, int64_t deadline_ns, bool realtime) {
  fakes::Instances inst(R"({"busy_us": 2000, "back_busy_us": 20000})", {"{}"});
  fakes::Recorder rec;
  fakes::Monitor monitor(1000);
  PlayerConfig config = realtime ? virtual_clock_config(3) : PlayerConfig{};
  config.pose_first = mode;
  config.pose_deadline_ns = deadline_ns;
  Player player(inst.estimator, inst.policies, &monitor, config, &rec);
  fakes::Source source(12, 100000000, 2);
  player.run(source);
  return {rec.frames, rec.poses, fakes::Policy::all().at(0)->contexts, fakes::Estimator::last()->solves};
}
}  // namespace

TEST_CASE("pose first: off, the split is never asked for and frames are done whole") {
  const SplitRun r = split_run(crvios::profile::PoseFirst::Off, 0, true);
  CHECK(r.solves == 0);
  REQUIRE(r.poses.size() == 12);
  for (const auto& f : r.frames) CHECK(f.pose_first == -1);
  for (const auto& p : r.poses) CHECK(p.p_w_i[0] == std::round(p.p_w_i[0]));
}

TEST_CASE("pose first: always, the front-end's pose goes out and the back-end work follows in the same frame") {
  const SplitRun r = split_run(crvios::profile::PoseFirst::Always, 0, false);
  CHECK(r.solves == 12);
  REQUIRE(r.poses.size() == 12);
  for (size_t k = 0; k < 12; ++k) {
    CHECK(r.frames[k].pose_first == 1);
    CHECK(r.poses[k].p_w_i[0] == doctest::Approx(static_cast<double>(k) + 0.5));
  }
  // The policy sees the frame's whole CPU and the part before its pose.
  for (size_t k = 1; k < r.contexts.size(); ++k) {
    CHECK(r.contexts[k].struct_size == sizeof(crvios_frame_context));
    CHECK(r.contexts[k].last_frame_pose_cpu_ns > 0);
    CHECK(r.contexts[k].last_frame_pose_cpu_ns < r.contexts[k].last_frame_cpu_ns);
  }
}

TEST_CASE("pose first: late gives the front-end's pose only when the solve would miss the deadline") {
  // 10 ms: once one solve (20 ms) is known, waiting for it is late.
  const SplitRun tight = split_run(crvios::profile::PoseFirst::Late, 10000000, true);
  REQUIRE(tight.frames.size() == 12);
  CHECK(tight.frames[0].pose_first == 0);  // no solve seen yet
  for (size_t k = 1; k < 12; ++k) {
    CHECK(tight.frames[k].pose_first == 1);
    // The pose's latency is the front-end's time; the frame's CPU both parts'.
    CHECK(tight.frames[k].pose_latency_ns < 10000000);
    CHECK(tight.frames[k].frame_cpu_ns > tight.frames[k].pose_latency_ns);
  }
  // 1 s: the solve always fits; the solved pose goes out, as without the split.
  const SplitRun roomy = split_run(crvios::profile::PoseFirst::Late, 1000000000, true);
  for (const auto& f : roomy.frames) CHECK(f.pose_first == 0);
  REQUIRE(roomy.poses.size() == 12);
  for (size_t k = 0; k < 12; ++k) CHECK(roomy.poses[k].p_w_i[0] == doctest::Approx(static_cast<double>(k + 1)));
  // Offline there is no deadline: solved first.
  const SplitRun offline = split_run(crvios::profile::PoseFirst::Late, 10000000, false);
  for (const auto& f : offline.frames) CHECK(f.pose_first == 0);
}

TEST_CASE("real time on the virtual clock, queue_full ask_oldest: a frame the policies drop holds no place in the queue") {
  // Frames every 10 ms, 25 ms per processed frame, one may wait; the policy
  // drops f1. Lose-newest: f2 arrives at 20 ms while f1 waits and is lost,
  // though f1 is then dropped. Ask-oldest: f1's drop frees its place, f2
  // enters and starts at 25 ms; f3 waits for it and f4 is lost.
  auto outcomes = [](crvios::profile::QueueFull full) {
    fakes::Instances inst(R"({})", {R"({"drop": [1]})"});
    fakes::Recorder rec;
    fakes::Monitor monitor(1000);
    monitor.board_ns = 25000000;
    PlayerConfig config = virtual_clock_config(1);
    config.queue_full = full;
    Player player(inst.estimator, inst.policies, &monitor, config, &rec);
    fakes::Source source(8, 10000000, 2);
    player.run(source);
    std::string out;
    for (const auto& f : rec.frames)
      out += f.outcome == FrameOutcome::Processed ? 'P' : f.outcome == FrameOutcome::Lost ? 'L' : 'D';
    return out;
  };
  CHECK(outcomes(crvios::profile::QueueFull::LoseNewest).substr(0, 3) == "PDL");
  CHECK(outcomes(crvios::profile::QueueFull::AskOldest).substr(0, 5) == "PDPPL");
}
