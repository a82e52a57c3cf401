// The okvis plugin end to end, through the host (`crvios run`'s code path),
// on a short realistic sequence rendered here, scored against its ground
// truth.
#include <crvios/test_support/runs.hpp>
#include <crvios/test_support/sequences.hpp>

#include <doctest/doctest.h>

#include <filesystem>
#include <string>

namespace fs = std::filesystem;

namespace {

// The baseline profile (profiles/okvis.json) without the progress line.
const char* kProfile = R"({
  "name": "okvis-test",
  "estimator": {"plugin": "okvis", "params": {"frontend.max_features": 200, "backend.keyframe_window": 5,
                                                "backend.imu_window": 3, "backend.max_iterations": 4}, "config": {}},
  "policies": [],
  "player": {"mode": "offline"},
  "output": {"progress": false}
})";

}  // namespace

TEST_CASE("okvis plugin on a short realistic rendered sequence: tracks with a bounded ATE") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "okvis_sim_medium";
  const fs::path data = dir / "data";
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 6.0, 4);
  REQUIRE(sim.frames > 110);
  const crvios::run::RunResult r = crvios::test_support::run_profile_text(kProfile, data, dir / "run");
  const nlohmann::json& s = r.summary;
  REQUIRE(s.contains("ate_trans_rmse_m"));
  const double ate_t = s["ate_trans_rmse_m"].get<double>(), ate_r = s["ate_rot_rmse_deg"].get<double>();
  MESSAGE("okvis, rendered medium, " << sim.frames << " frames: ATE posyaw " << ate_t << " m, " << ate_r << " deg over "
                                     << s["ate_matched_poses"] << " poses");
  CHECK(s["frames_failed"].get<int>() == 0);
  CHECK(s["estimator_resets"].get<int>() == 0);
  CHECK(s["ate_matched_poses"].get<int>() > 90);
  CHECK(ate_t < 0.03);
  CHECK(ate_r < 2.0);
}

TEST_CASE("okvis plugin with cam1 detected only in keyframes: tracks, and detects fewer keypoints") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "okvis_sim_medium_kf_stereo";
  const fs::path data = dir / "data";
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 6.0, 4);
  REQUIRE(sim.frames > 110);
  std::string every(kProfile), keyframes(kProfile);
  const std::string params = R"("backend.max_iterations": 4)";
  keyframes.replace(keyframes.find(params), params.size(), params + R"(, "okvis.stereo_every_frame": 0)");
  const crvios::run::RunResult a = crvios::test_support::run_profile_text(every, data, dir / "every");
  const crvios::run::RunResult b = crvios::test_support::run_profile_text(keyframes, data, dir / "keyframes");
  REQUIRE(b.summary.contains("ate_trans_rmse_m"));
  const double ate_t = b.summary["ate_trans_rmse_m"].get<double>();
  auto detected = [](const fs::path& run) {
    long total = 0;
    for (const auto& row : crvios::test_support::read_frames_csv(run / "frames.csv"))
      if (!row.at("features_detected").empty()) total += std::stol(row.at("features_detected"));
    return total;
  };
  const long n_every = detected(dir / "every"), n_keyframes = detected(dir / "keyframes");
  MESSAGE("okvis, cam1 in keyframes only: ATE posyaw " << ate_t << " m (every frame "
                                                       << a.summary["ate_trans_rmse_m"].get<double>() << " m); keypoints "
                                                       << n_keyframes << " against " << n_every);
  CHECK(b.summary["frames_failed"].get<int>() == 0);
  CHECK(b.summary["estimator_resets"].get<int>() == 0);
  CHECK(ate_t < 0.03);
  // cam1 is skipped in the frames that do not become keyframes: most of them.
  CHECK(n_keyframes < 0.8 * n_every);
}

TEST_CASE("okvis split by crvios.pose_first/1: solved at once it is the whole frame; its front-end's poses track") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "okvis_sim_medium_pose_first";
  const fs::path data = dir / "data";
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 6.0, 4);
  REQUIRE(sim.frames > 110);
  // No solve stopped by its CPU-time cap (sanitizer builds are slow): the
  // same iterations in both runs.
  const std::string uncapped =
      crvios::test_support::with_text_after(kProfile, R"("backend.max_iterations": 4)", R"(, "okvis.solver_time_ms": 1000)");
  const crvios::test_support::PoseFirstRuns r = crvios::test_support::run_pose_first_variants(uncapped, data, dir);
  REQUIRE(r.whole.summary["ate_matched_poses"].get<int>() > 90);
  // Offline, "late" never gives a pose first: every frame is solved before
  // its pose goes out, the same computation as without the split (equal to
  // rounding: the heap differs, and with it Eigen's summation order).
  CHECK(crvios::test_support::max_position_difference(dir / "whole" / "trajectory.tum", dir / "late" / "trajectory.tum") <
        1e-6);
  REQUIRE(r.always.summary.contains("ate_trans_rmse_m"));
  const double ate_whole = r.whole.summary["ate_trans_rmse_m"].get<double>();
  const double ate_front = r.always.summary["ate_trans_rmse_m"].get<double>();
  MESSAGE("okvis, front-end poses (motion-only step): ATE posyaw " << ate_front << " m against " << ate_whole
                                                                 << " m solved");
  CHECK(r.always.summary["frames_failed"].get<int>() == 0);
  CHECK(r.always.summary["ate_matched_poses"].get<int>() > 90);
  // Every frame's pose from the front-end alone, with the window still
  // solved after it: a visual pose, a few times the solved error at most.
  CHECK(ate_front < 0.05);
  size_t first = 0;
  for (const auto& row : crvios::test_support::read_frames_csv(dir / "always" / "frames.csv"))
    first += row.at("pose_first") == "1" ? 1 : 0;
  CHECK(first > 90);
}
