// The navigation state every inertial estimator keeps, in the frames of
// propagation.hpp: the IMU pose in w, its velocity in w, and the gyro and
// accelerometer biases (in i), at t_ns.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace crvios::common {

struct NavState {
  int64_t t_ns = 0;
  Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_w_i = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_w_i = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
};

}  // namespace crvios::common
