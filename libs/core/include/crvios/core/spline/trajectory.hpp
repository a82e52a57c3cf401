// A smooth body trajectory T_w_b(t) for the simulator: a uniform cubic
// B-spline on position and, for rotation, a uniform cubic B-spline through
// quaternion control points in R^4, normalized onto the unit sphere:
//   q_w_b(t) = u(t) / |u(t)|.
// Normalization is smooth away from 0 (the control quaternions are made
// sign-consistent, so |u| stays near 1), hence q(t) is C2 like u(t): the
// angular rate is continuous and the angular acceleration exists. Both are
// computed in closed form from u, u', u''.
//
// Time t is in seconds on the trajectory's own clock (0 = its first sample).
#pragma once

#include "crvios/core/spline/bspline.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace crvios::core {

/// Kinematics of the body frame b at one time.
struct BodyState {
  double t = 0;
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_w_b = Eigen::Vector3d::Zero();      ///< m/s, world frame
  Eigen::Vector3d a_w_b = Eigen::Vector3d::Zero();      ///< m/s^2, world frame
  Eigen::Vector3d omega_b = Eigen::Vector3d::Zero();    ///< rad/s, body frame
  Eigen::Vector3d alpha_b = Eigen::Vector3d::Zero();    ///< rad/s^2, body frame
};

class Trajectory {
 public:
  Trajectory() = default;
  Trajectory(UniformBSpline<3> position, UniformBSpline<4> rotation);

  /// Time span on which both splines are defined.
  double t_begin() const;
  double t_end() const;

  BodyState state(double t) const;
  Eigen::Vector3d position(double t) const { return position_.value(t); }
  Eigen::Quaterniond orientation(double t) const;

  const UniformBSpline<3>& position_spline() const { return position_; }
  const UniformBSpline<4>& rotation_spline() const { return rotation_; }

 private:
  UniformBSpline<3> position_;
  UniformBSpline<4> rotation_;
};

/// How a trajectory is fitted to sampled poses (e.g. 200 Hz Vicon ground
/// truth). The defaults were chosen on the EuRoC files: knots every 20 ms
/// (4 samples per knot) with a light second-difference penalty fit
/// V1_02_medium with 0.04 mm / 0.019 deg RMS residual (max 0.45 mm /
/// 0.18 deg) and V2_01_easy with 0.06 mm / 0.026 deg (max 1.0 mm /
/// 0.26 deg); without the penalty, isolated jitter in the Vicon solution
/// shows up as acceleration spikes of 10-30 m/s^2, and wider knots
/// (50-100 ms) fit the real gyro of V1_01_easy worse (gyro residual 0.064
/// vs 0.056 rad/s RMS).
struct FitOptions {
  double position_knot_spacing_s = 0.02;
  double rotation_knot_spacing_s = 0.02;
  double position_smoothing = 0.5;
  double rotation_smoothing = 0.5;
};

/// Residuals of a fit at the input samples.
struct FitReport {
  size_t samples = 0;
  double position_rmse_m = 0, position_max_m = 0;
  double rotation_rmse_deg = 0, rotation_max_deg = 0;
};

/// Fits a trajectory to poses at times t (seconds, increasing). Quaternions
/// may come with either sign; they are made continuous first.
Trajectory fit_trajectory(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p_w_b,
                          const std::vector<Eigen::Quaterniond>& q_w_b, const FitOptions& options = {},
                          FitReport* report = nullptr);

/// Makes a quaternion sequence sign-continuous (q_k . q_{k-1} >= 0), as
/// (w, x, y, z) vectors ready for the rotation spline.
std::vector<Eigen::Vector4d> continuous_quaternions(const std::vector<Eigen::Quaterniond>& q);

}  // namespace crvios::core
