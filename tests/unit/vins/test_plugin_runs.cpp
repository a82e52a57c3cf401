// The vins plugin end to end, through the host (`crvios run`'s code path):
// on a short realistic sequence rendered here (cam0 only), scored against
// its ground truth, and on the real EuRoC frames of V1_01_motion_mono
// (skipped, visibly, when ../shared is absent).
#include <crvios/host/eval/ate.hpp>
#include <crvios/host/eval/trajectory.hpp>
#include <crvios/test_support/runs.hpp>
#include <crvios/test_support/sequences.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace fs = std::filesystem;

namespace {

// The baseline profile (profiles/vins.json) without the progress line.
const char* kProfile = R"({
  "name": "vins-test",
  "estimator": {"plugin": "vins", "params": {"frontend.max_features": 150, "backend.max_iterations": 8,
                                               "backend.window_size": 10}, "config": {}},
  "policies": [],
  "player": {"mode": "offline"},
  "dataset": {"cameras": 1},
  "output": {"progress": false}
})";

/// Time of the first frame with a pose in the trajectory, seconds after the
/// first frame of the sequence.
double first_pose_after_s(const crvios::run::RunResult& r) {
  const crvios::eval::Trajectory est = crvios::eval::read_trajectory((r.out_dir / "trajectory.tum").string());
  if (est.empty()) return -1.0;
  return static_cast<double>(est.front().t_ns - r.summary["first_t_ns"].get<int64_t>()) * 1e-9;
}

/// Frames of frames.csv with status ok, and those of them with a solve
/// (iterations >= 0).
std::pair<int, int> tracked_and_solved(const fs::path& frames_csv) {
  std::ifstream in(frames_csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) header.push_back(line);
  const auto column = [&](const char* name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const size_t status = column("status"), iterations = column("iterations");
  int tracked = 0, solved = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) cells.push_back(line);
    if (cells.size() <= std::max(status, iterations) || cells[status] != "ok") continue;
    ++tracked;
    if (std::stoi(cells[iterations]) >= 0) ++solved;
  }
  return {tracked, solved};
}

}  // namespace

TEST_CASE("vins plugin on a short realistic rendered sequence: initializes and tracks") {
  // 10 s of the procedural "medium" motion (2 s at rest), realistic images
  // and IMU (the simulator's defaults), cam0 only: about 200 frames.
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "vins_sim_medium";
  const fs::path data = dir / "data";
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 10.0, 4);
  REQUIRE(sim.frames > 180);

  const crvios::run::RunResult r = crvios::test_support::run_profile_text(kProfile, data, dir / "run");
  const nlohmann::json& s = r.summary;
  REQUIRE(s.contains("ate_trans_rmse_m"));
  const double ate_t = s["ate_trans_rmse_m"].get<double>(), ate_r = s["ate_rot_rmse_deg"].get<double>();
  const double init_s = first_pose_after_s(r);
  MESSAGE("vins, rendered medium, " << sim.frames << " frames: first pose " << init_s << " s after the first frame, "
                                    << "ATE posyaw " << ate_t << " m, " << ate_r << " deg over "
                                    << s["ate_matched_poses"] << " poses");
  CHECK(s["frames_failed"].get<int>() == 0);
  CHECK(init_s > 0.0);
  CHECK(init_s < 6.0);  // motion from 2 s: initialized within 4 s of it
  CHECK(s["ate_matched_poses"].get<int>() > 100);
  // The window solves every second frame (backend.solve_interval); the
  // frames between get the IMU-propagated state, so every frame from the
  // first pose on has one.
  const size_t poses = crvios::eval::read_trajectory((r.out_dir / "trajectory.tum").string()).size();
  const double frames_after_init = static_cast<double>(sim.frames) * (1.0 - init_s / 10.0);
  CHECK(static_cast<double>(poses) > frames_after_init - 3.0);
  // Of the tracked frames, every second ran a solve (iterations >= 0).
  const auto [tracked, solved] = tracked_and_solved(r.out_dir / "frames.csv");
  MESSAGE("frames tracked " << tracked << ", solved " << solved);
  CHECK(tracked > 100);
  CHECK(std::abs(2 * solved - tracked) <= 2);
  CHECK(ate_t < 0.15);
  CHECK(ate_r < 3.0);
}

TEST_CASE("vins plugin on the real EuRoC V1_01_motion_mono frames: initializes, scale and ATE") {
  const fs::path root = fs::path(CRVIOS_SHARED_DATA_DIR) / "euroc";
  const fs::path data = root / "V1_01_motion_mono", gt_file = root / "groundtruth" / "V1_01_easy.tum";
  if (!fs::exists(data / "mav0") || !fs::exists(gt_file)) {
    MESSAGE("SKIPPED: " << data.string() << " or " << gt_file.string() << " is absent");
    return;
  }
  const crvios::run::RunResult r = crvios::test_support::run_profile_text(
      kProfile, data, fs::path(CRVIOS_TEST_TMP_DIR) / "vins_v1_01_motion_mono", gt_file);
  const nlohmann::json& s = r.summary;
  CHECK(s["frames_failed"].get<int>() == 0);
  const crvios::eval::Trajectory est = crvios::eval::read_trajectory((r.out_dir / "trajectory.tum").string());
  const crvios::eval::Trajectory gt = crvios::eval::read_trajectory(gt_file.string());
  REQUIRE(est.size() >= 20);
  const crvios::eval::AteResult sim3 = crvios::eval::compute_ate(gt, est, crvios::eval::Alignment::Sim3);
  const crvios::eval::AteResult posyaw = crvios::eval::compute_ate(gt, est, crvios::eval::Alignment::PosYaw);
  const double last_s = static_cast<double>(est.back().t_ns - s["first_t_ns"].get<int64_t>()) * 1e-9;
  MESSAGE("V1_01_motion_mono: first pose " << first_pose_after_s(r) << " s after the first frame, last " << last_s
                                           << " s, " << est.size() << " poses; sim3 scale " << sim3.scale
                                           << ", ATE posyaw " << posyaw.trans_rmse_m << " m, sim3 "
                                           << sim3.trans_rmse_m << " m");
  CHECK(last_s > 4.0);  // tracks to the end of the 4.5 s clip
  CHECK(sim3.scale > 0.9);
  CHECK(sim3.scale < 1.1);
  CHECK(posyaw.trans_rmse_m < 0.10);
}

TEST_CASE("vins split by crvios.pose_first/1: solved at once it is the whole frame; its front-end's poses track") {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "vins_sim_medium_pose_first";
  const fs::path data = dir / "data";
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 10.0, 4);
  REQUIRE(sim.frames > 180);
  // No solve stopped by its CPU-time cap (sanitizer builds are slow): the
  // same iterations in both runs.
  const std::string uncapped =
      crvios::test_support::with_text_after(kProfile, R"("backend.window_size": 10)", R"(, "vins.solver_time_ms": 1000)");
  const crvios::test_support::PoseFirstRuns r = crvios::test_support::run_pose_first_variants(uncapped, data, dir);
  REQUIRE(r.whole.summary["ate_matched_poses"].get<int>() > 100);
  // Offline, "late" solves every frame before its pose goes out: the
  // computation of whole frames (equal to rounding).
  CHECK(crvios::test_support::max_position_difference(dir / "whole" / "trajectory.tum", dir / "late" / "trajectory.tum") <
        1e-6);
  REQUIRE(r.always.summary.contains("ate_trans_rmse_m"));
  const double ate_whole = r.whole.summary["ate_trans_rmse_m"].get<double>();
  const double ate_front = r.always.summary["ate_trans_rmse_m"].get<double>();
  size_t first = 0;
  for (const auto& row : crvios::test_support::read_frames_csv(dir / "always" / "frames.csv"))
    first += row.at("pose_first") == "1" ? 1 : 0;
  MESSAGE("vins, front-end poses (motion-only step) on " << first << " solved frames: ATE posyaw " << ate_front
                                                          << " m against " << ate_whole << " m solved");
  CHECK(r.always.summary["frames_failed"].get<int>() == 0);
  CHECK(first > 50);
  CHECK(ate_front < 1.5 * ate_whole + 0.01);
}
