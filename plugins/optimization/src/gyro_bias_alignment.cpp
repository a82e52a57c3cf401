// Gyro bias from visual rotations (VINS-Mono Sec. V-B-1).
#include "crvios/optimization/gyro_bias_alignment.hpp"

#include <crvios/core/geometry/so3.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace crvios::optimization {

std::optional<Eigen::Vector3d> estimate_gyro_bias(const std::vector<Eigen::Matrix3d>& R_r_b,
                                                  const std::vector<ImuPreintegration*>& preintegrations,
                                                  std::string& reason, Links links) {
  // Steps beyond the first only remove what the first-order correction
  // missed; with repropagation in between the second is already ~1e-6 rad/s.
  constexpr int kMaxSteps = 3;
  constexpr double kConverged = 1e-7;  // rad/s
  Eigen::Vector3d b_g = preintegrations[1]->linearization_bias().gyro;
  for (int step = 0; step < kMaxSteps; ++step) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (std::size_t k = 1; k < preintegrations.size(); ++k) {
      const ImuPreintegration& pre = *preintegrations[k];
      const Eigen::Matrix3d J = pre.d_theta_d_bg();
      const Eigen::Matrix3d dR_b =
          pre.delta().q.toRotationMatrix() * core::exp_so3(J * (b_g - pre.linearization_bias().gyro));
      const Eigen::Matrix3d R_bi_bj = R_r_b[links == Links::FromFirst ? 0 : k - 1].transpose() * R_r_b[k];
      const Eigen::Vector3d e = core::log_so3(dR_b.transpose() * R_bi_bj);
      H += J.transpose() * J;
      rhs += J.transpose() * e;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(H);
    // J ~ -dt I, so H ~ sum dt^2 I; far below that, the bias is unobserved.
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-9 * std::max(1e-12, H.trace()))) {
      reason = "alignment: gyro bias unobservable";
      return std::nullopt;
    }
    const Eigen::Vector3d delta = ldlt.solve(rhs);
    b_g += delta;
    if (!b_g.allFinite()) {
      reason = "alignment: gyro bias not finite";
      return std::nullopt;
    }
    ImuBias bias;
    bias.gyro = b_g;
    for (std::size_t k = 1; k < preintegrations.size(); ++k) preintegrations[k]->repropagate(bias);
    if (delta.norm() < kConverged) break;
  }
  return b_g;
}

}  // namespace crvios::optimization
