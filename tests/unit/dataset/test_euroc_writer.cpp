// The writer helpers: what they write, the reader reads back unchanged.
#include <doctest/doctest.h>

#include "fixture.hpp"

#include <filesystem>
#include <limits>
#include <opencv2/core/persistence.hpp>

using crvios::dataset::EurocDataset;
using crvios::dataset::Event;
namespace t = crvios::test;
namespace fs = std::filesystem;

namespace {

void check_equal(const crvios::CameraCalibration& a, const crvios::CameraCalibration& b) {
  CHECK(a.name == b.name);
  CHECK(a.width == b.width);
  CHECK(a.height == b.height);
  CHECK(a.fx == b.fx);
  CHECK(a.fy == b.fy);
  CHECK(a.cx == b.cx);
  CHECK(a.cy == b.cy);
  CHECK(a.rate_hz == b.rate_hz);
  CHECK(a.distortion == b.distortion);
  CHECK(a.distortion_coefficients == b.distortion_coefficients);
  // The rotation is re-orthonormalized on reading: equal to rounding.
  CHECK((a.T_b_c.matrix() - b.T_b_c.matrix()).cwiseAbs().maxCoeff() < 1e-15);
}

}  // namespace

TEST_CASE("calibration round trip: write sensor.yaml, read back, equal") {
  t::TestSet s = t::make_test_set("roundtrip_calib");
  crvios::Calibration cal = t::small_calibration();
  // Values that need all 17 digits, an equidistant camera, a non-identity
  // IMU extrinsic and a non-default gravity.
  cal.cameras[1].distortion = crvios::Distortion::Equidistant;
  cal.cameras[1].distortion_coefficients = {0.1 / 3, -1e-3 / 7, 2.0 / 3e5, -1.0 / 9};
  cal.cameras[0].fx = 458.654 + 1.0 / 3;
  cal.cameras[0].rate_hz = 20.0 / 3;
  cal.imu.T_b_i.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  cal.imu.T_b_i.translation() = Eigen::Vector3d(0.01, -0.02, 1.0 / 3);
  cal.imu.gyro_noise_density = 1.6968e-04 / 3;
  cal.imu.gravity_magnitude = 9.80665;
  crvios::dataset::write_calibration(s.layout, cal, false);

  const EurocDataset d = EurocDataset::open(s.root);
  const crvios::Calibration& back = d.calibration();
  REQUIRE(back.cameras.size() == 2);
  check_equal(back.cameras[0], cal.cameras[0]);
  check_equal(back.cameras[1], cal.cameras[1]);
  CHECK(back.imu.rate_hz == cal.imu.rate_hz);
  CHECK(back.imu.gyro_noise_density == cal.imu.gyro_noise_density);
  CHECK(back.imu.gyro_random_walk == cal.imu.gyro_random_walk);
  CHECK(back.imu.accel_noise_density == cal.imu.accel_noise_density);
  CHECK(back.imu.accel_random_walk == cal.imu.accel_random_walk);
  CHECK(back.imu.gravity_magnitude == cal.imu.gravity_magnitude);
  CHECK((back.imu.T_b_i.matrix() - cal.imu.T_b_i.matrix()).cwiseAbs().maxCoeff() < 1e-15);
}

TEST_CASE("the written sensor.yaml is in the EuRoC style") {
  t::TestSet s = t::make_test_set("yaml_style");
  const auto lines = t::read_lines(s.layout.cam_dir(0) + "/sensor.yaml");
  REQUIRE_FALSE(lines.empty());
  CHECK(lines[0] == "%YAML:1.0");
  const std::string text = t::read_bytes(s.layout.cam_dir(0) + "/sensor.yaml");
  CHECK(text.find("camera_model: pinhole") != std::string::npos);
  CHECK(text.find("distortion_model: radial-tangential") != std::string::npos);
  CHECK(text.find("resolution: [64, 48]") != std::string::npos);
  CHECK(text.find("T_BS:\n  cols: 4\n  rows: 4\n  data: [") != std::string::npos);
  CHECK(t::read_lines(s.layout.imu_dir() + "/sensor.yaml")[0] == "%YAML:1.0");
  CHECK(fs::is_regular_file(s.layout.mav0 + "/body.yaml"));
}

TEST_CASE("IMU rows round trip exactly; CSV headers are EuRoC's") {
  t::TestSet s = t::make_test_set("roundtrip_imu");
  CHECK(t::read_lines(s.imu_csv())[0].rfind("#timestamp [ns],w_RS_S_x [rad s^-1]", 0) == 0);
  CHECK(t::read_lines(s.cam_csv(0))[0] == "#timestamp [ns],filename");
  CHECK(t::read_lines(s.cam_csv(0))[1] == std::to_string(t::kT0) + "," + std::to_string(t::kT0) + ".png");
  EurocDataset d = EurocDataset::open(s.root);
  int k = 0;
  Event e;
  while (d.next(e)) {
    if (e.kind != Event::Kind::Imu) continue;
    const crvios::dataset::ImuSample ref = t::test_imu(k++);
    CHECK(e.imu.t_ns == ref.t_ns);
    CHECK(e.imu.gyro_i == ref.gyro_i);
    CHECK(e.imu.accel_i == ref.accel_i);
  }
  CHECK(k == s.imu);
}

TEST_CASE("ground-truth rows in the ASL columns") {
  t::TestSet s = t::make_test_set("groundtruth", 6, true);
  crvios::dataset::GroundTruthCsvWriter gt(s.layout.groundtruth_dir());
  crvios::dataset::GroundTruthSample g;
  g.t_ns = t::kT0;
  g.p_w_i = Eigen::Vector3d(0.5, 1.0 / 3, -2);
  g.q_w_i = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()));
  g.v_w_i = Eigen::Vector3d(0.1, 0.2, 0.3);
  g.bias_gyro = Eigen::Vector3d(-0.002, 0.02, 0.07);
  g.bias_accel = Eigen::Vector3d(-0.01, 0.1, 0.09);
  gt.add(g);
  gt.close();
  CHECK(gt.rows() == 1);

  const EurocDataset d = EurocDataset::open(s.root);
  REQUIRE(d.groundtruth_path().has_value());
  const auto lines = t::read_lines(*d.groundtruth_path());
  REQUIRE(lines.size() == 2);
  CHECK(lines[0].rfind("#timestamp, p_RS_R_x [m]", 0) == 0);
  std::vector<double> v;
  std::stringstream row(lines[1]);
  for (std::string f; std::getline(row, f, ',');) v.push_back(std::stod(f));
  REQUIRE(v.size() == 17);
  CHECK(static_cast<int64_t>(std::stoll(lines[1].substr(0, lines[1].find(',')))) == t::kT0);
  CHECK(v[2] == g.p_w_i.y());
  CHECK(v[4] == g.q_w_i.w());  // q w x y z
  CHECK(v[7] == g.q_w_i.z());
  CHECK(v[10] == g.v_w_i.z());
  CHECK(v[11] == g.bias_gyro.x());
  CHECK(v[16] == g.bias_accel.z());
}

TEST_CASE("writer errors name the path") {
  const std::string file = std::string(CRVIOS_TEST_TMP_DIR) + "/dataset/a_file";
  fs::create_directories(std::string(CRVIOS_TEST_TMP_DIR) + "/dataset");
  t::write_bytes(file, "x");
  // A folder cannot be made under a plain file.
  CHECK(t::input_error([&] { crvios::dataset::create_euroc_layout(file + "/seq"); }).find(file) != std::string::npos);
  CHECK(t::input_error([&] { crvios::dataset::ImuCsvWriter bad(file + "/imu0"); }).find("a_file/imu0") !=
        std::string::npos);
}

TEST_CASE("written sensor.yaml reads in OpenCV's FileStorage too") {
  t::TestSet s = t::make_test_set("filestorage");
  const crvios::Calibration cal = t::small_calibration();
  cv::FileStorage fs_cam(s.layout.cam_dir(1) + "/sensor.yaml", cv::FileStorage::READ);
  REQUIRE(fs_cam.isOpened());
  std::vector<double> intrinsics, data;
  fs_cam["intrinsics"] >> intrinsics;
  fs_cam["T_BS"]["data"] >> data;
  REQUIRE(intrinsics.size() == 4);
  CHECK(intrinsics[2] == cal.cameras[1].cx);
  REQUIRE(data.size() == 16);
  CHECK(data[7] == cal.cameras[1].T_b_c.translation().y());
  CHECK(static_cast<std::string>(fs_cam["distortion_model"]) == "radial-tangential");
  cv::FileStorage fs_imu(s.layout.imu_dir() + "/sensor.yaml", cv::FileStorage::READ);
  REQUIRE(fs_imu.isOpened());
  CHECK(static_cast<double>(fs_imu["accelerometer_random_walk"]) == cal.imu.accel_random_walk);
}

TEST_CASE("writers refuse non-finite values") {
  t::TestSet s = t::make_test_set("nonfinite");
  crvios::dataset::ImuCsvWriter imu(s.layout.imu_dir());
  crvios::dataset::ImuSample bad = t::test_imu(0);
  bad.accel_i.y() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(imu.add(bad), std::invalid_argument);
  CHECK(imu.rows() == 0);
  crvios::CameraCalibration cam = t::small_calibration().cameras[0];
  cam.fx = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(crvios::dataset::write_camera_yaml(s.layout.cam_dir(0) + "/sensor.yaml", cam), std::invalid_argument);
}

TEST_CASE("a calibration folder without data reads with read_euroc_calibration") {
  const std::string root = std::string(CRVIOS_TEST_TMP_DIR) + "/dataset/calib_only";
  fs::remove_all(root);
  const auto layout = crvios::dataset::create_euroc_layout(root, 2, false);
  crvios::Calibration cal = crvios::Calibration::euroc();
  cal.cameras[0].distortion = crvios::Distortion::None;
  cal.cameras[0].distortion_coefficients.clear();
  crvios::dataset::write_calibration(layout, cal, false);
  const crvios::Calibration back = crvios::dataset::read_euroc_calibration(layout.mav0);
  REQUIRE(back.cameras.size() == 2);
  CHECK(back.cameras[0].distortion == crvios::Distortion::None);
  CHECK(back.cameras[0].distortion_coefficients.empty());
  check_equal(back.cameras[1], cal.cameras[1]);
  CHECK(crvios::dataset::read_euroc_calibration(root, 1).cameras.size() == 1);
  CHECK(t::input_error([&] { EurocDataset::open(root); }).find("cam0/data.csv") != std::string::npos);
}
