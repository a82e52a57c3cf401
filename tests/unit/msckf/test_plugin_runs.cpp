// The msckf plugin end to end, through the host (`crvios run`'s code path):
// on a short sequence rendered here by the host's simulator, scored against
// its ground truth, and on the real EuRoC frames of V1_01_micro (skipped,
// visibly, when ../shared is absent).
#include <crvios/host/profile/profile.hpp>
#include <crvios/host/run/run.hpp>
#include <crvios/host/sim/simulator.hpp>

#include <Eigen/Geometry>
#include <doctest/doctest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

// The baseline profile (profiles/msckf.json) without the progress line.
const char* kProfile = R"({
  "name": "msckf-test",
  "estimator": {"plugin": "msckf", "params": {"frontend.max_features": 150, "backend.max_iterations": 10,
                                                "backend.window_size": 20}, "config": {}},
  "policies": [],
  "player": {"mode": "offline"},
  "output": {"progress": false}
})";

struct Pose {
  double t;
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};

std::vector<Pose> read_tum(const fs::path& file) {
  std::vector<Pose> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    Pose p;
    double qx, qy, qz, qw;
    if (s >> p.t >> p.p.x() >> p.p.y() >> p.p.z() >> qx >> qy >> qz >> qw) {
      p.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
      out.push_back(p);
    }
  }
  return out;
}

/// Nearest ground-truth pose within 10 ms, or nullptr.
const Pose* nearest(const std::vector<Pose>& gt, double t) {
  const auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const Pose& a, double x) { return a.t < x; });
  const Pose* best = nullptr;
  for (auto c : {it, it == gt.begin() ? it : std::prev(it)})
    if (c != gt.end() && std::abs(c->t - t) < 0.01 && (!best || std::abs(c->t - t) < std::abs(best->t - t))) best = &*c;
  return best;
}

/// Column values of frames.csv for processed frames past initialization.
std::map<std::string, std::vector<double>> read_frames(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::istringstream h(line);
    std::string c;
    while (std::getline(h, c, ',')) names.push_back(c);
  }
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(in, line)) {
    std::vector<std::string> v;
    std::istringstream s(line);
    std::string c;
    while (std::getline(s, c, ',')) v.push_back(c);
    if (v.size() < names.size()) v.resize(names.size());
    std::map<std::string, std::string> row;
    for (size_t k = 0; k < names.size(); ++k) row[names[k]] = v[k];
    if (row["outcome"] != "processed" || row["status"] == "initializing") continue;
    for (const char* key : {"t_ns", "features_tracked", "features_detected", "features_used", "frontend_ns", "backend_ns"})
      cols[key].push_back(std::stod(row[key]));
    cols["degraded"].push_back(row["status"] == "degraded" ? 1.0 : 0.0);
  }
  return cols;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

crvios::run::RunResult run_msckf(const fs::path& dataset, const fs::path& out,
                                 const std::optional<fs::path>& groundtruth = std::nullopt) {
  const crvios::profile::Profile profile = crvios::profile::parse_profile_text(kProfile, "test profile", fs::current_path());
  crvios::run::RunOptions ro;
  ro.dataset = dataset;
  ro.out_dir = out;
  ro.groundtruth = groundtruth;
  ro.progress = false;
  fs::remove_all(out);
  return crvios::run::run_profile(profile, ro);
}

}  // namespace

TEST_CASE("msckf plugin on a short rendered medium sequence: accuracy against ground truth") {
  // 7 s of the procedural "medium" motion (2 s at rest for the static
  // initializer), default noise, no image effects: about 140 stereo frames.
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "msckf_sim_medium";
  crvios::sim::SimOptions so;
  so.out_dir = (dir / "data").string();
  so.preset = crvios::sim::Preset::Medium;
  so.duration_s = 7.0;
  so.seed = 4;
  fs::remove_all(so.out_dir);
  const crvios::sim::SimSetup setup = crvios::sim::prepare_simulation(so);
  const crvios::sim::SimResult sim = crvios::sim::write_simulation(setup, so);
  REQUIRE(sim.frames > 120);

  const crvios::run::RunResult r = run_msckf(so.out_dir, dir / "run");
  const nlohmann::json& s = r.summary;
  REQUIRE(s.contains("ate_trans_rmse_m"));
  const double ate_t = s["ate_trans_rmse_m"].get<double>(), ate_r = s["ate_rot_rmse_deg"].get<double>();
  const auto frames = read_frames(r.out_dir / "frames.csv");
  MESSAGE("rendered medium, " << sim.frames << " frames: ATE posyaw " << ate_t << " m, " << ate_r << " deg over "
                              << s["ate_matched_poses"] << " poses; features/frame median "
                              << median(frames.at("features_tracked")) + median(frames.at("features_detected"))
                              << ", used/frame median " << median(frames.at("features_used")));
  CHECK(s["frames_failed"].get<int>() == 0);
  CHECK(s["ate_matched_poses"].get<int>() > 80);
  // 5 s of motion: the full-sequence bounds of the issue (0.10 m, 2 deg) are
  // for 80 s; a working filter stays within a few cm here.
  CHECK(ate_t < 0.05);
  CHECK(ate_r < 1.0);
  CHECK(median(frames.at("features_tracked")) > 100);

  // Lost track: one second of black frames (both cameras) from 4 s on. The
  // filter must fall back to IMU propagation (status degraded), never emit a
  // non-finite pose, and pick the track up again when the images return.
  std::vector<int64_t> times;
  {
    std::ifstream in(fs::path(so.out_dir) / "mav0" / "cam0" / "data.csv");
    std::string line;
    while (std::getline(in, line))
      if (!line.empty() && line[0] != '#') times.push_back(std::stoll(line.substr(0, line.find(','))));
  }
  REQUIRE(times.size() > 120);
  const int64_t black_from = times.front() + 4'000'000'000LL, black_to = black_from + 1'000'000'000LL;
  int blackened = 0;
  for (int64_t t : times) {
    if (t < black_from || t >= black_to) continue;
    for (const char* cam : {"cam0", "cam1"}) {
      const fs::path png = fs::path(so.out_dir) / "mav0" / cam / "data" / (std::to_string(t) + ".png");
      REQUIRE(fs::exists(png));
      const cv::Mat img = cv::imread(png.string(), cv::IMREAD_GRAYSCALE);
      REQUIRE(cv::imwrite(png.string(), cv::Mat::zeros(img.size(), CV_8UC1)));
    }
    ++blackened;
  }
  REQUIRE(blackened >= 19);
  const crvios::run::RunResult rb = run_msckf(so.out_dir, dir / "run_blackout");
  const auto fb = read_frames(rb.out_dir / "frames.csv");
  const std::vector<Pose> est = read_tum(rb.out_dir / "trajectory.tum");
  bool finite = !est.empty();
  for (const Pose& p : est) finite = finite && p.p.allFinite() && p.q.coeffs().allFinite();
  int degraded_inside = 0, inside = 0, ok_after = 0;
  for (size_t k = 0; k < fb.at("t_ns").size(); ++k) {
    const auto t = static_cast<int64_t>(fb.at("t_ns")[k]);
    if (t >= black_from + 100'000'000LL && t < black_to) {
      ++inside;
      degraded_inside += fb.at("degraded")[k] > 0 ? 1 : 0;
    }
    if (t >= black_to + 1'000'000'000LL && fb.at("degraded")[k] == 0) ++ok_after;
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
  const std::vector<Pose> est = read_tum(r.out_dir / "trajectory.tum");
  const std::vector<Pose> gt = read_tum(gt_file);
  // The 4.7 s of V1_01_micro are the start of V1_01_easy: the MAV stands
  // still (ground truth moves by < 3 mm). The filter initializes after its
  // static window, then must hold position and attitude.
  REQUIRE(est.size() >= 30);
  const Pose* g0 = nearest(gt, est.front().t);
  const Pose* g1 = nearest(gt, est.back().t);
  REQUIRE(g0 != nullptr);
  REQUIRE(g1 != nullptr);
  const double drift = ((est.back().p - est.front().p) - (g1->p - g0->p)).norm();
  // Attitude: the world frames share gravity but not yaw, so compare the
  // gravity direction seen in the body frame.
  double worst_tilt_deg = 0.0;
  for (const Pose& e : est) {
    const Pose* g = nearest(gt, e.t);
    if (!g) continue;
    const Eigen::Vector3d up_e = e.q.conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_g = g->q.conjugate() * Eigen::Vector3d::UnitZ();
    worst_tilt_deg = std::max(worst_tilt_deg, std::acos(std::min(1.0, up_e.dot(up_g))) * 180.0 / M_PI);
  }
  // Rotation drift: the estimated attitude change over the run against the
  // true one (independent of how the two world frames are tilted).
  const Eigen::Quaterniond dq_e = est.front().q.conjugate() * est.back().q, dq_g = g0->q.conjugate() * g1->q;
  const double rot_drift_deg = dq_e.angularDistance(dq_g) * 180.0 / M_PI;
  const auto frames = read_frames(r.out_dir / "frames.csv");
  MESSAGE("V1_01_micro: " << est.size() << " poses over " << est.back().t - est.front().t << " s, drift " << drift
                          << " m, rotation drift " << rot_drift_deg << " deg, worst tilt error " << worst_tilt_deg
                          << " deg, features/frame median "
                          << median(frames.at("features_tracked")) + median(frames.at("features_detected"))
                          << " (tracked " << median(frames.at("features_tracked")) << ")");
  CHECK(drift < 0.03);
  CHECK(rot_drift_deg < 0.5);
  // The absolute tilt also carries the accelerometer bias the static
  // initializer cannot tell from gravity (0.14 m/s^2 is ~0.8 deg; that is the
  // size of the V1_02 ground-truth bias) and any tilt of the Vicon frame
  // against gravity: measured 2.9 deg here; a wrong gravity direction would be
  // tens of degrees.
  CHECK(worst_tilt_deg < 5.0);
  CHECK(median(frames.at("features_tracked")) > 80);
}
