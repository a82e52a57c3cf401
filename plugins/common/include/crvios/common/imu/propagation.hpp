// IMU kinematics shared by the estimators: the nominal-state integration of
// a strapdown IMU between two samples, and the gyro-only rotation between
// two times used by the front-ends to predict feature motion.
//
// Frames and model: w is a gravity-aligned world frame (z up), i the IMU
// frame. The IMU measures
//   gyro  = w_i (angular rate of i, in i) + b_g + noise
//   accel = R_w_i^T (a_w - g_w) + b_a + noise        with g_w = (0, 0, -g)
// so that at rest accel reads +g upward. Measurements are taken as linear in
// time between two consecutive samples.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace crvios::common {

struct ImuMeasurement {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   ///< rad/s, in i
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  ///< m/s^2, in i
};

/// The kinematic part of an IMU state (biases kept apart: they are constant
/// over one integration step).
struct ImuKinematics {
  Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_w_i = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_w_i = Eigen::Vector3d::Zero();
};

/// Integrates the nominal state over dt seconds, with bias-corrected rates
/// w0, w1 and specific forces a0, a1 at the start and end of the step (linear
/// in between). Orientation by the exact exponential of the midpoint rate
/// (plus the second-order commutator term of a linearly varying rate);
/// velocity and position by classical RK4 on the resulting rotation.
ImuKinematics integrate_imu(const ImuKinematics& start, const Eigen::Vector3d& w0, const Eigen::Vector3d& a0,
                            const Eigen::Vector3d& w1, const Eigen::Vector3d& a1, double dt,
                            const Eigen::Vector3d& g_w);

/// Linear interpolation of two samples at time t_ns (clamped to [a, b]).
ImuMeasurement interpolate(const ImuMeasurement& a, const ImuMeasurement& b, int64_t t_ns);

/// Rotation R_i(t0)_i(t1) of the IMU between t0_ns and t1_ns from the gyro
/// samples (sorted by time) and a gyro bias. Samples are interpolated at both
/// ends; outside the samples' span the nearest sample is held. Returns
/// identity when t1_ns <= t0_ns or there are no samples.
Eigen::Quaterniond integrate_gyro(const std::vector<ImuMeasurement>& samples, int64_t t0_ns, int64_t t1_ns,
                                  const Eigen::Vector3d& bias_gyro = Eigen::Vector3d::Zero());

}  // namespace crvios::common
