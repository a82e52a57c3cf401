// Warm restarts in the player: a divergence reset hands the fresh instance
// the last state before the divergence and the IMU samples since, and its
// poses continue from there; with warm_restart off, or an estimator without
// crvios.warm_start/1, the fresh instance starts cold.
#include <doctest/doctest.h>

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "fakes.hpp"

using crvios::run::Player;
using crvios::run::PlayerConfig;

namespace {

constexpr int64_t kWarmPeriod = 50000000;  // 20 Hz
constexpr int kWarmFrames = 20;
constexpr int kWarmJumpAt = 10;  // the 10th processed frame (index 9) diverges

struct WarmResetRun {
  crvios::run::PlayerStats stats;
  fakes::Recorder rec;
  // Of the fresh instance (destroyed with the player's instances).
  std::optional<crvios_warm_state> warm;
  std::vector<int64_t> imu_times;
};

WarmResetRun run_with_warm_reset(bool warm_restart, bool fresh_has_warm) {
  fakes::Instances inst(R"({"warm": true, "jump_at": )" + std::to_string(kWarmJumpAt) + "}", {});
  WarmResetRun out;
  PlayerConfig config;
  config.divergence.enabled = true;
  config.divergence.action = crvios::profile::DivergenceAction::Reset;
  config.warm_restart = warm_restart;
  const std::string fresh_config = fresh_has_warm ? R"({"warm": true})" : "{}";
  config.make_estimator = [&inst, fresh_config] {
    crvios_estimator_config ec{};
    ec.struct_size = sizeof ec;
    ec.config_json = fresh_config.c_str();
    ec.calibration = &inst.calib;
    return crvios::plugin_host::EstimatorInstance(
        nullptr, crvios::sdk::detail::make_estimator<fakes::Estimator>(ec), "fake");
  };
  Player player(inst.estimator, inst.policies, nullptr, config, &out.rec);
  fakes::Source source(kWarmFrames, kWarmPeriod, 9);
  out.stats = player.run(source);
  out.warm = fakes::Estimator::last()->warm;
  out.imu_times = fakes::Estimator::last()->imu_times;
  return out;
}

}  // namespace

TEST_CASE("a divergence reset starts the fresh instance warm from the last state before the divergence") {
  const WarmResetRun r = run_with_warm_reset(true, true);
  REQUIRE(r.stats.estimator_resets == 1);
  CHECK(r.stats.warm_starts == 1);
  CHECK(r.stats.cold_starts == 0);
  REQUIRE(r.stats.divergences.size() == 1);
  CHECK(r.stats.divergences[0].restart == "warm");
  REQUIRE(r.warm);
  const crvios_warm_state& w = *r.warm;
  // Frame index kWarmJumpAt - 2 is the last one before the diverged one (the
  // source puts a frame after its 9 IMU samples, at 9/10 of its period).
  const int64_t t_good = 1000000000LL + (kWarmJumpAt - 2) * kWarmPeriod + 9 * kWarmPeriod / 10;
  CHECK(w.t_ns == t_good);
  CHECK(w.p_w_i[0] == doctest::Approx(kWarmJumpAt - 1));
  CHECK(w.q_w_i[3] == doctest::Approx(1.0));
  CHECK((w.flags & CRVIOS_WARM_START_COVARIANCE_VALID) == 0);  // the fake reports none
  // The samples from the last one at or before t_good on, then the stream.
  REQUIRE(r.imu_times.size() >= 2);
  CHECK(r.imu_times[0] <= t_good);
  CHECK(r.imu_times[1] > t_good);
  CHECK(std::is_sorted(r.imu_times.begin(), r.imu_times.end()));
  // The first frame after the reset is marked warm and the poses continue:
  // x counts on from the last good state's.
  REQUIRE(r.rec.frames.size() == static_cast<size_t>(kWarmFrames));
  CHECK(r.rec.frames[kWarmJumpAt].restart == "warm");
  CHECK(r.rec.frames[kWarmJumpAt - 1].restart == "");
  REQUIRE(!r.rec.poses.empty());
  CHECK(r.rec.poses.back().p_w_i[0] == doctest::Approx(kWarmJumpAt - 1 + (kWarmFrames - kWarmJumpAt)));
}

TEST_CASE("with warm_restart off, or a fresh estimator without the extension, the reset is a cold start") {
  for (const bool setting : {false, true}) {
    const WarmResetRun r = run_with_warm_reset(setting, !setting);
    INFO("warm_restart " << setting);
    REQUIRE(r.stats.estimator_resets == 1);
    CHECK(r.stats.warm_starts == 0);
    CHECK(r.stats.cold_starts == 1);
    CHECK(r.stats.divergences[0].restart == "cold");
    CHECK_FALSE(r.warm);
    CHECK(r.rec.frames[kWarmJumpAt].restart == "cold");
    // A cold start begins its own world frame: x from 1 again.
    CHECK(r.rec.poses.back().p_w_i[0] == doctest::Approx(kWarmFrames - kWarmJumpAt));
  }
}
