#include "window_state.hpp"

#include <crvios/optimization/pose_manifold.hpp>

namespace crvios::vins::backend {

common::NavState Slot::nav_state() const {
  common::NavState s;
  s.t_ns = t_ns;
  s.p_w_i = optimization::pose_position(pose.data());
  s.q_w_i = optimization::pose_rotation(pose.data()).normalized();
  s.v_w_i = Eigen::Map<const Eigen::Vector3d>(speed_bias.data());
  s.b_g = Eigen::Map<const Eigen::Vector3d>(speed_bias.data() + 3);
  s.b_a = Eigen::Map<const Eigen::Vector3d>(speed_bias.data() + 6);
  return s;
}

void Slot::set_nav_state(const common::NavState& s) {
  optimization::set_pose(pose.data(), s.p_w_i, s.q_w_i);
  Eigen::Map<Eigen::Vector3d>(speed_bias.data()) = s.v_w_i;
  Eigen::Map<Eigen::Vector3d>(speed_bias.data() + 3) = s.b_g;
  Eigen::Map<Eigen::Vector3d>(speed_bias.data() + 6) = s.b_a;
}

optimization::ImuBias Slot::bias() const {
  optimization::ImuBias b;
  b.gyro = Eigen::Map<const Eigen::Vector3d>(speed_bias.data() + 3);
  b.accel = Eigen::Map<const Eigen::Vector3d>(speed_bias.data() + 6);
  return b;
}

Eigen::Isometry3d Slot::T_w_i() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = optimization::pose_rotation(pose.data()).normalized().toRotationMatrix();
  T.translation() = optimization::pose_position(pose.data());
  return T;
}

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
