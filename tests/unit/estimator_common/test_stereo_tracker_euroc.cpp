// The stereo tracker on the real EuRoC frames of V1_01_micro (95 stereo
// pairs, gyro from imu0): features per frame, stereo matches, track lengths
// and front-end CPU time. Skips visibly without the shared data.
#include <doctest/doctest.h>

#include <crvios/common/frontend/stereo_tracker.hpp>
#include <crvios/core/stats/percentile.hpp>
#include <crvios/host/calibration.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

using namespace crvios::common;
using crvios::core::CameraModel;
using crvios::core::percentile;
namespace fs = std::filesystem;

namespace {

struct Row {
  int64_t t_ns;
  std::vector<std::string> fields;
};

// EuRoC csv: '#' header line, then "t_ns,field,...".
std::vector<Row> read_csv(const fs::path& file) {
  std::ifstream in(file);
  REQUIRE_MESSAGE(in.good(), "cannot open ", file.string());
  std::vector<Row> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line.back() == '\r') line.pop_back();
    std::stringstream ss(line);
    std::string item;
    Row r{};
    std::getline(ss, item, ',');
    r.t_ns = std::stoll(item);
    while (std::getline(ss, item, ',')) r.fields.push_back(item);
    rows.push_back(r);
  }
  return rows;
}

// Orientation of the IMU at t1 in the IMU frame at t0 by integrating the
// gyro (midpoint on each sample interval, clipped to [t0, t1]).
Eigen::Matrix3d integrate_gyro(const std::vector<std::pair<int64_t, Eigen::Vector3d>>& imu, int64_t t0, int64_t t1) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (size_t k = 0; k + 1 < imu.size(); ++k) {
    const int64_t a = std::max(imu[k].first, t0), b = std::min(imu[k + 1].first, t1);
    if (b <= a) continue;
    const Eigen::Vector3d w = 0.5 * (imu[k].second + imu[k + 1].second);
    const double dt = static_cast<double>(b - a) * 1e-9;
    const Eigen::Vector3d phi = w * dt;
    if (phi.norm() > 0) q = q * Eigen::Quaterniond(Eigen::AngleAxisd(phi.norm(), phi.normalized()));
  }
  return q.normalized().toRotationMatrix();
}

}  // namespace

TEST_CASE("stereo tracker on the real EuRoC V1_01 frames") {
  const fs::path root = fs::path(CRVIOS_SHARED_DATA_DIR) / "euroc" / "V1_01_micro" / "mav0";
  if (!fs::exists(root / "cam0" / "data.csv")) {
    MESSAGE("SKIPPED: ", root.string(), " is absent");
    return;
  }
  const crvios::Calibration calib = crvios::Calibration::euroc();
  const crvios_calibration abi = calib.to_abi();
  const CameraModel cam0 = CameraModel::from_abi(abi.cameras[0]);
  const CameraModel cam1 = CameraModel::from_abi(abi.cameras[1]);
  const Eigen::Isometry3d T_i_c0 = calib.T_i_c(0), T_i_c1 = calib.T_i_c(1);
  const Eigen::Isometry3d T_c1_c0 = T_i_c1.inverse() * T_i_c0;

  // The two cameras' lists differ by a few frames: pair them by timestamp.
  const std::vector<Row> all_left = read_csv(root / "cam0" / "data.csv");
  std::map<int64_t, std::string> right_by_t;
  for (const Row& r : read_csv(root / "cam1" / "data.csv")) right_by_t[r.t_ns] = r.fields.at(0);
  std::vector<Row> left, right;
  for (const Row& l : all_left) {
    auto it = right_by_t.find(l.t_ns);
    if (it == right_by_t.end()) continue;
    left.push_back(l);
    right.push_back(Row{l.t_ns, {it->second}});
  }
  REQUIRE(left.size() >= 80);
  std::vector<std::pair<int64_t, Eigen::Vector3d>> imu;
  for (const Row& r : read_csv(root / "imu0" / "data.csv")) {
    REQUIRE(r.fields.size() >= 3);
    imu.emplace_back(r.t_ns, Eigen::Vector3d(std::stod(r.fields[0]), std::stod(r.fields[1]), std::stod(r.fields[2])));
  }

  for (const double scale : {1.0, 0.5}) {
    TrackerParams p;
    p.image_scale = scale;
    StereoTracker tracker(cam0, cam1, T_c1_c0, p);
    std::vector<double> features, stereo, tracked, median_len, cpu_ms;
    std::map<uint64_t, int> final_length;  // per track: its length when last seen
    double worst_epipolar_px = 0.0;
    int64_t t_prev = 0;
    for (size_t k = 0; k < left.size(); ++k) {
      REQUIRE(left[k].t_ns == right[k].t_ns);
      const cv::Mat img0 = cv::imread((root / "cam0" / "data" / left[k].fields.at(0)).string(), cv::IMREAD_GRAYSCALE);
      const cv::Mat img1 = cv::imread((root / "cam1" / "data" / right[k].fields.at(0)).string(), cv::IMREAD_GRAYSCALE);
      REQUIRE(!img0.empty());
      REQUIRE(!img1.empty());
      Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
      if (k > 0) {
        const Eigen::Matrix3d R_i = integrate_gyro(imu, t_prev, left[k].t_ns);
        R = T_i_c0.linear().transpose() * R_i * T_i_c0.linear();
      }
      t_prev = left[k].t_ns;
      const auto& feats = tracker.process(left[k].t_ns, img0, img1, R);
      const TrackerStats& st = tracker.stats();
      CHECK(static_cast<int>(feats.size()) <= p.max_features);
      std::vector<double> lens;
      for (const FeatureObservation& f : feats) {
        lens.push_back(f.track_length);
        final_length[f.id] = f.track_length;
        if (f.stereo) {
          // Distance of the right point to the epipolar line of the left one.
          const Eigen::Matrix3d Rr = T_c1_c0.linear();
          const Eigen::Vector3d t = T_c1_c0.translation();
          const Eigen::Vector3d l = t.cross(Rr * Eigen::Vector3d(f.n0.x(), f.n0.y(), 1.0));
          const double d = std::abs(l.dot(Eigen::Vector3d(f.n1.x(), f.n1.y(), 1.0))) / std::hypot(l.x(), l.y());
          worst_epipolar_px = std::max(worst_epipolar_px, d * cam0.focal() * scale);
        }
      }
      features.push_back(static_cast<double>(feats.size()));
      stereo.push_back(st.stereo_matched);
      if (k > 0) tracked.push_back(st.tracked);
      median_len.push_back(percentile(lens, 0.5));
      if (k > 0) cpu_ms.push_back(static_cast<double>(st.cpu_ns) * 1e-6);
    }
    std::vector<double> lengths;
    for (const auto& [id, len] : final_length) lengths.push_back(len);
    MESSAGE("EuRoC V1_01_micro, image_scale ", scale, ", ", left.size(), " stereo frames: features/frame median ",
            percentile(features, 0.5), " (min ", percentile(features, 0.0), "), tracked from previous median ",
            percentile(tracked, 0.5), ", stereo matched median ", percentile(stereo, 0.5),
            ", median track length in a frame (median over frames) ", percentile(median_len, 0.5),
            ", completed+live tracks ", lengths.size(), " with length median ", percentile(lengths, 0.5),
            " p90 ", percentile(lengths, 0.9), "; front-end CPU ms/frame median ", percentile(cpu_ms, 0.5),
            " p95 ", percentile(cpu_ms, 0.95), "; worst epipolar ", worst_epipolar_px, " px");
    CHECK(worst_epipolar_px < p.stereo_epipolar_threshold_px * 1.05);
    // Floors well below what this scene gives (about 150 features at full
    // resolution, 125 at half), so that only a real regression trips them.
    const double floor = scale == 1.0 ? 120 : 90;
    CHECK(percentile(features, 0.5) >= floor);
    CHECK(percentile(stereo, 0.5) >= floor);
    CHECK(percentile(tracked, 0.5) >= floor - 20);
    CHECK(percentile(median_len, 0.5) >= 5);
    CHECK(percentile(lengths, 0.5) >= 5);
  }
}
