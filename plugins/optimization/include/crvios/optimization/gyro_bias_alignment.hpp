// Gyro bias from visual rotations and IMU preintegrations (VINS-Mono
// Sec. V-B-1), shared by the initializers: vins's monocular SfM alignment and
// the stereo dynamic initializer (dynamic_init.hpp). Frames: r any reference
// frame of the vision (vins: the SfM camera c0), b_k the IMU at frame k;
// R_r_b[k] = R_r_ck R_c_i from the vision and the extrinsic.
// preintegrations[k] (k >= 1) is the preintegration from frame k - 1 to k
// (Links::Consecutive) or from frame 0 to k (Links::FromFirst: long
// intervals, so that the noise of each visual rotation weighs less against
// the bias's drift); element 0 is unused (may be nullptr).
#pragma once

#include "crvios/optimization/imu_preintegration.hpp"

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace crvios::optimization {

enum class Links { Consecutive, FromFirst };

/// Gyro bias minimizing sum_k || Log( dR_k(b)^T R_r_b[i]^T R_r_b[k] ) ||^2,
/// i = k - 1 (Consecutive) or 0 (FromFirst),
/// with dR_k(b) = dR_k Exp(J_k (b - b_bar_k)), J_k = d_theta_d_bg: Gauss-
/// Newton with the Jacobian J_k (the small-angle step of VINS-Mono's
/// solveGyroscopeBias), at most three steps, every preintegration
/// repropagated at (b, accel 0) after each (so that J_k and dR_k are
/// those at the estimate and the next step is exact to first order).
/// Returns nullopt (and a reason) when the rotations do not observe the bias
/// (singular normal matrix) or the result is not finite; the preintegrations
/// are then wherever the last step left them.
/// Precondition: R_r_b.size() == preintegrations.size() >= 2.
std::optional<Eigen::Vector3d> estimate_gyro_bias(const std::vector<Eigen::Matrix3d>& R_r_b,
                                                  const std::vector<ImuPreintegration*>& preintegrations,
                                                  std::string& reason, Links links = Links::Consecutive);

}  // namespace crvios::optimization
