// The window's states as the optimizer sees them: a fixed array of slots
// whose parameter blocks never move in memory (a marginalization prior
// refers to blocks by address; when the window slides, values are copied
// one slot down and the prior's addresses are mapped the same way).
#pragma once

#include <crvios/common/imu/nav_state.hpp>
#include <crvios/optimization/imu_preintegration.hpp>

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace crvios::vins::backend {

struct Slot {
  int64_t t_ns = 0;
  std::array<double, 7> pose{0, 0, 0, 0, 0, 0, 1};  ///< [p_w_i, q_w_i xyzw]
  std::array<double, 9> speed_bias{};               ///< [v_w_i, b_g, b_a]
  /// IMU from the previous slot to this one; null for slot 0 (or no IMU).
  std::shared_ptr<optimization::ImuPreintegration> imu;

  common::NavState nav_state() const;
  void set_nav_state(const common::NavState& s);
  optimization::ImuBias bias() const;
  Eigen::Isometry3d T_w_i() const;
};

/// Copies the values of `from` into `to` (t_ns, states and the IMU link).
void move_slot(Slot& to, Slot& from);

/// The pose block of a slot in the world frame, camera: T_w_i * T_i_c.
std::vector<Eigen::Isometry3d> camera_poses(const std::vector<Slot>& slots, int count, const Eigen::Isometry3d& T_i_c);

}  // namespace crvios::vins::backend
