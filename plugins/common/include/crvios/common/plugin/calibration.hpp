// The ABI calibration as estimator code uses it: cameras as CameraModel,
// extrinsics as Isometry3d, and the IMU calibration checked once, with
// errors that name the plugin.
#pragma once

#include <crvios/core/camera/camera_model.hpp>
#include <crvios/common/imu/propagation.hpp>
#include <crvios/types.h>

#include <Eigen/Geometry>
#include <optional>
#include <string>

namespace crvios::common::plugin {

using core::CameraModel;

/// Which cameras an estimator uses.
enum class Cameras {
  Mono,          ///< camera 0 only; further cameras in the calibration and in frames are ignored
  Stereo,        ///< cameras 0 and 1; a calibration or a frame without camera 1 is refused
  MonoOrStereo,  ///< stereo when the calibration has two cameras, else mono
};

/// The cameras an estimator works with and where they sit on the IMU.
struct Rig {
  CameraModel cam0;
  std::optional<CameraModel> cam1;  ///< set in stereo only
  Eigen::Isometry3d T_i_c0 = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_i_c1 = Eigen::Isometry3d::Identity();  ///< = T_i_c0 in mono
  bool stereo() const { return cam1.has_value(); }
  /// Maps points from camera 0 to camera 1 (identity in mono).
  Eigen::Isometry3d T_c1_c0() const { return T_i_c1.inverse() * T_i_c0; }
};

/// A row-major 4x4 rigid transform of the ABI; the rotation is
/// re-orthonormalized (calibration files carry 6 to 9 digits).
Eigen::Isometry3d isometry_from_row_major(const double (&m)[16]);

/// Builds the rig; throws sdk::ConfigError "<who>: ..." for too few cameras
/// or an invalid camera.
Rig rig_from_abi(const crvios_calibration& calibration, Cameras cameras, const std::string& who);

/// Throws sdk::ConfigError "<who>: ..." unless the noise densities and random
/// walks are positive and gravity lies in (5, 15) m/s^2.
void check_imu_calibration(const crvios_imu_calibration& imu, const std::string& who);

/// One ABI IMU sample as the shared IMU code takes it.
ImuMeasurement imu_from_abi(const crvios_imu_sample& sample);

}  // namespace crvios::common::plugin
