#include "crvios/common/plugin/calibration.hpp"

#include <crvios/sdk/plugin.hpp>

#include <exception>

namespace crvios::common::plugin {

Eigen::Isometry3d isometry_from_row_major(const double (&m)[16]) {
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = m[4 * r + c];
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(Eigen::Matrix3d(T.block<3, 3>(0, 0))).normalized().toRotationMatrix();
  out.translation() = T.block<3, 1>(0, 3);
  return out;
}

namespace {

CameraModel camera(const crvios_camera_calibration& c, const std::string& who) {
  try {
    return CameraModel::from_abi(c);
  } catch (const std::exception& e) {
    throw sdk::ConfigError(who + ": bad camera calibration: " + e.what());
  }
}

}  // namespace

Rig rig_from_abi(const crvios_calibration& calibration, Cameras cameras, const std::string& who) {
  const uint32_t n = calibration.camera_count;
  if (n < 1) throw sdk::ConfigError(who + " needs at least one camera in the calibration");
  if (cameras == Cameras::Stereo && n < 2)
    throw sdk::ConfigError(who + " is a stereo estimator: the calibration has " + std::to_string(n) +
                           " camera (a mono dataset?); it needs cameras 0 and 1");
  const bool stereo = cameras == Cameras::Stereo || (cameras == Cameras::MonoOrStereo && n >= 2);
  Rig rig{camera(calibration.cameras[0], who), std::nullopt, {}, {}};
  if (stereo) rig.cam1.emplace(camera(calibration.cameras[1], who));
  rig.T_i_c0 = isometry_from_row_major(calibration.cameras[0].T_i_c);
  rig.T_i_c1 = stereo ? isometry_from_row_major(calibration.cameras[1].T_i_c) : rig.T_i_c0;
  return rig;
}

void check_imu_calibration(const crvios_imu_calibration& imu, const std::string& who) {
  if (!(imu.gyro_noise_density > 0 && imu.accel_noise_density > 0 && imu.gyro_random_walk > 0 &&
        imu.accel_random_walk > 0 && imu.gravity_magnitude > 5 && imu.gravity_magnitude < 15))
    throw sdk::ConfigError(
        who + ": the IMU calibration needs positive noise densities and random walks and a gravity in (5, 15) m/s^2");
}

ImuMeasurement imu_from_abi(const crvios_imu_sample& s) {
  ImuMeasurement m;
  m.t_ns = s.t_ns;
  m.gyro = Eigen::Vector3d(s.gyro_i[0], s.gyro_i[1], s.gyro_i[2]);
  m.accel = Eigen::Vector3d(s.accel_i[0], s.accel_i[1], s.accel_i[2]);
  return m;
}

}  // namespace crvios::common::plugin
