// Two-point RANSAC for temporal feature matches with a known rotation (the
// gyro-integrated one), after S-MSCKF's twoPointRansac: once the current
// bearings are de-rotated into the previous camera's orientation, only the
// translation direction t (2 DoF) is unknown, and each match gives one
// linear constraint t . (f_prev x f_cur') = 0, so two matches fix t.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

namespace crvios::common {

struct TwoPointRansacOptions {
  double threshold = 0.0065;  ///< Sampson distance, normalized image units (pixels / focal)
  double confidence = 0.999;
  int max_iterations = 200;
};

struct TwoPointRansacResult {
  std::vector<uint8_t> inlier;  ///< 1 per match
  int inliers = 0;
  /// Translation direction of the previous camera to the current one in the
  /// previous camera's frame (unit, sign arbitrary); zero when the matches are
  /// explained by rotation alone (no measurable translation).
  Eigen::Vector3d t_dir = Eigen::Vector3d::Zero();
  int iterations = 0;
};

/// n_prev, n_cur: normalized undistorted (x, y) of the same features in the
/// previous and current frame. R_prev_cur: orientation of the current camera
/// in the previous one (v_prev = R * v_cur). With fewer than three matches
/// there is nothing to vote on and every match is kept.
TwoPointRansacResult two_point_ransac(const std::vector<Eigen::Vector2d>& n_prev,
                                      const std::vector<Eigen::Vector2d>& n_cur, const Eigen::Matrix3d& R_prev_cur,
                                      const TwoPointRansacOptions& options, std::mt19937& rng);

}  // namespace crvios::common
