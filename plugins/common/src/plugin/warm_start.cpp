#include "crvios/common/plugin/warm_start.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>

namespace crvios::common::plugin {

namespace {

bool all_finite(const double* v, size_t n) {
  return std::all_of(v, v + n, [](double x) { return std::isfinite(x); });
}

}  // namespace

std::optional<WarmStart> warm_start_from_abi(const crvios_warm_state& in, std::string& error) {
  constexpr size_t kNeeded = offsetof(crvios_warm_state, covariance) + sizeof in.covariance;
  if (in.struct_size < kNeeded) {
    error = "warm-start state: struct_size " + std::to_string(in.struct_size) + " is below the " +
            std::to_string(kNeeded) + " bytes of crvios.warm_start/1";
    return std::nullopt;
  }
  if (!all_finite(in.p_w_i, 3) || !all_finite(in.q_w_i, 4) || !all_finite(in.v_w_i, 3) ||
      !all_finite(in.bias_gyro, 3) || !all_finite(in.bias_accel, 3)) {
    error = "warm-start state: a non-finite pose, velocity or bias";
    return std::nullopt;
  }
  const Eigen::Quaterniond q(in.q_w_i[3], in.q_w_i[0], in.q_w_i[1], in.q_w_i[2]);
  if (std::abs(q.norm() - 1.0) > 1e-6) {
    error = "warm-start state: q_w_i has norm " + std::to_string(q.norm()) + ", expected a unit quaternion";
    return std::nullopt;
  }
  WarmStart out;
  out.state.t_ns = in.t_ns;
  out.state.q_w_i = q.normalized();
  out.state.p_w_i = Eigen::Vector3d(in.p_w_i[0], in.p_w_i[1], in.p_w_i[2]);
  out.state.v_w_i = Eigen::Vector3d(in.v_w_i[0], in.v_w_i[1], in.v_w_i[2]);
  out.state.b_g = Eigen::Vector3d(in.bias_gyro[0], in.bias_gyro[1], in.bias_gyro[2]);
  out.state.b_a = Eigen::Vector3d(in.bias_accel[0], in.bias_accel[1], in.bias_accel[2]);
  if ((in.flags & CRVIOS_WARM_START_COVARIANCE_VALID) != 0) {
    const Eigen::Map<const Eigen::Matrix<double, 15, 15, Eigen::RowMajor>> P(in.covariance);
    if (!P.allFinite()) {
      error = "warm-start state: a non-finite covariance entry";
      return std::nullopt;
    }
    const double scale = std::max(1e-12, P.diagonal().cwiseAbs().maxCoeff());
    if ((P - P.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale || (P.diagonal().array() < 0.0).any()) {
      error = "warm-start state: the covariance is not symmetric with a non-negative diagonal";
      return std::nullopt;
    }
    out.covariance = P;
  }
  return out;
}

StartSigmas start_sigmas(const WarmStart& start) {
  return start.covariance ? start_sigmas_from_covariance(*start.covariance) : StartSigmas{};
}

}  // namespace crvios::common::plugin
