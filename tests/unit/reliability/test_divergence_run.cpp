// Divergence detection end to end: the diverging fixture's NaN pose, 1 km
// jump, 500 m/s and blown-up covariance on a chosen frame, through
// run_profile on a tiny EuRoC folder; the stop and the reset policies.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include "crvios/host/profile/profile.hpp"
#include "crvios/host/run/run.hpp"
#include "fixture.hpp"

namespace t = crvios::test;
using nlohmann::json;

namespace {

constexpr int kFrames = 20;
constexpr int kFaultFrame = 6;

crvios::run::RunResult run_diverging(const std::string& name, const std::string& fault, const std::string& action,
                                     int max_resets = 10) {
  const t::TestSet set = t::make_test_set("diverging_" + name, kFrames);
  const json profile_json = {
      {"name", "diverging-" + name},
      {"estimator", {{"plugin", "diverging"}, {"config", {{"fault_frame", kFaultFrame}, {"fault", fault}}}}},
      {"plugin_dirs", {CRVIOS_TEST_BROKEN_PLUGIN_DIR}},
      {"divergence", {{"action", action}, {"max_resets", max_resets}}},
      {"output", {{"progress", false}}}};
  const crvios::profile::Profile profile =
      crvios::profile::parse_profile_text(profile_json.dump(), "diverging.json", set.root);
  crvios::run::RunOptions options;
  options.dataset = set.root;
  options.out_dir = std::string(CRVIOS_TEST_TMP_DIR) + "/reliability/run_" + name;
  options.progress = false;
  std::filesystem::remove_all(options.out_dir);
  return crvios::run::run_profile(profile, options);
}

json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

int64_t frame_time(int frame) { return t::kT0 + frame * t::kFramePeriod; }

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("a NaN pose on frame N: the run is marked diverged at that frame's time and stops there") {
  const auto result = run_diverging("nan_stop", "nan", "stop");
  const json summary = read_json(result.out_dir / "summary.json");
  CHECK(summary["diverged"] == true);
  CHECK(summary["complete"] == false);
  CHECK(summary["status"] == "stopped_diverged");
  CHECK(summary["divergence"]["t_ns"] == frame_time(kFaultFrame));
  CHECK(summary["divergence"]["frame_index"] == kFaultFrame);
  CHECK(summary["divergence"]["criterion"] == "non_finite");
  CHECK(contains(summary["divergence"]["reason"], "non-finite position p_w_i"));
  CHECK(summary["divergence"]["action"] == "stop");
  CHECK(summary["estimator_resets"] == 0);
  // The diverged frame is logged, nothing after it is played; its pose is no
  // estimate and is not in the trajectory.
  CHECK(summary["frames_total"] == kFaultFrame + 1);
  CHECK(summary["poses_written"] == kFaultFrame);
  const auto rows = t::read_lines((result.out_dir / "frames.csv").string());
  REQUIRE(rows.size() == kFaultFrame + 2);
  CHECK(contains(rows.back(), std::to_string(frame_time(kFaultFrame)) + "," + std::to_string(kFaultFrame)));
  CHECK(contains(rows.back(), "diverged (non_finite"));
  CHECK(contains(rows.back(), "run stopped"));
  const auto log = t::read_lines((result.out_dir / "log.txt").string());
  REQUIRE(!log.empty());
  CHECK(contains(log.back(), "t_ns=" + std::to_string(frame_time(kFaultFrame))));
  CHECK(t::read_lines((result.out_dir / "trajectory.tum").string()).size() == kFaultFrame);
}

TEST_CASE("a 1 km jump with the reset policy: the run continues on fresh instances and counts the resets") {
  const auto result = run_diverging("jump_reset", "jump", "reset");
  const json summary = read_json(result.out_dir / "summary.json");
  CHECK(summary["diverged"] == true);
  CHECK(summary["complete"] == true);
  CHECK(summary["status"] == "completed");
  CHECK(summary["divergence"]["t_ns"] == frame_time(kFaultFrame));
  CHECK(summary["divergence"]["criterion"] == "position_jump");
  CHECK(summary["divergence"]["action"] == "reset");
  // Each fresh instance faults on its own 7th frame: frames 6, 13 (its
  // frames 0..6 are 7..13) and none after 19.
  CHECK(summary["estimator_resets"] == 2);
  CHECK(summary["divergence_count"] == 2);
  REQUIRE(summary["divergences"].size() == 2);
  CHECK(summary["divergences"][1]["t_ns"] == frame_time(2 * kFaultFrame + 1));
  CHECK(summary["frames_total"] == kFrames);
  CHECK(summary["frames_processed"] == kFrames);
  CHECK(summary["poses_written"] == kFrames - 2);
  const auto rows = t::read_lines((result.out_dir / "frames.csv").string());
  REQUIRE(rows.size() == kFrames + 1);
  CHECK(contains(rows[kFaultFrame + 1], "estimator reset (1)"));
  CHECK(contains(rows[2 * kFaultFrame + 2], "estimator reset (2)"));
}

TEST_CASE("an estimator that re-initializes and goes on in a new world frame has not diverged") {
  const auto result = run_diverging("reinit", "reinit", "stop");
  const json summary = read_json(result.out_dir / "summary.json");
  CHECK(summary["diverged"] == false);
  CHECK(summary["complete"] == true);
  CHECK(summary["poses_written"] == kFrames - 1);
}

TEST_CASE("max_resets: the divergence after the last allowed reset stops the run") {
  const auto result = run_diverging("jump_max_resets", "jump", "reset", 1);
  const json summary = read_json(result.out_dir / "summary.json");
  CHECK(summary["estimator_resets"] == 1);
  CHECK(summary["status"] == "stopped_diverged");
  CHECK(summary["frames_total"] == 2 * kFaultFrame + 2);
}

TEST_CASE("speed and covariance blow-up are divergences too") {
  const json speed = read_json(run_diverging("speed", "speed", "stop").out_dir / "summary.json");
  CHECK(speed["divergence"]["criterion"] == "speed");
  CHECK(contains(speed["divergence"]["reason"], "500 m/s > 50 m/s"));
  const json cov = read_json(run_diverging("covariance", "covariance", "stop").out_dir / "summary.json");
  CHECK(cov["divergence"]["criterion"] == "covariance");
  CHECK(contains(cov["divergence"]["reason"], "position sigma 10000 m > 100 m"));
  CHECK(cov["divergence"]["t_ns"] == frame_time(kFaultFrame));
}
