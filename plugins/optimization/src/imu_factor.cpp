#include "crvios/optimization/imu_factor.hpp"

#include "crvios/optimization/pose_manifold.hpp"

#include <crvios/core/geometry/so3.hpp>

#include <stdexcept>
#include <string>

namespace crvios::optimization {

using core::skew;
using Matrix15x6 = Eigen::Matrix<double, 15, 6>;
using Matrix15x9 = Eigen::Matrix<double, 15, 9>;

ImuFactor::ImuFactor(std::shared_ptr<const ImuPreintegration> preintegration, const Eigen::Vector3d& g_w)
    : preintegration_(std::move(preintegration)), g_w_(g_w) {
  if (!preintegration_) throw std::invalid_argument("ImuFactor: null preintegration");
  try {
    (void)preintegration_->sqrt_information();
  } catch (const std::logic_error& e) {
    throw std::invalid_argument(std::string("ImuFactor: unusable preintegration: ") + e.what());
  }
}

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  constexpr int P = ImuPreintegration::kP, T = ImuPreintegration::kTheta, V = ImuPreintegration::kV;
  constexpr int BG = ImuPreintegration::kBg, BA = ImuPreintegration::kBa;
  const ImuPreintegration& pre = *preintegration_;

  const Eigen::Vector3d p_i = pose_position(parameters[0]);
  const Eigen::Quaterniond q_i = pose_rotation(parameters[0]);
  const Eigen::Map<const Eigen::Matrix<double, 9, 1>> sb_i(parameters[1]);
  const Eigen::Vector3d p_j = pose_position(parameters[2]);
  const Eigen::Quaterniond q_j = pose_rotation(parameters[2]);
  const Eigen::Map<const Eigen::Matrix<double, 9, 1>> sb_j(parameters[3]);
  const Eigen::Vector3d v_i = sb_i.segment<3>(0), v_j = sb_j.segment<3>(0);

  ImuBias bias_i;
  bias_i.gyro = sb_i.segment<3>(3);
  bias_i.accel = sb_i.segment<3>(6);
  const ImuDelta d = pre.corrected(bias_i);
  const double dt = pre.dt();

  const Eigen::Matrix3d Rt_i = q_i.toRotationMatrix().transpose();
  const Eigen::Vector3d dp_w = p_j - p_i - v_i * dt - 0.5 * g_w_ * dt * dt;
  const Eigen::Vector3d dv_w = v_j - v_i - g_w_ * dt;

  Eigen::Matrix<double, 15, 1> r;
  r.segment<3>(P) = Rt_i * dp_w - d.p;
  r.segment<3>(T) = core::log_quat(d.q.conjugate() * q_i.conjugate() * q_j);
  r.segment<3>(V) = Rt_i * dv_w - d.v;
  r.segment<3>(BG) = sb_j.segment<3>(3) - sb_i.segment<3>(3);
  r.segment<3>(BA) = sb_j.segment<3>(6) - sb_i.segment<3>(6);

  const Eigen::Matrix<double, 15, 15>& S = pre.sqrt_information();
  Eigen::Map<Eigen::Matrix<double, 15, 1>>{residuals} = S * r;
  if (jacobians == nullptr) return true;

  const Eigen::Vector3d r_theta = r.segment<3>(T);
  const Eigen::Matrix3d Jr_inv = core::right_jacobian_inverse(r_theta);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();

  if (jacobians[0] != nullptr) {
    Matrix15x6 J = Matrix15x6::Zero();
    J.block<3, 3>(P, 0) = -Rt_i;
    J.block<3, 3>(P, 3) = skew(Rt_i * dp_w);
    J.block<3, 3>(T, 3) = -Jr_inv * q_j.toRotationMatrix().transpose() * Rt_i.transpose();
    J.block<3, 3>(V, 3) = skew(Rt_i * dv_w);
    write_lifted_pose_jacobian(S * J, jacobians[0]);
  }
  if (jacobians[1] != nullptr) {
    const Eigen::Vector3d phi_bg = pre.d_theta_d_bg() * (bias_i.gyro - pre.linearization_bias().gyro);
    Matrix15x9 J = Matrix15x9::Zero();
    J.block<3, 3>(P, 0) = -Rt_i * dt;
    J.block<3, 3>(P, 3) = -pre.d_p_d_bg();
    J.block<3, 3>(P, 6) = -pre.d_p_d_ba();
    J.block<3, 3>(T, 3) = -Jr_inv * core::exp_so3(r_theta).transpose() * core::right_jacobian(phi_bg) *
                          pre.d_theta_d_bg();
    J.block<3, 3>(V, 0) = -Rt_i;
    J.block<3, 3>(V, 3) = -pre.d_v_d_bg();
    J.block<3, 3>(V, 6) = -pre.d_v_d_ba();
    J.block<3, 3>(BG, 3) = -I;
    J.block<3, 3>(BA, 6) = -I;
    Eigen::Map<Eigen::Matrix<double, 15, 9, Eigen::RowMajor>>{jacobians[1]} = S * J;
  }
  if (jacobians[2] != nullptr) {
    Matrix15x6 J = Matrix15x6::Zero();
    J.block<3, 3>(P, 0) = Rt_i;
    J.block<3, 3>(T, 3) = Jr_inv;
    write_lifted_pose_jacobian(S * J, jacobians[2]);
  }
  if (jacobians[3] != nullptr) {
    Matrix15x9 J = Matrix15x9::Zero();
    J.block<3, 3>(V, 0) = Rt_i;
    J.block<3, 3>(BG, 3) = I;
    J.block<3, 3>(BA, 6) = I;
    Eigen::Map<Eigen::Matrix<double, 15, 9, Eigen::RowMajor>>{jacobians[3]} = S * J;
  }
  return true;
}

}  // namespace crvios::optimization
