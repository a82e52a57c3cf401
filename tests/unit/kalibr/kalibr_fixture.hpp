// Kalibr files written from a EuRoC folder's own calibration, and the
// comparison of two calibrations.
#pragma once

#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/dataset/kalibr.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <string>
#include <vector>

namespace crvios::test {

struct KalibrFiles {
  std::string camchain;
  std::string imu;
};

/// camchain-imucam.yaml and imu.yaml of `dataset_root`'s sensor.yaml
/// calibration, written into `dir`.
inline KalibrFiles write_kalibr_from(const std::string& dataset_root, const std::string& dir,
                                     const std::vector<double>& timeshift_s = {}) {
  std::filesystem::create_directories(dir);
  const Calibration c = dataset::read_euroc_calibration(dataset_root);
  KalibrFiles f{dir + "/camchain-imucam.yaml", dir + "/imu.yaml"};
  dataset::write_kalibr_camchain(f.camchain, c, timeshift_s);
  dataset::write_kalibr_imu(f.imu, c.imu);
  return f;
}

inline double max_abs(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

/// Every field the estimators see, to `tol`.
inline void check_same_calibration(const Calibration& a, const Calibration& b, double tol) {
  REQUIRE(a.cameras.size() == b.cameras.size());
  for (size_t k = 0; k < a.cameras.size(); ++k) {
    const CameraCalibration& x = a.cameras[k];
    const CameraCalibration& y = b.cameras[k];
    INFO("camera " << k);
    CHECK(x.name == y.name);
    CHECK(x.width == y.width);
    CHECK(x.height == y.height);
    CHECK(std::abs(x.fx - y.fx) <= tol);
    CHECK(std::abs(x.fy - y.fy) <= tol);
    CHECK(std::abs(x.cx - y.cx) <= tol);
    CHECK(std::abs(x.cy - y.cy) <= tol);
    CHECK(x.distortion == y.distortion);
    REQUIRE(x.distortion_coefficients.size() == y.distortion_coefficients.size());
    for (size_t j = 0; j < x.distortion_coefficients.size(); ++j)
      CHECK(std::abs(x.distortion_coefficients[j] - y.distortion_coefficients[j]) <= tol);
    CHECK(max_abs(x.T_b_c, y.T_b_c) <= tol);
    CHECK(std::abs(x.rate_hz - y.rate_hz) <= tol);
  }
  CHECK(std::abs(a.imu.rate_hz - b.imu.rate_hz) <= tol);
  CHECK(std::abs(a.imu.gyro_noise_density - b.imu.gyro_noise_density) <= tol);
  CHECK(std::abs(a.imu.gyro_random_walk - b.imu.gyro_random_walk) <= tol);
  CHECK(std::abs(a.imu.accel_noise_density - b.imu.accel_noise_density) <= tol);
  CHECK(std::abs(a.imu.accel_random_walk - b.imu.accel_random_walk) <= tol);
  CHECK(std::abs(a.imu.gravity_magnitude - b.imu.gravity_magnitude) <= tol);
  CHECK(max_abs(a.imu.T_b_i, b.imu.T_b_i) <= tol);
}

}  // namespace crvios::test
