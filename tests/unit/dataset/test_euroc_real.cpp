// The reader on real EuRoC data: V1_01_micro (95 stereo frames of V1_01_easy
// with the complete IMU file). Skips visibly when the shared data is absent.
#include <doctest/doctest.h>

#include "crvios/host/dataset/euroc.hpp"

#include <chrono>
#include <filesystem>

using crvios::dataset::EurocDataset;
using crvios::dataset::Event;

namespace {

const std::string kMicro = std::string(CRVIOS_SHARED_DATA_DIR) + "/euroc/V1_01_micro";

bool have_micro() {
  if (std::filesystem::is_directory(kMicro + "/mav0")) return true;
  MESSAGE("SKIPPED: " << kMicro << " is absent; real-data dataset tests not run");
  return false;
}

void check_same_transform(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  CHECK((a.matrix() - b.matrix()).cwiseAbs().maxCoeff() < 1e-12);
}

}  // namespace

TEST_CASE("V1_01_micro: calibration equals the published EuRoC values") {
  if (!have_micro()) return;
  const EurocDataset d = EurocDataset::open(kMicro);
  const crvios::Calibration& c = d.calibration();
  const crvios::Calibration ref = crvios::Calibration::euroc();
  REQUIRE(c.cameras.size() == 2);
  for (size_t k = 0; k < 2; ++k) {
    CAPTURE(k);
    const crvios::CameraCalibration& a = c.cameras[k];
    const crvios::CameraCalibration& b = ref.cameras[k];
    CHECK(a.name == b.name);
    CHECK(a.width == 752);
    CHECK(a.height == 480);
    CHECK(a.fx == b.fx);
    CHECK(a.fy == b.fy);
    CHECK(a.cx == b.cx);
    CHECK(a.cy == b.cy);
    CHECK(a.rate_hz == 20.0);
    CHECK(a.distortion == crvios::Distortion::Radtan);
    CHECK(a.distortion_coefficients == b.distortion_coefficients);
    check_same_transform(a.T_b_c, b.T_b_c);
  }
  CHECK(c.imu.rate_hz == 200.0);
  CHECK(c.imu.gyro_noise_density == ref.imu.gyro_noise_density);
  CHECK(c.imu.gyro_random_walk == ref.imu.gyro_random_walk);
  CHECK(c.imu.accel_noise_density == ref.imu.accel_noise_density);
  CHECK(c.imu.accel_random_walk == ref.imu.accel_random_walk);
  check_same_transform(c.imu.T_b_i, Eigen::Isometry3d::Identity());
  CHECK(d.camera_rate_hz() == 20.0);
  CHECK_FALSE(d.groundtruth_path().has_value());
  // The calibration-only reader gives the same.
  const crvios::Calibration only = crvios::dataset::read_euroc_calibration(kMicro);
  REQUIRE(only.cameras.size() == 2);
  CHECK(only.cameras[1].cy == c.cameras[1].cy);
  CHECK(only.cameras[1].T_b_c.matrix() == c.cameras[1].T_b_c.matrix());
}

TEST_CASE("V1_01_micro: stereo pairing, counted skips, IMU count") {
  if (!have_micro()) return;
  const EurocDataset d = EurocDataset::open(kMicro);
  // cam0 lists 95 frames, cam1 99: its last 4 have no cam0 partner (and no PNG).
  CHECK(d.frame_count() == 95);
  CHECK(d.skips().unpaired_frames == 4);
  CHECK(d.skips().missing_images == 0);
  CHECK(d.skips().unreadable_images == 0);
  REQUIRE(d.warnings().size() == 4);
  for (const std::string& w : d.warnings()) {
    CHECK(w.find("cam1/data.csv:") != std::string::npos);
    CHECK(w.find("no cam0 frame") != std::string::npos);
  }
  CHECK(d.warnings()[0].find("cam1/data.csv:97:") != std::string::npos);
  CHECK(d.imu_count_in_file() == 29120);
  CHECK(d.frame_times_ns().front() == 1403715273262142976);
  CHECK(d.frame_times_ns().back() == 1403715277962142976);
  // Streamed IMU: the file starts with the first frame; trimmed one sample
  // past the last frame: ~4.7 s at 200 Hz.
  CHECK(d.start_ns() == 1403715273262142976);
  CHECK(d.end_ns() >= 1403715277962142976);
  CHECK(d.end_ns() < 1403715277962142976 + 5'100'000);
  CHECK(d.imu_count() >= 940);
  CHECK(d.imu_count() <= 942);
  CHECK(d.duration_s() == doctest::Approx(4.70).epsilon(0.002));
}

TEST_CASE("V1_01_micro: merged stream in time order with 752x480 images") {
  if (!have_micro()) return;
  EurocDataset d = EurocDataset::open(kMicro);
  const auto start = std::chrono::steady_clock::now();
  Event e;
  size_t frames = 0, imu = 0, n = 0;
  int64_t last_t = -1;
  bool last_was_frame = false;
  bool order_ok = true, imu_first_ok = true, images_ok = true;
  int64_t last_imu_t = -1;
  while (d.next(e)) {
    const bool is_frame = e.kind == Event::Kind::Frame;
    const int64_t t = is_frame ? e.frame.t_ns : e.imu.t_ns;
    if (t < last_t) order_ok = false;
    // An IMU sample after a frame of the same time would break "IMU first".
    if (!is_frame && last_was_frame && t == last_t) imu_first_ok = false;
    if (n == 0 && is_frame) imu_first_ok = false;  // both sensors start at the same ns
    if (is_frame) {
      if (e.frame.images.size() != 2) images_ok = false;
      for (const cv::Mat& m : e.frame.images)
        if (m.cols != 752 || m.rows != 480 || m.type() != CV_8UC1) images_ok = false;
      if (e.frame.index != frames) images_ok = false;
      ++frames;
    } else {
      last_imu_t = t;
      ++imu;
    }
    last_t = t;
    last_was_frame = is_frame;
    ++n;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  MESSAGE("streamed V1_01_micro (" << frames << " stereo frames, " << imu << " IMU) in " << seconds << " s");
  CHECK(order_ok);
  CHECK(imu_first_ok);
  CHECK(images_ok);
  CHECK(frames == 95);
  CHECK(imu == d.imu_count());
  CHECK(last_imu_t >= 1403715277962142976);
  // rewind() replays the same stream.
  d.rewind();
  REQUIRE(d.next(e));
  CHECK(e.kind == Event::Kind::Imu);
  CHECK(e.imu.t_ns == 1403715273262142976);
  CHECK(e.imu.gyro_i.x() == doctest::Approx(-0.0020943951023931952));
  CHECK(e.imu.accel_i.z() == doctest::Approx(-3.6938381666666662));
  REQUIRE(d.next(e));
  CHECK(e.kind == Event::Kind::Frame);
  CHECK(e.frame.t_ns == 1403715273262142976);
}

TEST_CASE("V1_01_micro: mono and mav0 as root") {
  if (!have_micro()) return;
  crvios::dataset::OpenOptions mono;
  mono.cameras = 1;
  const EurocDataset d = EurocDataset::open(kMicro + "/mav0", mono);
  CHECK(d.calibration().cameras.size() == 1);
  CHECK(d.frame_count() == 95);
  CHECK(d.skips().unpaired_frames == 0);
  CHECK(d.warnings().empty());
}
