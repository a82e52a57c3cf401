// The deadline policy: exact decisions on a scripted load (onset, hold,
// release), driven through the host's policy chain with the real-time fields
// a player sends, over a fake estimator whose frame cost is known.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "deadline.hpp"
#include "harness.hpp"

namespace {

using crvios::plugin_host::ChainDecision;
using crvios::plugin_host::ChainFrame;
using crvios::plugin_host::FrameFate;

constexpr int64_t kPeriodNs = 50000000;  // 20 Hz
constexpr double kScale = 1.4;            // the emulated board is 1.4 times slower than this machine

/// A vins-like estimator: Phi and the solve interval online.
test::Estimator vins_like() {
  test::Estimator e;
  e.id = "vins";
  e.params = {test::param(CRVIOS_PARAM_FRONTEND_MAX_FEATURES, 20, 500, 150, true, true),
              test::param(CRVIOS_PARAM_BACKEND_SOLVE_INTERVAL, 1, 10, 2, true, true),
              test::param(CRVIOS_PARAM_BACKEND_WINDOW_SIZE, 4, 30, 10, true, false)};
  e.reset_values();
  return e;
}

crvios::sdk::Policy* make_deadline() {
  static const char* const empty = "{}";
  crvios_policy_config c{};
  c.struct_size = sizeof c;
  c.config_json = empty;
  return new crvios::policies::Deadline(c);
}

/// Plays `frames` frames at 20 Hz; the others take `load(k)` of the core
/// (0..1) while frame k is processed. A processed frame costs 1 ms + 20 us
/// per feature of CPU on this machine, keeps the estimator busy for that
/// times kScale / (1 - load), and its pose comes out then (nothing waits).
struct Run {
  std::string outcome;  ///< 'P' processed, 'D' dropped, per frame
  std::vector<double> features;  ///< Phi in force for each frame
  std::vector<std::string> reasons;
  std::vector<double> board_cpu_ns;  ///< per frame, 0 when dropped
};

/// `cost_scale` multiplies the frame's CPU; `pose_part` is the part of it
/// before the pose (an estimator split by crvios.pose_first/1 below 1).
Run play(test::Estimator& e, crvios::sdk::Policy& policy, int frames, double (*load)(int),
         uint32_t context_size = sizeof(crvios_frame_context), int initializing_frames = 0, double cost_scale = 1.0,
         double pose_part = 1.0) {
  test::LogicPolicy link(policy, "deadline");
  test::Target target(e);
  crvios::plugin_host::PolicyChain chain(target, {&link});
  chain.start(e.cpu, 20);
  Run run;
  int64_t last_cpu = -1, last_busy = -1, last_latency = -1, last_pose_cpu = -1;
  for (int k = 0; k < frames; ++k) {
    const bool initializing = k < initializing_frames;
    ChainFrame f{1000000000LL + k * kPeriodNs, static_cast<uint64_t>(k),
                 initializing ? CRVIOS_TRACKING_INITIALIZING : CRVIOS_TRACKING_OK, last_cpu};
    f.frames_waiting = 0;
    f.queue_capacity = 3;
    f.last_pose_latency_ns = last_latency;
    f.frame_period_ns = kPeriodNs;
    f.last_frame_busy_ns = last_busy;
    f.last_frame_pose_cpu_ns = last_pose_cpu;
    f.context_size = context_size;
    const ChainDecision d = chain.decide(f);
    const double phi = e.value(CRVIOS_PARAM_FRONTEND_MAX_FEATURES);
    run.features.push_back(phi);
    run.reasons.push_back(d.reason.empty() && !d.answers.empty() ? d.answers[0].decision.reason : d.reason);
    if (d.drop) {
      run.outcome += 'D';
      run.board_cpu_ns.push_back(0);
      chain.finish(d, FrameFate::Dropped);
      continue;
    }
    run.outcome += 'P';
    // Initializing costs 60 ms a frame (vins's structure from motion), whatever the setting.
    last_cpu = initializing ? 60000000 : std::llround(cost_scale * (1e6 + 2e4 * phi));
    last_busy = std::llround(static_cast<double>(last_cpu) * kScale / (1.0 - load(k)));
    last_pose_cpu = std::llround(static_cast<double>(last_cpu) * pose_part);
    last_latency = std::llround(static_cast<double>(last_busy) * pose_part);
    run.board_cpu_ns.push_back(static_cast<double>(last_cpu) * kScale);
    chain.finish(d, FrameFate::Processed);
  }
  return run;
}

/// 88 % from frame 100 (5 s) to frame 199, as the stress profiles' windows.
double stress(int k) { return k >= 100 && k < 200 ? 0.88 : 0.0; }
double quiet(int) { return 0.0; }
/// Half the core from frame 100 to frame 199.
double half(int k) { return k >= 100 && k < 200 ? 0.5 : 0.0; }

}  // namespace

TEST_CASE("deadline: onset, hold and release under a scripted load") {
  test::Estimator e = vins_like();
  std::unique_ptr<crvios::sdk::Policy> policy(make_deadline());
  const Run run = play(e, *policy, 300, stress);

  // Before the load: every frame, at the full setting.
  CHECK(run.outcome.substr(0, 101) == std::string(101, 'P'));
  for (int k = 0; k <= 101; ++k) CHECK(run.features[static_cast<size_t>(k)] == 150);
  // Frame 100 is the first the load slows (46.7 ms on the board); the policy
  // sees it at frame 101, drops that frame at once and processes every
  // second frame from 102 at Phi 113 (rung 1: 3.26 ms here, 38.0 ms under
  // the load, within the 41.7 ms of two periods' budget, (95 - 2 - 88) / 12
  // of the time), for as long as the load lasts.
  CHECK(run.outcome[101] == 'D');
  CHECK(run.reasons[101].rfind("deadline: budget: 1 frame in 2", 0) == 0);
  std::string loaded;
  for (int k = 102; k < 200; ++k) loaded += (k % 2 == 0 ? 'P' : 'D');
  CHECK(run.outcome.substr(102, 98) == loaded);
  for (int k = 102; k < 221; k += 2) CHECK(run.features[static_cast<size_t>(k)] == 113);
  // chi's 1 s means (88 % + the estimator's share of the board) under chi_T
  // = 95 from the first full second of the load on.
  for (int second = 1; second < 5; ++second) {
    double busy = 0;
    for (int k = 100 + 20 * second; k < 120 + 20 * second; ++k) busy += run.board_cpu_ns[static_cast<size_t>(k)];
    CHECK(88.0 + 100.0 * busy / 1e9 < 95.0);
  }
  // The load ends at frame 200: frame 201 sees it; the policy climbs back
  // only after hold_s (1 s) of the better plan fitting with margin, at frame
  // 221, straight to rung 0 and every frame.
  std::string released;
  for (int k = 200; k < 221; ++k) released += (k % 2 == 0 ? 'P' : 'D');
  CHECK(run.outcome.substr(200, 21) == released);
  CHECK(run.outcome.substr(221) == std::string(79, 'P'));
  CHECK(run.features[221] == 150);
  CHECK(run.features[220] == 113);
}

TEST_CASE("deadline: without load it changes nothing") {
  test::Estimator e = vins_like();
  std::unique_ptr<crvios::sdk::Policy> policy(make_deadline());
  const Run run = play(e, *policy, 200, quiet);
  CHECK(run.outcome == std::string(200, 'P'));
  for (double phi : run.features) CHECK(phi == 150);
  CHECK(e.value(CRVIOS_PARAM_BACKEND_SOLVE_INTERVAL) == 2);
}

TEST_CASE("deadline: the same calls give the same decisions") {
  test::Estimator a = vins_like(), b = vins_like();
  std::unique_ptr<crvios::sdk::Policy> pa(make_deadline()), pb(make_deadline());
  const Run ra = play(a, *pa, 300, stress), rb = play(b, *pb, 300, stress);
  CHECK(ra.outcome == rb.outcome);
  CHECK(ra.features == rb.features);
}

TEST_CASE("deadline: from an older host (no real-time fields) it decides and never drops") {
  test::Estimator e = vins_like();
  std::unique_ptr<crvios::sdk::Policy> policy(make_deadline());
  const Run run = play(e, *policy, 300, stress, CRVIOS_FRAME_CONTEXT_SIZE_V1);
  CHECK(run.outcome == std::string(300, 'P'));
  CHECK(run.reasons[150] == "the host sends no real-time fields: no deadline");
}

/// A deadline policy in the host's chain over a vins-like estimator, started.
struct Chain {
  test::Estimator e = vins_like();
  std::unique_ptr<crvios::sdk::Policy> policy{make_deadline()};
  test::LogicPolicy link{*policy, "deadline"};
  test::Target target{e};
  crvios::plugin_host::PolicyChain chain{target, {&link}};
  Chain() { chain.start(e.cpu, 20); }
};

TEST_CASE("deadline: a newer frame waiting makes the frame in hand stale; a late pose drops one frame") {
  Chain c;
  crvios::plugin_host::PolicyChain& chain = c.chain;
  const auto frame = [&](int k, uint32_t waiting, int64_t latency) {
    ChainFrame f{1000000000LL + k * kPeriodNs, static_cast<uint64_t>(k), CRVIOS_TRACKING_OK, 4000000};
    f.frames_waiting = waiting;
    f.queue_capacity = 3;
    f.last_pose_latency_ns = latency;
    f.frame_period_ns = kPeriodNs;
    f.last_frame_busy_ns = 5600000;
    return f;
  };
  // Frame k with the frames waiting behind it and the last pose's latency;
  // what the chain made of it, the frame finished as processed unless dropped.
  const auto step = [&](int k, uint32_t waiting, int64_t latency) {
    const ChainDecision d = chain.decide(frame(k, waiting, latency));
    chain.finish(d, d.drop ? FrameFate::Dropped : FrameFate::Processed);
    return d;
  };
  CHECK_FALSE(step(0, 0, -1).drop);
  const ChainDecision stale = step(1, 2, 5600000);
  CHECK(stale.drop);
  CHECK(stale.reason.find("stale: 2 newer frame(s) waiting") != std::string::npos);
  CHECK_FALSE(step(2, 0, 5600000).drop);
  // 130 ms > the 100 ms deadline (two periods): one frame goes, not the next.
  const ChainDecision late = step(3, 0, 130000000);
  CHECK(late.drop);
  CHECK(late.reason.find("last pose late") != std::string::npos);
  CHECK_FALSE(step(4, 0, 130000000).drop);
}

TEST_CASE("deadline: no drop while the estimator initializes, and none offline") {
  Chain c;
  crvios::plugin_host::PolicyChain& chain = c.chain;
  ChainFrame f{1000000000LL, 0, CRVIOS_TRACKING_INITIALIZING, 4000000};
  f.frames_waiting = 3;
  f.queue_capacity = 3;
  f.frame_period_ns = kPeriodNs;
  ChainDecision d = chain.decide(f);
  CHECK_FALSE(d.drop);
  CHECK_FALSE(d.drop_refused);  // the policy itself did not ask
  chain.finish(d, FrameFate::Processed);
  f.estimator_status = CRVIOS_TRACKING_OK;
  f.queue_capacity = 0;  // offline
  f.t_ns += kPeriodNs;
  d = chain.decide(f);
  CHECK_FALSE(d.drop);
  CHECK(d.answers[0].decision.reason == "offline: no deadline");
}

TEST_CASE("deadline: the frames of initialization teach the cost model nothing") {
  // 84 ms on the board each: over the latency target (80 ms), so a model
  // that learned them would leave rung 0 for good on a quiet core.
  test::Estimator e = vins_like();
  std::unique_ptr<crvios::sdk::Policy> policy(make_deadline());
  const Run run = play(e, *policy, 200, quiet, sizeof(crvios_frame_context), 20);
  CHECK(run.outcome == std::string(200, 'P'));
  for (double phi : run.features) CHECK(phi == 150);
}

TEST_CASE("deadline: with the pose before the back-end work, latency is planned on the front-end alone") {
  // A frame 7.3 times the usual cost; under half the core it takes 82 ms on
  // the board: over the 80 ms latency target (0.8 x 100 ms) as a whole, yet
  // within two periods' budget. Whole frames: the policy must go down a rung.
  // With the pose after the front-end (30 % of the frame) it need not.
  test::Estimator whole_e = vins_like(), split_e = vins_like(), old_e = vins_like();
  std::unique_ptr<crvios::sdk::Policy> whole_p(make_deadline()), split_p(make_deadline()), old_p(make_deadline());
  const Run whole = play(whole_e, *whole_p, 200, half, sizeof(crvios_frame_context), 0, 7.3, 1.0);
  const Run split = play(split_e, *split_p, 200, half, sizeof(crvios_frame_context), 0, 7.3, 0.3);
  const Run old = play(old_e, *old_p, 200, half, CRVIOS_FRAME_CONTEXT_SIZE_V2, 0, 7.3, 0.3);
  CHECK(whole.features[150] < 150);
  CHECK(split.features[150] == 150);
  // A host without the field: the whole frame counts, as before.
  CHECK(old.features == whole.features);
  CHECK(old.outcome == whole.outcome);
}
