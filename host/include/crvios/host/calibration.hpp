// Sensor calibration of a stereo-inertial rig, in the host's C++ form, and its
// conversion to the ABI struct given to estimators.
//
// Frames: b is the body frame of the dataset (EuRoC: the IMU frame, T_b_i is
// identity there), i the IMU frame, c a camera frame. T_b_c is the EuRoC T_BS
// of a camera (p_b = T_b_c * p_c).
#pragma once

#include <crvios/crvios.h>

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace crvios {

enum class Distortion { None, Radtan, Equidistant };

struct CameraCalibration {
  std::string name;  ///< "cam0"
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Distortion distortion = Distortion::None;
  std::vector<double> distortion_coefficients;  ///< radtan: k1 k2 p1 p2 [k3]; equidistant: k1..k4
  Eigen::Isometry3d T_b_c = Eigen::Isometry3d::Identity();
  double rate_hz = 20.0;
};

struct ImuCalibration {
  double rate_hz = 200.0;
  double gyro_noise_density = 0;   ///< rad/s/sqrt(Hz)
  double gyro_random_walk = 0;     ///< rad/s^2/sqrt(Hz)
  double accel_noise_density = 0;  ///< m/s^2/sqrt(Hz)
  double accel_random_walk = 0;    ///< m/s^3/sqrt(Hz)
  double gravity_magnitude = 9.81;
  Eigen::Isometry3d T_b_i = Eigen::Isometry3d::Identity();
};

struct Calibration {
  std::vector<CameraCalibration> cameras;
  ImuCalibration imu;

  /// The EuRoC MAV VI-sensor rig (cam0, cam1, ADIS16448), as published in
  /// the dataset's sensor.yaml files; built in so that nothing outside the
  /// program is needed.
  static Calibration euroc();

  /// T_i_c of camera k: camera -> IMU.
  Eigen::Isometry3d T_i_c(size_t k) const { return imu.T_b_i.inverse() * cameras.at(k).T_b_c; }

  /// The ABI form given to estimators (T_i_c per camera, IMU noise).
  crvios_calibration to_abi() const;
};

}  // namespace crvios
