// The msckf plugin end to end, through the host (`crvios run`'s code path):
// on a short sequence rendered here by the host's simulator, scored against
// its ground truth, and on the real EuRoC frames of V1_01_micro (skipped,
// visibly, when ../shared is absent).
#include <crvios/core/stats/percentile.hpp>
#include <crvios/host/eval/association.hpp>
#include <crvios/host/eval/trajectory.hpp>
#include <crvios/test_support/runs.hpp>
#include <crvios/test_support/sequences.hpp>

#include <Eigen/Geometry>
#include <doctest/doctest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using crvios::core::percentile;
using crvios::test_support::column;
using crvios::test_support::processed_after_init;

namespace {

crvios::run::RunResult run_msckf(const fs::path& dataset, const fs::path& out,
                                 const std::optional<fs::path>& groundtruth = std::nullopt) {
  return crvios::test_support::run_profile_text(crvios::test_support::kMsckfProfile, dataset, out, groundtruth);
}

/// Median of a frames.csv column over the frames processed after initialization.
double median_of(const std::vector<crvios::test_support::FrameRow>& rows, const std::string& name) {
  return percentile(column(rows, name, processed_after_init), 0.5);
}

}  // namespace

TEST_CASE("msckf plugin on a short rendered medium sequence: accuracy against ground truth") {
  // 7 s of the procedural "medium" motion (2 s at rest for the static
  // initializer), default noise, no image effects: about 140 stereo frames.
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "msckf_sim_medium";
  const fs::path data = dir / "data";
  const crvios::sim::SimResult sim = crvios::test_support::render_preset(data, crvios::sim::Preset::Medium, 7.0, 4);
  REQUIRE(sim.frames > 120);

  const crvios::run::RunResult r = run_msckf(data, dir / "run");
  const nlohmann::json& s = r.summary;
  REQUIRE(s.contains("ate_trans_rmse_m"));
  const double ate_t = s["ate_trans_rmse_m"].get<double>(), ate_r = s["ate_rot_rmse_deg"].get<double>();
  const auto frames = crvios::test_support::read_frames_csv(r.out_dir / "frames.csv");
  MESSAGE("rendered medium, " << sim.frames << " frames: ATE posyaw " << ate_t << " m, " << ate_r << " deg over "
                              << s["ate_matched_poses"] << " poses; features/frame median "
                              << median_of(frames, "features_tracked") + median_of(frames, "features_detected")
                              << ", used/frame median " << median_of(frames, "features_used"));
  CHECK(s["frames_failed"].get<int>() == 0);
  CHECK(s["ate_matched_poses"].get<int>() > 80);
  // 5 s of motion: the full-sequence bounds of the issue (0.10 m, 2 deg) are
  // for 80 s; a working filter stays within a few cm here.
  CHECK(ate_t < 0.05);
  CHECK(ate_r < 1.0);
  CHECK(median_of(frames, "features_tracked") > 100);

  // Lost track: one second of black frames (both cameras) from 4 s on. The
  // filter must fall back to IMU propagation (status degraded), never emit a
  // non-finite pose, and pick the track up again when the images return.
  std::vector<int64_t> times;
  for (const auto& png : fs::directory_iterator(data / "mav0" / "cam0" / "data"))
    times.push_back(std::stoll(png.path().stem().string()));
  std::sort(times.begin(), times.end());
  REQUIRE(times.size() > 120);
  const int64_t black_from = times.front() + 4'000'000'000LL, black_to = black_from + 1'000'000'000LL;
  int blackened = 0;
  for (int64_t t : times) {
    if (t < black_from || t >= black_to) continue;
    for (const char* cam : {"cam0", "cam1"}) {
      const fs::path png = data / "mav0" / cam / "data" / (std::to_string(t) + ".png");
      REQUIRE(fs::exists(png));
      const cv::Mat img = cv::imread(png.string(), cv::IMREAD_GRAYSCALE);
      REQUIRE(cv::imwrite(png.string(), cv::Mat::zeros(img.size(), CV_8UC1)));
    }
    ++blackened;
  }
  REQUIRE(blackened >= 19);
  const crvios::run::RunResult rb = run_msckf(data, dir / "run_blackout");
  const auto fb = crvios::test_support::read_frames_csv(rb.out_dir / "frames.csv");
  // The reader refuses a non-finite pose, so reading the whole file is the check.
  bool finite = false;
  try {
    finite = !crvios::eval::read_trajectory((rb.out_dir / "trajectory.tum").string()).empty();
  } catch (const std::exception& e) {
    MESSAGE("trajectory.tum: " << e.what());
  }
  int degraded_inside = 0, inside = 0, ok_after = 0;
  for (const auto& row : fb) {
    if (!processed_after_init(row)) continue;
    const int64_t t = std::stoll(row.at("t_ns"));
    const bool degraded = row.at("status") == "degraded";
    if (t >= black_from + 100'000'000LL && t < black_to) {
      ++inside;
      degraded_inside += degraded ? 1 : 0;
    }
    if (t >= black_to + 1'000'000'000LL && !degraded) ++ok_after;
  }
  const double ate_b = rb.summary["ate_trans_rmse_m"].get<double>();
  MESSAGE("1 s of black frames (" << blackened << " frames): degraded in " << degraded_inside << " of " << inside
                                  << ", ok frames from 1 s after: " << ok_after << ", ATE " << ate_b << " m");
  CHECK(finite);
  CHECK(rb.summary["frames_failed"].get<int>() == 0);
  CHECK(inside > 10);
  CHECK(degraded_inside == inside);
  CHECK(ok_after > 10);
  CHECK(ate_b < 0.15);
}

TEST_CASE("msckf plugin on the real EuRoC V1_01_micro frames: tracks, and does not drift while at rest") {
  const fs::path root = fs::path(CRVIOS_SHARED_DATA_DIR) / "euroc";
  const fs::path data = root / "V1_01_micro", gt_file = root / "groundtruth" / "V1_01_easy.tum";
  if (!fs::exists(data / "mav0") || !fs::exists(gt_file)) {
    MESSAGE("SKIPPED: " << data.string() << " or " << gt_file.string() << " is absent");
    return;
  }
  const crvios::run::RunResult r = run_msckf(data, fs::path(CRVIOS_TEST_TMP_DIR) / "msckf_v1_01_micro", gt_file);
  const nlohmann::json& s = r.summary;
  CHECK(s["frames_failed"].get<int>() == 0);
  CHECK(s["frames_processed"].get<int>() >= 90);
  const crvios::eval::Trajectory est = crvios::eval::read_trajectory((r.out_dir / "trajectory.tum").string());
  const crvios::eval::Trajectory gt = crvios::eval::read_trajectory(gt_file.string());
  // The 4.7 s of V1_01_micro are the start of V1_01_easy: the MAV stands
  // still (ground truth moves by < 3 mm). The filter initializes after its
  // static window, then must hold position and attitude.
  REQUIRE(est.size() >= 30);
  const std::vector<crvios::eval::Match> matches = crvios::eval::associate(gt, est);
  REQUIRE(matches.size() >= 30);
  const crvios::eval::StampedPose &e0 = est[matches.front().est], &e1 = est[matches.back().est];
  const crvios::eval::StampedPose &g0 = gt[matches.front().gt], &g1 = gt[matches.back().gt];
  const double drift = ((e1.p - e0.p) - (g1.p - g0.p)).norm();
  // Attitude: the world frames share gravity but not yaw, so compare the
  // gravity direction seen in the body frame.
  double worst_tilt_deg = 0.0;
  for (const crvios::eval::Match& m : matches) {
    const Eigen::Vector3d up_e = est[m.est].q.conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_g = gt[m.gt].q.conjugate() * Eigen::Vector3d::UnitZ();
    worst_tilt_deg = std::max(worst_tilt_deg, std::acos(std::min(1.0, up_e.dot(up_g))) * 180.0 / M_PI);
  }
  // Rotation drift: the estimated attitude change over the run against the
  // true one (independent of how the two world frames are tilted).
  const Eigen::Quaterniond dq_e = e0.q.conjugate() * e1.q, dq_g = g0.q.conjugate() * g1.q;
  const double rot_drift_deg = dq_e.angularDistance(dq_g) * 180.0 / M_PI;
  const auto frames = crvios::test_support::read_frames_csv(r.out_dir / "frames.csv");
  MESSAGE("V1_01_micro: " << est.size() << " poses over " << static_cast<double>(e1.t_ns - e0.t_ns) * 1e-9
                          << " s, drift " << drift << " m, rotation drift " << rot_drift_deg << " deg, worst tilt error "
                          << worst_tilt_deg << " deg, features/frame median "
                          << median_of(frames, "features_tracked") + median_of(frames, "features_detected")
                          << " (tracked " << median_of(frames, "features_tracked") << ")");
  CHECK(drift < 0.03);
  CHECK(rot_drift_deg < 0.5);
  // The absolute tilt also carries the accelerometer bias the static
  // initializer cannot tell from gravity (0.14 m/s^2 is ~0.8 deg; that is the
  // size of the V1_02 ground-truth bias) and any tilt of the Vicon frame
  // against gravity: measured 2.9 deg here; a wrong gravity direction would be
  // tens of degrees.
  CHECK(worst_tilt_deg < 5.0);
  CHECK(median_of(frames, "features_tracked") > 80);
}
