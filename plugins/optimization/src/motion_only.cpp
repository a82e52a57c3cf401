#include "crvios/optimization/motion_only.hpp"

#include <crvios/core/geometry/so3.hpp>

#include <Eigen/Cholesky>

namespace crvios::optimization {

using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

Matrix6 motion_only_prior(const ImuPreintegration& imu, const Eigen::Matrix3d& R_w_bi, const MotionOnlyOptions& options) {
  const ImuPreintegration::Matrix15& C = imu.covariance();
  constexpr int kT = ImuPreintegration::kTheta, kP = ImuPreintegration::kP;
  Matrix6 prior;
  prior.block<3, 3>(0, 0) = C.block<3, 3>(kT, kT);
  prior.block<3, 3>(3, 3) = R_w_bi * C.block<3, 3>(kP, kP) * R_w_bi.transpose();
  prior.block<3, 3>(0, 3) = C.block<3, 3>(kT, kP) * R_w_bi.transpose();
  prior.block<3, 3>(3, 0) = prior.block<3, 3>(0, 3).transpose();
  const double floor_m = options.prior_floor_m + options.prior_floor_mps * imu.dt();
  prior.diagonal().head<3>().array() += options.prior_floor_rad * options.prior_floor_rad;
  prior.diagonal().tail<3>().array() += floor_m * floor_m;
  return prior;
}

std::optional<common::NavState> motion_only_pose(const common::NavState& predicted, const Matrix6& prior,
                                                 const Eigen::Isometry3d& T_w_i_start, const MotionOnlyMatches& matches,
                                                 const MotionOnlyOptions& options) {
  const Eigen::LDLT<Matrix6> prior_ldlt(prior);
  if (prior_ldlt.info() != Eigen::Success || !prior_ldlt.isPositive()) return std::nullopt;
  const Matrix6 prior_information = prior_ldlt.solve(Matrix6::Identity());
  const Eigen::Matrix3d R_c_i = matches.T_i_c.linear().transpose();
  const Eigen::Vector3d p_c_i = -R_c_i * matches.T_i_c.translation();
  const Eigen::Matrix3d R_pred = predicted.q_w_i.toRotationMatrix();
  const double information = 1.0 / (options.sigma * options.sigma);
  Eigen::Matrix3d R = T_w_i_start.linear();
  Eigen::Vector3d p = T_w_i_start.translation();
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    Matrix6 H = prior_information;
    Vector6 r_prior;
    r_prior.head<3>() = core::log_so3(R_pred.transpose() * R);
    r_prior.tail<3>() = p - predicted.p_w_i;
    Vector6 b = -prior_information * r_prior;
    for (size_t i = 0; i < matches.p_w.size(); ++i) {
      const Eigen::Vector3d q = R.transpose() * (matches.p_w[i] - p);
      const Eigen::Vector3d p_c = R_c_i * q + p_c_i;
      if (p_c.z() < options.min_depth) continue;
      const double iz = 1.0 / p_c.z();
      const Eigen::Vector2d r = p_c.head<2>() * iz - matches.xy[i];
      Eigen::Matrix<double, 2, 3> J_proj;
      J_proj << iz, 0, -p_c.x() * iz * iz, 0, iz, -p_c.y() * iz * iz;
      // R <- R Exp(dtheta): q <- q + [q]x dtheta; p <- p + dp: q <- q - R^T dp.
      Eigen::Matrix<double, 3, 6> J_q;
      J_q.leftCols<3>() = core::skew(q);
      J_q.rightCols<3>() = -R.transpose();
      const Eigen::Matrix<double, 2, 6> J = J_proj * R_c_i * J_q;
      const double n = r.norm();
      const double weight = (n <= options.huber ? 1.0 : options.huber / n) * information;
      H.noalias() += weight * J.transpose() * J;
      b.noalias() -= weight * J.transpose() * r;
    }
    const Eigen::LDLT<Matrix6> ldlt(H);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return std::nullopt;
    const Vector6 step = ldlt.solve(b);
    if (!step.allFinite()) return std::nullopt;
    R = R * core::exp_so3(step.head<3>());
    p += step.tail<3>();
    if (step.norm() < 1e-10) break;
  }
  common::NavState out = predicted;
  out.q_w_i = Eigen::Quaterniond(R).normalized();
  out.p_w_i = p;
  return out;
}

}  // namespace crvios::optimization
