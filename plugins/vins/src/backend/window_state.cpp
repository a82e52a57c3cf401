#include "window_state.hpp"

#include <crvios/optimization/state_blocks.hpp>

namespace crvios::vins::backend {

common::NavState Slot::nav_state() const {
  return optimization::nav_state_from_blocks(t_ns, pose.data(), speed_bias.data());
}

void Slot::set_nav_state(const common::NavState& s) {
  optimization::nav_state_to_blocks(s, pose.data(), speed_bias.data());
}

optimization::ImuBias Slot::bias() const { return optimization::bias_from_speed_bias(speed_bias.data()); }

Eigen::Isometry3d Slot::T_w_i() const { return optimization::pose_to_isometry(pose.data()); }

void move_slot(Slot& to, Slot& from) {
  to.t_ns = from.t_ns;
  to.pose = from.pose;
  to.speed_bias = from.speed_bias;
  to.imu = std::move(from.imu);
}

std::vector<Eigen::Isometry3d> camera_poses(const std::vector<Slot>& slots, int count, const Eigen::Isometry3d& T_i_c) {
  std::vector<Eigen::Isometry3d> out;
  out.reserve(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) out.push_back(slots[static_cast<size_t>(k)].T_w_i() * T_i_c);
  return out;
}

}  // namespace crvios::vins::backend
