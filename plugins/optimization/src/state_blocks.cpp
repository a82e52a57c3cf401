#include "crvios/optimization/state_blocks.hpp"

#include "crvios/optimization/pose_manifold.hpp"

namespace crvios::optimization {

common::NavState nav_state_from_blocks(int64_t t_ns, const double* pose, const double* speed_bias) {
  common::NavState s;
  s.t_ns = t_ns;
  s.p_w_i = pose_position(pose);
  s.q_w_i = pose_rotation(pose).normalized();
  s.v_w_i = Eigen::Map<const Eigen::Vector3d>(speed_bias);
  s.b_g = Eigen::Map<const Eigen::Vector3d>(speed_bias + 3);
  s.b_a = Eigen::Map<const Eigen::Vector3d>(speed_bias + 6);
  return s;
}

void nav_state_to_blocks(const common::NavState& s, double* pose, double* speed_bias) {
  set_pose(pose, s.p_w_i, s.q_w_i);
  Eigen::Map<Eigen::Vector3d>{speed_bias} = s.v_w_i;
  Eigen::Map<Eigen::Vector3d>{speed_bias + 3} = s.b_g;
  Eigen::Map<Eigen::Vector3d>{speed_bias + 6} = s.b_a;
}

ImuBias bias_from_speed_bias(const double* speed_bias) {
  ImuBias b;
  b.gyro = Eigen::Map<const Eigen::Vector3d>(speed_bias + 3);
  b.accel = Eigen::Map<const Eigen::Vector3d>(speed_bias + 6);
  return b;
}

Eigen::Isometry3d pose_to_isometry(const double* pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = pose_rotation(pose).normalized().toRotationMatrix();
  T.translation() = pose_position(pose);
  return T;
}

}  // namespace crvios::optimization
