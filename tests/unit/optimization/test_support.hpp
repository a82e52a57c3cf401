// Helpers of the optimization tests: random states, central differences on
// the pose manifold, and a smooth trajectory with its exact IMU readings.
#pragma once

#include <crvios/core/geometry/so3.hpp>
#include <crvios/common/imu/propagation.hpp>
#include <crvios/optimization/pose_manifold.hpp>

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace crvios::optimization::test {

inline Eigen::Vector3d random_vector(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  return {n(rng), n(rng), n(rng)};
}

inline Eigen::Quaterniond random_rotation(std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(0.0, 3.0);
  return core::exp_quat(random_vector(rng, 1.0).normalized() * angle(rng));
}

inline std::vector<double> random_pose(std::mt19937& rng, double position_scale) {
  std::vector<double> x(kPoseSize);
  set_pose(x.data(), random_vector(rng, position_scale), random_rotation(rng));
  return x;
}

/// Worst |analytic - numeric| / max(1, |numeric|) over all blocks' tangent
/// Jacobians, numeric by central differences of step h along each tangent
/// direction ([+] of pose_manifold.hpp for pose blocks, + otherwise).
/// Analytic pose Jacobians must be lifted: their 7th column is checked to be
/// zero. Returns +inf if an evaluation fails.
inline double jacobian_error(const ceres::CostFunction& cost, std::vector<std::vector<double>> blocks,
                             const std::vector<bool>& pose, double h = 1e-6) {
  const int m = cost.num_residuals();
  const std::size_t n = blocks.size();
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<RowMajor> analytic(n);
  std::vector<double*> jac(n);
  std::vector<const double*> params(n);
  for (std::size_t k = 0; k < n; ++k) {
    analytic[k] = RowMajor::Zero(m, static_cast<Eigen::Index>(blocks[k].size()));
    jac[k] = analytic[k].data();
    params[k] = blocks[k].data();
  }
  Eigen::VectorXd r(m);
  if (!cost.Evaluate(params.data(), r.data(), jac.data())) return INFINITY;

  const auto evaluate = [&](std::vector<std::vector<double>>& at, Eigen::VectorXd& out) {
    std::vector<const double*> p(n);
    for (std::size_t k = 0; k < n; ++k) p[k] = at[k].data();
    return cost.Evaluate(p.data(), out.data(), nullptr);
  };
  PoseManifold manifold;
  double worst = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const int tangent = pose[k] ? kPoseTangentSize : static_cast<int>(blocks[k].size());
    if (pose[k]) worst = std::max(worst, analytic[k].col(kPoseTangentSize).cwiseAbs().maxCoeff());
    for (int d = 0; d < tangent; ++d) {
      std::vector<std::vector<double>> plus = blocks, minus = blocks;
      if (pose[k]) {
        Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
        delta[d] = h;
        manifold.Plus(blocks[k].data(), delta.data(), plus[k].data());
        delta[d] = -h;
        manifold.Plus(blocks[k].data(), delta.data(), minus[k].data());
      } else {
        plus[k][d] += h;
        minus[k][d] -= h;
      }
      Eigen::VectorXd rp(m), rm(m);
      if (!evaluate(plus, rp) || !evaluate(minus, rm)) return INFINITY;
      const Eigen::VectorXd numeric = (rp - rm) / (2.0 * h);
      const Eigen::VectorXd diff = analytic[k].col(d) - numeric;
      for (int i = 0; i < m; ++i) worst = std::max(worst, std::abs(diff[i]) / std::max(1.0, std::abs(numeric[i])));
    }
  }
  return worst;
}

/// A smooth trajectory: rotation vector phi(t) and position p(t), each a sum
/// of sinusoids per axis, with its exact body rates (Jr(phi) phi') and
/// specific forces (R^T (p'' - g_w)).
struct SinusoidTrajectory {
  Eigen::Vector3d rot_amplitude{0.6, 0.4, 0.8}, rot_rate{1.1, 1.7, 0.9}, rot_phase{0.2, 1.0, -0.5};
  Eigen::Vector3d pos_amplitude{1.5, 1.0, 0.4}, pos_rate{0.8, 1.3, 2.1}, pos_phase{0.0, 0.7, 1.4};
  Eigen::Vector3d g_w{0.0, 0.0, -9.81};

  Eigen::Vector3d phi(double t) const { return rot_amplitude.cwiseProduct(sin_of(rot_rate, rot_phase, t)); }
  Eigen::Vector3d phi_dot(double t) const {
    return rot_amplitude.cwiseProduct(rot_rate).cwiseProduct(cos_of(rot_rate, rot_phase, t));
  }
  Eigen::Quaterniond q_w_b(double t) const { return core::exp_quat(phi(t)); }
  Eigen::Vector3d p_w_b(double t) const { return pos_amplitude.cwiseProduct(sin_of(pos_rate, pos_phase, t)); }
  Eigen::Vector3d v_w_b(double t) const {
    return pos_amplitude.cwiseProduct(pos_rate).cwiseProduct(cos_of(pos_rate, pos_phase, t));
  }
  Eigen::Vector3d a_w_b(double t) const {
    return -pos_amplitude.cwiseProduct(pos_rate).cwiseProduct(pos_rate).cwiseProduct(sin_of(pos_rate, pos_phase, t));
  }
  common::ImuMeasurement imu(double t) const {
    common::ImuMeasurement m;
    m.t_ns = static_cast<int64_t>(std::llround(t * 1e9));
    m.gyro = core::right_jacobian(phi(t)) * phi_dot(t);
    m.accel = q_w_b(t).conjugate() * (a_w_b(t) - g_w);
    return m;
  }
  /// Exact IMU samples at rate_hz over [t0, t1] (both ends included).
  std::vector<common::ImuMeasurement> samples(double t0, double t1, double rate_hz) const {
    std::vector<common::ImuMeasurement> out;
    const int n = static_cast<int>(std::llround((t1 - t0) * rate_hz));
    for (int k = 0; k <= n; ++k) out.push_back(imu(t0 + (t1 - t0) * k / n));
    return out;
  }

 private:
  static Eigen::Vector3d sin_of(const Eigen::Vector3d& w, const Eigen::Vector3d& phase, double t) {
    return (w * t + phase).array().sin();
  }
  static Eigen::Vector3d cos_of(const Eigen::Vector3d& w, const Eigen::Vector3d& phase, double t) {
    return (w * t + phase).array().cos();
  }
};

}  // namespace crvios::optimization::test
