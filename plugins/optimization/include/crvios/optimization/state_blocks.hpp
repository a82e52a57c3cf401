// The navigation state (crvios/common/imu/nav_state.hpp) in the parameter
// blocks of the optimizers: a pose block [p_w_i, q_w_i xyzw]
// (pose_manifold.hpp) and a speed-and-bias block [v_w_i, b_g, b_a]
// (imu_factor.hpp). Shared by the windows of vins and okvis.
#pragma once

#include "crvios/optimization/imu_preintegration.hpp"

#include <crvios/common/imu/nav_state.hpp>

#include <Eigen/Geometry>
#include <cstdint>

namespace crvios::optimization {

/// The state at t_ns from a pose block (7) and a speed-and-bias block (9);
/// the quaternion is normalized.
common::NavState nav_state_from_blocks(int64_t t_ns, const double* pose, const double* speed_bias);
/// Writes s into the two blocks (s.t_ns is not stored).
void nav_state_to_blocks(const common::NavState& s, double* pose, double* speed_bias);
/// The biases of a speed-and-bias block.
ImuBias bias_from_speed_bias(const double* speed_bias);
/// A pose block as T_w_i.
Eigen::Isometry3d pose_to_isometry(const double* pose);

}  // namespace crvios::optimization
