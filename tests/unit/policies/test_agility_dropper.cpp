#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "agility_dropper.hpp"
#include "harness.hpp"

using crvios::policies::AgilityDropper;

namespace {

constexpr int64_t kImuNs = 5000000;  // 200 Hz
constexpr int kImuPerFrame = 10;     // 20 Hz frames

/// IMU sample n of a motion: gyro and accel as functions of the sample index.
using Motion = std::function<crvios_imu_sample(int n, int64_t t_ns)>;

crvios_imu_sample still(int, int64_t t) { return test::imu(t, 0, 0, 0, 0, 0, 9.81); }

struct Run {
  std::vector<int> dropped;  ///< frame indices dropped (counted from the call)
  std::vector<double> threshold_w;
  crvios::plugin_host::Decision last;  ///< the agility dropper's last answer
};

std::unique_ptr<AgilityDropper> make(std::initializer_list<std::pair<const char*, double>> params) {
  auto p = std::make_unique<AgilityDropper>(test::config("{}"));
  for (const auto& [id, v] : params) REQUIRE(p->set_param(id, v) == CRVIOS_OK);
  return p;
}

/// The policy in the host's chain, before a scripted policy that drops the
/// frames `external_drop(k)` says (k: index among all frames).
struct Rig {
  Rig(AgilityDropper& p, test::Estimator& e, const std::function<bool(uint64_t)>& external_drop = {})
      : link(p, "agility_dropper"),
        other(external_drop ? external_drop : [](uint64_t) { return false; }),
        host(e, {&link, &other}) {
    host.start(e);
  }
  test::LogicPolicy link;
  test::ScriptedDropper other;
  test::Host host;
};

/// Feeds `frames` frames of `motion` through the chain like the host does.
Run drive(AgilityDropper& p, Rig& rig, int frames, const Motion& motion) {
  Run r;
  for (int k = 0; k < frames; ++k) {
    for (int i = 0; i < kImuPerFrame; ++i) {
      const int n = k * kImuPerFrame + i;
      rig.host.chain.add_imu(motion(n, n * kImuNs));
    }
    const auto d = rig.host.step((k + 1) * kImuPerFrame * kImuNs);
    REQUIRE(d.answers[0].status == CRVIOS_OK);
    if (d.drop) r.dropped.push_back(k);
    r.threshold_w.push_back(p.threshold_w());
    r.last = d.answers[0].decision;
  }
  return r;
}

}  // namespace

TEST_CASE("agility: gentle motion drops every (kappa_0_f + 2)-th frame once the window is full") {
  // l_alpha = 20 samples: full after frame 1. kappa_f counts processed
  // frames since the last drop (0 at the start); a drop needs kappa_f > 1.
  auto p = make({{"l_alpha", 20}, {"kappa_0_f", 1}, {"l_i", 1000}, {"n_processed_min", 0}, {"n_processed_max", 1000}});
  test::Estimator e;
  Rig rig(*p, e);
  const Run r = drive(*p, rig, 12, still);
  CHECK(r.dropped == std::vector<int>{2, 5, 8, 11});
  CHECK(test::diag(r.last, "alpha_w_avg") == 0.0);
  CHECK(test::diag(r.last, "alpha_a_avg") == 0.0);
}

TEST_CASE("agility: kappa_0_f = 0 drops every other frame; agile motion drops none") {
  auto p = make({{"l_alpha", 10}, {"kappa_0_f", 0}, {"l_i", 1000}, {"n_processed_min", 0}, {"n_processed_max", 1000}});
  test::Estimator e;
  Rig rig(*p, e);
  const Run r = drive(*p, rig, 7, still);
  CHECK(r.dropped == std::vector<int>{1, 3, 5});

  // 0.5 rad/s about z: above the 0.25 rad/s threshold.
  auto q = make({{"l_alpha", 10}, {"l_i", 1000}, {"n_processed_min", 0}, {"n_processed_max", 1000}});
  Rig h2(*q, e);
  const Run agile = drive(*q, h2, 20, [](int, int64_t t) { return test::imu(t, 0, 0, 0.5, 0, 0, 9.81); });
  CHECK(agile.dropped.empty());
  CHECK(test::diag(agile.last, "alpha_w_avg") == doctest::Approx(0.5));
  CHECK(agile.last.reason.find("agile") == 0);
}

TEST_CASE("agility: both averages must be low; linear acceleration is the specific force minus its window mean") {
  // Gyro quiet, accel x alternating +-1 m/s^2: mean |a - mean a| = 1 > 0.5.
  auto p = make({{"l_alpha", 20}, {"l_i", 1000}, {"n_processed_min", 0}, {"n_processed_max", 1000}});
  test::Estimator e;
  Rig rig(*p, e);
  const Motion shaking = [](int n, int64_t t) { return test::imu(t, 0, 0, 0, n % 2 ? 1.0 : -1.0, 0, 9.81); };
  const Run r = drive(*p, rig, 10, shaking);
  CHECK(r.dropped.empty());
  CHECK(test::diag(r.last, "alpha_a_avg") == doctest::Approx(1.0));
  // A constant tilt of gravity is not acceleration.
  auto q = make({{"l_alpha", 20}, {"l_i", 1000}, {"n_processed_min", 0}, {"n_processed_max", 1000}});
  Rig h2(*q, e);
  const Run tilted = drive(*q, h2, 6, [](int, int64_t t) { return test::imu(t, 0, 0, 0, 3.0, 0, 9.3); });
  CHECK(tilted.dropped == std::vector<int>{2, 5});
  CHECK(test::diag(tilted.last, "alpha_a_avg") == doctest::Approx(0.0).epsilon(1e-9));
}

TEST_CASE("agility: never drops while the estimator is initializing") {
  auto p = make({{"l_alpha", 10}, {"kappa_0_f", 0}});
  test::Estimator e;
  Rig rig(*p, e);
  rig.host.status = CRVIOS_TRACKING_INITIALIZING;
  const Run r = drive(*p, rig, 10, still);
  CHECK(r.dropped.empty());
  CHECK(r.last.reason == "estimator initializing: no drop");
  rig.host.status = CRVIOS_TRACKING_OK;
  const Run after = drive(*p, rig, 2, still);
  CHECK(after.dropped == std::vector<int>{0});  // the first frame after initialization
}

TEST_CASE("agility: more processed frames than n_processed_max raises the thresholds") {
  // Agile motion: every frame processed. Queue l_I = 10 is full after frame 9;
  // from then on N(P) = 10 > 8 and each outcome multiplies by 1.1.
  auto p = make({{"l_alpha", 10}, {"l_i", 10}, {"n_processed_min", 5}, {"n_processed_max", 8},
                 {"threshold_step", 0.1}, {"alpha_w_threshold", 0.2}, {"alpha_w_threshold_max", 0.3}});
  test::Estimator e;
  Rig rig(*p, e);
  const Run r = drive(*p, rig, 16, [](int, int64_t t) { return test::imu(t, 1.0, 0, 0, 0, 0, 9.81); });
  CHECK(r.dropped.empty());
  for (int k = 0; k < 9; ++k) CHECK(r.threshold_w[k] == 0.2);
  CHECK(r.threshold_w[9] == doctest::Approx(0.22));
  CHECK(r.threshold_w[10] == doctest::Approx(0.242));
  CHECK(r.threshold_w[11] == doctest::Approx(0.2662));
  CHECK(r.threshold_w[12] == doctest::Approx(0.29282));
  CHECK(r.threshold_w[13] == 0.3);  // bounded by alpha_w_threshold_max
  CHECK(r.threshold_w[15] == 0.3);
  CHECK(p->threshold_a() == doctest::Approx(0.5 * std::pow(1.1, 7)));
  CHECK(p->processed_in_queue() == 10);
}

TEST_CASE("agility: fewer processed frames than n_processed_min lowers the thresholds, drops by others count") {
  // Another policy drops every frame from 0 on (N(P) = 0 < 5): thresholds /1.1
  // per outcome once the queue is full, bounded below.
  auto p = make({{"l_alpha", 10}, {"l_i", 10}, {"n_processed_min", 5}, {"n_processed_max", 8},
                 {"threshold_step", 0.1}, {"alpha_w_threshold_min", 0.19}});
  test::Estimator e;
  Rig rig(*p, e, [](uint64_t) { return true; });
  const Run r = drive(*p, rig, 12, [](int, int64_t t) { return test::imu(t, 1.0, 0, 0, 0, 0, 9.81); });
  CHECK(r.threshold_w[8] == 0.25);
  CHECK(r.threshold_w[9] == doctest::Approx(0.25 / 1.1));
  CHECK(r.threshold_w[10] == doctest::Approx(0.25 / 1.21));
  CHECK(r.threshold_w[11] == 0.19);  // 0.25 / 1.331 = 0.188 is below the bound
  CHECK(p->processed_in_queue() == 0);
  // Between the bounds nothing moves.
  auto q = make({{"l_alpha", 10}, {"l_i", 10}, {"n_processed_min", 5}, {"n_processed_max", 8}, {"threshold_step", 0.1}});
  Rig h2(*q, e, [](uint64_t k) { return k % 3 == 0; });  // 6 or 7 of 10 processed
  const Run mid = drive(*q, h2, 30, [](int, int64_t t) { return test::imu(t, 1.0, 0, 0, 0, 0, 9.81); });
  for (double t : mid.threshold_w) CHECK(t == 0.25);
}

TEST_CASE("agility: the thresholds adapt to a gentle sequence so drops follow N(P)") {
  // Gentle motion at 0.1 rad/s, threshold 0.05: nothing dropped, N(P) = l_I,
  // so the threshold rises until it passes 0.1 and drops begin.
  auto p = make({{"l_alpha", 10}, {"l_i", 10}, {"n_processed_min", 5}, {"n_processed_max", 8},
                 {"threshold_step", 0.25}, {"alpha_w_threshold", 0.05}, {"kappa_0_f", 0}});
  test::Estimator e;
  Rig rig(*p, e);
  const Run r = drive(*p, rig, 30, [](int, int64_t t) { return test::imu(t, 0.1, 0, 0, 0, 0, 9.81); });
  // 0.05 * 1.25^k > 0.1 first at k = 4 (after frames 9..12): first drop at 13.
  REQUIRE_FALSE(r.dropped.empty());
  CHECK(r.dropped.front() == 13);
  CHECK(r.threshold_w[12] == doctest::Approx(0.05 * std::pow(1.25, 4)));
}

TEST_CASE("agility: inconsistent bounds are refused at start; config must be empty") {
  auto p = make({{"n_processed_min", 30}, {"n_processed_max", 20}});
  test::Estimator e;
  test::Decision init;
  const crvios_policy_context ctx = e.context();
  CHECK(p->on_start(ctx, init.d) == CRVIOS_ERR_BAD_CONFIG);
  CHECK_THROWS_AS(AgilityDropper(test::config(R"({"l_alpha": 3})")), crvios::sdk::ConfigError);
  const std::string deep(100000, '[');
  CHECK_THROWS_WITH_AS(AgilityDropper(test::config(deep.c_str())),
                       "agility_dropper config /0/0/0/0/0/0/0/0/…: JSON nested deeper than 64 levels (line 1, column 65)",
                       crvios::sdk::ConfigError);
}
