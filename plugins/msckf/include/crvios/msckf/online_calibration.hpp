// Online calibration in the msckf state: the camera-IMU extrinsics of each
// camera and the camera-IMU time offset t_d, each a static block with its own
// prior, placed between the IMU state and the clones.
//
// Conventions. t_d maps an image stamp to the IMU clock: the image stamped
// t_cam was taken at IMU time t_cam + t_d (OpenVINS's and VINS-Mono's td;
// Kalibr's timeshift_cam_imu). A camera's extrinsic error is [dphi, dp] with
// R_i_c = R_hat * Exp(dphi) and p_i_c = p_hat + dp (in i).
//
// Observability. The four unobservable directions of VIO (global position,
// yaw about gravity) leave the extrinsics and t_d unchanged, so their rows of
// the null space are zero: the calibration columns of a measurement Jacobian
// need no projection, and a clone's augmentation Jacobian (shift_pose) maps
// the IMU's null-space direction exactly onto the clone's.
#pragma once

#include <crvios/common/imu/nav_state.hpp>
#include <crvios/common/imu/propagation.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>

namespace crvios::msckf {

struct OnlineCalibrationConfig {
  bool estimate_extrinsics = false;
  double extrinsic_rotation_std = 0.01;     ///< rad, prior std per axis
  double extrinsic_translation_std = 0.01;  ///< m, prior std per axis
  bool estimate_time_offset = false;
  double time_offset_s = 0.0;               ///< initial t_d (t_imu = t_cam + t_d)
  double time_offset_std = 0.02;            ///< s, prior std
};

/// The IMU pose dt after the state's time, to second order in dt with the
/// IMU rates held (gyro, accel: bias-corrected, in i), and its Jacobians:
/// J_imu against the 15-dim IMU error [dtheta, dp, dv, db_g, db_a] and J_dt
/// against dt, both for the pose error [dtheta, dp] of the shifted pose.
struct ShiftedPose {
  Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_w_i = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 15> J_imu = Eigen::Matrix<double, 6, 15>::Zero();
  Eigen::Matrix<double, 6, 1> J_dt = Eigen::Matrix<double, 6, 1>::Zero();
};
ShiftedPose shift_pose(const common::NavState& x, const Eigen::Vector3d& gyro_corrected,
                       const Eigen::Vector3d& accel_corrected, const Eigen::Vector3d& g_w, double dt);

/// The IMU state x integrated through the samples to t_ns (after x.t_ns),
/// with x's biases, step by step as the filter propagates: `held` is the
/// newest sample at or before x.t_ns, `samples` are sorted by time (those at
/// or before x.t_ns are skipped; past the last one it is held).
common::ImuKinematics integrate_shift(const common::NavState& x, const common::ImuMeasurement& held,
                                      const std::deque<common::ImuMeasurement>& samples, int64_t t_ns,
                                      const Eigen::Vector3d& g_w);

/// d p_c / d[dphi, dp] for p_c = R_c_i (p_i - p_i_c), the camera-frame point.
Eigen::Matrix<double, 3, 6> point_jacobian_extrinsics(const Eigen::Vector3d& p_c, const Eigen::Matrix3d& R_c_i);

/// Applies an extrinsic error correction [dphi, dp] to T_i_c.
Eigen::Isometry3d correct_extrinsics(const Eigen::Isometry3d& T_i_c, const Eigen::Matrix<double, 6, 1>& d);

}  // namespace crvios::msckf
