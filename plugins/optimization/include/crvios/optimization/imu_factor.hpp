// Ceres IMU factor between two states, from an ImuPreintegration.
//
// Parameter blocks (in this order):
//   [0] pose_i        7  [p_w_bi, q_w_bi]       (pose_manifold.hpp)
//   [1] speed_bias_i  9  [v_w_bi, b_g,i, b_a,i]  (Euclidean)
//   [2] pose_j        7
//   [3] speed_bias_j  9
// Residual (15), before whitening, with the measurements corrected to the
// biases of state i (ImuPreintegration::corrected) and dt = t_j - t_i:
//   r_p     = R_i^T (p_j - p_i - v_i dt - 1/2 g_w dt^2) - dp(b_i)
//   r_theta = Log(dR(b_i)^T R_i^T R_j)
//   r_v     = R_i^T (v_j - v_i - g_w dt) - dv(b_i)
//   r_bg    = b_g,j - b_g,i
//   r_ba    = b_a,j - b_a,i
// whitened by S = ImuPreintegration::sqrt_information(): the factor returns
// S r, so that its squared norm is the Mahalanobis distance under the
// preintegrated covariance (measurement noise and bias random walk).
//
// Jacobians are analytic, with respect to the tangent perturbations of
// pose_manifold.hpp (position additive in w, rotation on the right), and
// reported in the lifted 7-column form [J | 0] for the pose blocks; the
// speed-and-bias blocks are plain 15x9. Row-major, as Ceres wants. In
// Evaluate, jacobians == nullptr (or any jacobians[k] == nullptr) means that
// Jacobian is not wanted. The rotation block of r_theta with respect to b_g
// uses d Exp(J^R_g db_g)/d db_g = Jr(J^R_g db_g) J^R_g, so the Jacobians are
// exact derivatives of the first-order-corrected residual.
//
// The factor reads the preintegration through a shared pointer: the owner
// may repropagate it (ImuPreintegration::repropagate_if_far) between solves,
// never during one.
#pragma once

#include "crvios/optimization/imu_preintegration.hpp"

#include <ceres/sized_cost_function.h>

#include <memory>

namespace crvios::optimization {

inline constexpr int kSpeedBiasSize = 9;

class ImuFactor final : public ceres::SizedCostFunction<15, 7, 9, 7, 9> {
 public:
  /// g_w: gravity in the world frame, e.g. (0, 0, -9.81). Throws
  /// std::invalid_argument on a null preintegration or one whose covariance
  /// is not positive definite yet (fewer than two steps).
  ImuFactor(std::shared_ptr<const ImuPreintegration> preintegration, const Eigen::Vector3d& g_w);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const ImuPreintegration& preintegration() const { return *preintegration_; }

 private:
  std::shared_ptr<const ImuPreintegration> preintegration_;
  Eigen::Vector3d g_w_;
};

}  // namespace crvios::optimization
