// Alignment of an estimated trajectory to ground truth, as
// rpg_trajectory_evaluation (Zhang & Scaramuzza, IROS 2018) does it:
// a transform S = (s, R, t) applied to the estimate, p' = s R p + t,
// R' = R R_est, found by least squares over the matched positions.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace crvios::eval {

enum class Alignment {
  PosYaw,  ///< 4-DoF: translation + rotation about gravity (z), for VIO
  SE3,     ///< 6-DoF, Umeyama without scale
  Sim3,    ///< 7-DoF, Umeyama with scale, for monocular VO
  None,    ///< identity
};

/// "posyaw", "se3", "sim3", "none".
std::string to_string(Alignment alignment);
/// Inverse of to_string (case-sensitive); throws InputError on other text.
Alignment parse_alignment(const std::string& text);

struct SimilarityTransform {
  double s = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return s * (R * p) + t; }
};

/// Finds S minimizing sum ||p_gt[i] - (s R p_est[i] + t)||^2 within the
/// alignment's degrees of freedom (Umeyama 1991 for se3/sim3; for posyaw the
/// closed-form yaw of rpg's align_posyaw). Needs >= 3 points for se3/sim3 and
/// >= 2 for posyaw (>= 1 for none). Throws InputError when there are too few
/// points or they are degenerate (all coincident).
SimilarityTransform align_positions(const std::vector<Eigen::Vector3d>& p_gt,
                                    const std::vector<Eigen::Vector3d>& p_est, Alignment alignment);

}  // namespace crvios::eval
