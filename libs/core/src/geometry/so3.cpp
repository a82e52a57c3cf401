#include "crvios/core/geometry/so3.hpp"

namespace crvios::core {

Eigen::Quaterniond gravity_aligned_rotation(const Eigen::Vector3d& f_i) {
  Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(f_i.normalized(), Eigen::Vector3d::UnitZ());
  // FromTwoVectors leaves some yaw; remove it so that yaw is exactly 0.
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return (Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()) * q).normalized();
}

}  // namespace crvios::core
