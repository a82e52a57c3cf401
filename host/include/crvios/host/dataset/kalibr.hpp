// Kalibr's calibration output, as users have it after
// kalibr_calibrate_imu_camera: camchain-imucam.yaml (cameras, camera-IMU
// extrinsics and time shift) and the IMU's imu.yaml (noise model).
//
// camchain-imucam.yaml, per camera camN: camera_model (pinhole),
// distortion_model (radtan | equidistant | none), intrinsics [fu, fv, pu, pv],
// distortion_coeffs, resolution [w, h], T_cam_imu (4 rows of 4: maps
// IMU-frame points into camN's frame, p_c = T_cam_imu * p_i), for N >= 1
// T_cn_cnm1 (cam(N-1) -> camN: p_cn = T_cn_cnm1 * p_cnm1), timeshift_cam_imu
// (seconds, t_imu = t_cam + timeshift; 0 when absent). rostopic and
// cam_overlaps are not used (the input is an ASL folder).
// camN needs T_cam_imu or T_cn_cnm1; with both, they must agree within 1e-6
// (T_cam_imu of camN against T_cn_cnm1 * T_cam_imu of cam(N-1)), and
// T_cam_imu is used.
//
// imu.yaml: accelerometer_noise_density, accelerometer_random_walk,
// gyroscope_noise_density, gyroscope_random_walk, update_rate (Hz); at the
// top level (the file given to Kalibr) or under imu0 (the imu-*.yaml Kalibr
// writes). rostopic is not used.
//
// Frames: the body frame is the IMU frame (as in EuRoC), so a camera's
// T_b_c = inverse(T_cam_imu) and T_b_i = identity.
//
// Errors throw crvios::InputError naming the file, the line when the YAML
// parser gives one, the key path ("cam1.T_cam_imu") and what was expected.
#pragma once

#include "crvios/host/calibration.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace crvios::dataset {

struct KalibrCameras {
  /// cam0 .. cam(N-1); rate_hz is 0: Kalibr does not give the frame rate
  /// (EurocDataset takes it from the frame timestamps).
  std::vector<CameraCalibration> cameras;
  /// timeshift_cam_imu of each camera in ns: t_imu = t_cam + shift.
  std::vector<int64_t> timeshift_cam_imu_ns;
  /// What a user should know about how the file was read (which transform
  /// was used when there was a choice).
  std::vector<std::string> notes;
};

/// Camera-IMU offsets beyond this are a unit mistake (ms or ns written as
/// seconds), not a clock offset.
inline constexpr double kMaxTimeshiftS = 1.0;

/// cam0 .. cam(cameras-1) of a camchain-imucam.yaml (further cameras are
/// ignored).
KalibrCameras read_kalibr_camchain(const std::string& path, int cameras);

/// The IMU noise model of a Kalibr imu.yaml; T_b_i identity, gravity the
/// ImuCalibration default.
ImuCalibration read_kalibr_imu(const std::string& path);

/// Writes `calibration` as a Kalibr camchain-imucam.yaml (T_cam_imu =
/// inverse(T_i_c), T_cn_cnm1 for cam1.., distortion radtan | equidistant |
/// none), with timeshift_s[k] for camera k (0 when not given). Numbers are
/// written so that they read back as the same doubles.
void write_kalibr_camchain(const std::string& path, const Calibration& calibration,
                           const std::vector<double>& timeshift_s = {});

/// Writes the IMU noise model as a Kalibr imu.yaml (top-level keys).
void write_kalibr_imu(const std::string& path, const ImuCalibration& imu);

}  // namespace crvios::dataset
