// The pose of a frame from its matches alone, before the window solve
// (crvios.pose_first/1): a motion-only Gauss-Newton step over T_w_i on the
// reprojection of landmarks held fixed, under a prior at the IMU prediction.
// Few matches (a long gap, a bare wall) then leave the pose near the
// prediction instead of a PnP pose on a handful of points.
#pragma once

#include <crvios/common/imu/nav_state.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <vector>

#include "crvios/optimization/imu_preintegration.hpp"

namespace crvios::optimization {

struct MotionOnlyOptions {
  double sigma = 1e-3;      ///< reprojection noise std on the normalized plane (pixels / focal)
  double huber = 2e-3;      ///< Huber threshold on the normalized plane
  double min_depth = 0.05;  ///< a point nearer the camera (or behind it) is left out
  int max_iterations = 6;
  /// The previous state's own uncertainty, added to the preintegration's:
  /// rotation (rad), position (m), and velocity (m/s) over the interval.
  double prior_floor_rad = 1.7e-3;
  double prior_floor_m = 0.005;
  double prior_floor_mps = 0.05;
};

/// One camera's matches: landmark positions in w and their observations on
/// the camera's normalized plane (x/z, y/z).
struct MotionOnlyMatches {
  Eigen::Isometry3d T_i_c = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> p_w;
  std::vector<Eigen::Vector2d> xy;
};

/// The prior of a pose predicted by `imu` from a state whose rotation is
/// R_w_bi: covariance of [dtheta (right, in the frame), dp (in w)] from the
/// preintegration's covariance, plus the floors of `options`.
Eigen::Matrix<double, 6, 6> motion_only_prior(const ImuPreintegration& imu, const Eigen::Matrix3d& R_w_bi,
                                              const MotionOnlyOptions& options);

/// The step from `start` (a PnP pose, or the prediction) over the matches
/// under the prior at `predicted` with covariance `prior`; the rest of the
/// state (time, velocity, biases) is `predicted`'s. None when the normal
/// equations are not positive definite or a step is not finite.
std::optional<common::NavState> motion_only_pose(const common::NavState& predicted, const Eigen::Matrix<double, 6, 6>& prior,
                                                 const Eigen::Isometry3d& T_w_i_start, const MotionOnlyMatches& matches,
                                                 const MotionOnlyOptions& options);

}  // namespace crvios::optimization
