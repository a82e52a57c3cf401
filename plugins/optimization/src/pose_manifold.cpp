#include "crvios/optimization/pose_manifold.hpp"

#include <crvios/core/geometry/so3.hpp>

namespace crvios::optimization {

void set_pose(double* x, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Eigen::Map<Eigen::Vector3d>{x} = p;
  Eigen::Map<Eigen::Quaterniond>{x + 3} = q.normalized();
}

void write_lifted_pose_jacobian(const Eigen::Ref<const Eigen::MatrixXd>& J_tangent, double* ambient) {
  const Eigen::Index rows = J_tangent.rows();
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kPoseSize, Eigen::RowMajor>> out(ambient, rows, kPoseSize);
  out.leftCols<kPoseTangentSize>() = J_tangent;
  out.col(kPoseTangentSize).setZero();
}

void pose_minus(const double* y, const double* x, double* y_minus_x) {
  Eigen::Map<Eigen::Matrix<double, 6, 1>> out(y_minus_x);
  out.head<3>() = pose_position(y) - pose_position(x);
  out.tail<3>() = core::log_quat(pose_rotation(x).conjugate() * pose_rotation(y));
}

Eigen::Matrix<double, 6, 6> pose_minus_jacobian(const double* x, const double* x0) {
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Identity();
  const Eigen::Vector3d dtheta = core::log_quat(pose_rotation(x0).conjugate() * pose_rotation(x));
  J.bottomRightCorner<3, 3>() = core::right_jacobian_inverse(dtheta);
  return J;
}

bool PoseManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Eigen::Vector3d> dp(delta);
  const Eigen::Map<const Eigen::Vector3d> dtheta(delta + 3);
  set_pose(x_plus_delta, pose_position(x) + dp, pose_rotation(x) * core::exp_quat(dtheta));
  return true;
}

bool PoseManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.topRows<6>().setIdentity();
  return true;
}

bool PoseManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  pose_minus(y, x, y_minus_x);
  return true;
}

bool PoseManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.leftCols<6>().setIdentity();
  return true;
}

}  // namespace crvios::optimization
