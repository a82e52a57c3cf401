// `crvios run --start S --duration D` end to end on a tiny EuRoC folder: only
// the frames of the window are played, no IMU sample before its first frame,
// the summary says which window; bad values are refused with a clear error.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <optional>

#include "crvios/host/error.hpp"
#include "crvios/host/profile/profile.hpp"
#include "crvios/host/run/play_window.hpp"
#include "crvios/host/run/run.hpp"
#include "fixture.hpp"

namespace t = crvios::test;
using nlohmann::json;

namespace {

constexpr int kFrames = 20;

crvios::run::RunResult run_window(const std::string& name, crvios::run::PlayWindow window) {
  const t::TestSet set = t::make_test_set("play_window_" + name, kFrames);
  // The diverging fixture without a fault: a pose every frame.
  const json profile_json = {
      {"name", "play-window-" + name},
      {"estimator", {{"plugin", "diverging"}, {"config", json::object()}}},
      {"plugin_dirs", {CRVIOS_TEST_BROKEN_PLUGIN_DIR}},
      {"output", {{"progress", false}}}};
  const crvios::profile::Profile profile =
      crvios::profile::parse_profile_text(profile_json.dump(), "play_window.json", set.root);
  crvios::run::RunOptions options;
  options.dataset = set.root;
  options.out_dir = std::string(CRVIOS_TEST_TMP_DIR) + "/reliability/play_window_" + name;
  options.progress = false;
  options.play_window = window;
  std::filesystem::remove_all(options.out_dir);
  return crvios::run::run_profile(profile, options);
}

int64_t frame_time(int frame) { return t::kT0 + frame * t::kFramePeriod; }

std::vector<int64_t> frame_times() {
  std::vector<int64_t> out;
  for (int f = 0; f < kFrames; ++f) out.push_back(frame_time(f));
  return out;
}

}  // namespace

TEST_CASE("--start and --duration play the frames of the window and no IMU before its first frame") {
  // 0.32 s after the first frame: the first played frame is frame 7 (0.35 s).
  const auto result = run_window("middle", {0.32, 0.4});
  const json& s = result.summary;
  REQUIRE(s.contains("play_window"));
  CHECK(s["play_window"]["begin_t_ns"] == frame_time(7));
  CHECK(s["play_window"]["end_t_ns"] == frame_time(7) + 400'000'000);
  CHECK(s["play_window"]["frames"] == 9);  // frames 7 to 15
  CHECK(s["play_window"]["duration_clipped"] == false);
  CHECK(s["frames_total"] == 9);
  CHECK(s["first_t_ns"] == frame_time(7));  // the IMU sample at the first frame, none before
  CHECK(s["last_t_ns"] == frame_time(15));
  CHECK(s["imu_samples"] == 8 * 10 + 1);
  const auto poses = t::read_lines((result.out_dir / "trajectory.tum").string());
  CHECK(poses.size() == 9);
}

TEST_CASE("--start alone plays to the end; a duration past the end is clipped and said so") {
  const auto to_end = run_window("to_end", {0.5, std::nullopt});
  CHECK(to_end.summary["frames_total"] == kFrames - 10);
  CHECK(to_end.summary["play_window"]["duration_s"].is_null());
  const auto clipped = run_window("clipped", {0.5, 100.0});
  CHECK(clipped.summary["frames_total"] == kFrames - 10);
  CHECK(clipped.summary["play_window"]["duration_clipped"] == true);
}

TEST_CASE("play windows: a negative, non-finite or too late start and a non-positive duration are refused") {
  using crvios::run::resolve_play_window;
  const std::vector<int64_t> times = frame_times();
  const auto message = [&](crvios::run::PlayWindow w) -> std::string {
    try {
      resolve_play_window(times, w, "seq");
    } catch (const crvios::InputError& e) {
      return e.what();
    }
    return "";
  };
  CHECK(message({-1.0, std::nullopt}).find("--start -1: expected seconds >= 0") != std::string::npos);
  CHECK(message({std::nan(""), std::nullopt}).find("--start") != std::string::npos);
  CHECK(message({1.0, std::nullopt}).find("beyond the end of seq, whose frames span 0.95 s") != std::string::npos);
  CHECK(message({30.0, std::nullopt}).find("beyond the end") != std::string::npos);
  CHECK(message({0.0, 0.0}).find("--duration 0: expected seconds > 0") != std::string::npos);
  CHECK(message({std::nullopt, -2.0}).find("--duration -2") != std::string::npos);
  // No window at all and a zero start play everything.
  CHECK(resolve_play_window(times, {0.0, std::nullopt}, "seq").frames == kFrames);
  CHECK(message({0.9, 0.01}).empty());
  // A run refuses before it starts anything.
  CHECK_THROWS_AS(run_window("refused", {5.0, std::nullopt}), crvios::InputError);
}
