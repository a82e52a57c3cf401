#include "crvios/optimization/imu_preintegration.hpp"

#include <crvios/core/geometry/so3.hpp>

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>
#include <string>

namespace crvios::optimization {

using common::ImuMeasurement;
using core::skew;

namespace {

void require_positive(double value, const char* name) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string("ImuPreintegration: ") + name + " must be finite and > 0, got " +
                                std::to_string(value));
  }
}

}  // namespace

ImuNoise ImuNoise::from_abi(const crvios_imu_calibration& calibration) {
  ImuNoise noise;
  noise.gyro_noise_density = calibration.gyro_noise_density;
  noise.accel_noise_density = calibration.accel_noise_density;
  noise.gyro_random_walk = calibration.gyro_random_walk;
  noise.accel_random_walk = calibration.accel_random_walk;
  return noise;
}

ImuPreintegration::ImuPreintegration(const ImuNoise& noise, const ImuBias& linearization_bias)
    : noise_(noise), bias_(linearization_bias) {
  require_positive(noise.gyro_noise_density, "gyro_noise_density");
  require_positive(noise.accel_noise_density, "accel_noise_density");
  require_positive(noise.gyro_random_walk, "gyro_random_walk");
  require_positive(noise.accel_random_walk, "accel_random_walk");
  if (!bias_.gyro.allFinite() || !bias_.accel.allFinite()) {
    throw std::invalid_argument("ImuPreintegration: linearization bias is not finite");
  }
}

void ImuPreintegration::add(const ImuMeasurement& sample) {
  if (!sample.gyro.allFinite() || !sample.accel.allFinite()) {
    throw std::invalid_argument("ImuPreintegration::add: sample at t=" + std::to_string(sample.t_ns) +
                                " ns is not finite");
  }
  if (!samples_.empty() && sample.t_ns <= samples_.back().t_ns) {
    throw std::invalid_argument("ImuPreintegration::add: sample at t=" + std::to_string(sample.t_ns) +
                                " ns does not follow t=" + std::to_string(samples_.back().t_ns) + " ns");
  }
  samples_.push_back(sample);
  if (samples_.size() >= 2) integrate_step(samples_[samples_.size() - 2], samples_.back());
}

void ImuPreintegration::reset_integration() {
  delta_ = ImuDelta{};
  dt_ = 0.0;
  covariance_.setZero();
  sqrt_information_.setZero();
  sqrt_information_valid_ = false;
  bias_jacobian_.setZero();
}

void ImuPreintegration::repropagate(const ImuBias& linearization_bias) {
  bias_ = linearization_bias;
  reset_integration();
  for (std::size_t k = 1; k < samples_.size(); ++k) integrate_step(samples_[k - 1], samples_[k]);
}

bool ImuPreintegration::repropagate_if_far(const ImuBias& bias, double gyro_threshold, double accel_threshold) {
  if ((bias.gyro - bias_.gyro).norm() <= gyro_threshold && (bias.accel - bias_.accel).norm() <= accel_threshold) {
    return false;
  }
  repropagate(bias);
  return true;
}

void ImuPreintegration::integrate_step(const ImuMeasurement& s0, const ImuMeasurement& s1) {
  const double h = 1e-9 * static_cast<double>(s1.t_ns - s0.t_ns);
  const Eigen::Vector3d w = 0.5 * (s0.gyro + s1.gyro) - bias_.gyro;
  const Eigen::Vector3d a0 = s0.accel - bias_.accel;
  const Eigen::Vector3d a1 = s1.accel - bias_.accel;

  const Eigen::Matrix3d R0 = delta_.q.toRotationMatrix();
  const Eigen::Matrix3d dR_step = core::exp_so3(w * h);
  const Eigen::Matrix3d R1 = R0 * dR_step;
  const Eigen::Vector3d a = 0.5 * (R0 * a0 + R1 * a1);

  // Linearization (header comment) before the mean moves on.
  const Eigen::Matrix3d Jr_h = core::right_jacobian(w * h) * h;
  const Eigen::Matrix3d M_theta = -0.5 * (R0 * skew(a0) + R1 * skew(a1) * dR_step.transpose());
  const Eigen::Matrix3d M_bg = 0.5 * R1 * skew(a1) * Jr_h;
  const Eigen::Matrix3d M_ba = -0.5 * (R0 + R1);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();

  Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Identity();
  A.block<3, 3>(kP, kTheta) = 0.5 * h * h * M_theta;
  A.block<3, 3>(kP, kV) = h * I;
  A.block<3, 3>(kTheta, kTheta) = dR_step.transpose();
  A.block<3, 3>(kV, kTheta) = h * M_theta;
  Eigen::Matrix<double, 9, 6> B;  // columns: b_g (or eta_g), b_a (or eta_a)
  B.block<3, 3>(kP, 0) = 0.5 * h * h * M_bg;
  B.block<3, 3>(kP, 3) = 0.5 * h * h * M_ba;
  B.block<3, 3>(kTheta, 0) = -Jr_h;
  B.block<3, 3>(kTheta, 3).setZero();
  B.block<3, 3>(kV, 0) = h * M_bg;
  B.block<3, 3>(kV, 3) = h * M_ba;

  Matrix15 F = Matrix15::Identity();
  F.topLeftCorner<9, 9>() = A;
  F.topRightCorner<9, 6>() = B;
  Matrix15 Q = Matrix15::Zero();
  Eigen::Matrix<double, 6, 6> measurement_noise = Eigen::Matrix<double, 6, 6>::Zero();
  measurement_noise.topLeftCorner<3, 3>().diagonal().setConstant(noise_.gyro_noise_density * noise_.gyro_noise_density / h);
  measurement_noise.bottomRightCorner<3, 3>().diagonal().setConstant(noise_.accel_noise_density *
                                                                     noise_.accel_noise_density / h);
  Q.topLeftCorner<9, 9>() = B * measurement_noise * B.transpose();
  Q.block<3, 3>(kBg, kBg).diagonal().setConstant(noise_.gyro_random_walk * noise_.gyro_random_walk * h);
  Q.block<3, 3>(kBa, kBa).diagonal().setConstant(noise_.accel_random_walk * noise_.accel_random_walk * h);
  covariance_ = F * covariance_ * F.transpose() + Q;
  covariance_ = 0.5 * (covariance_ + covariance_.transpose()).eval();
  bias_jacobian_ = A * bias_jacobian_ + B;

  delta_.p += delta_.v * h + 0.5 * h * h * a;
  delta_.v += h * a;
  delta_.q = Eigen::Quaterniond(core::orthonormalize(R1));
  dt_ += h;

  // S = L^-1 with covariance = L L^T gives S^T S = covariance^-1; computed
  // here so that the factors can read it from const, concurrent Evaluate().
  // After a single step the covariance has rank 6 + 6 (six noise inputs
  // drive the nine kinematic errors); it is positive definite from the
  // second step on.
  const Eigen::LLT<Matrix15> llt(covariance_);
  sqrt_information_valid_ = llt.info() == Eigen::Success;
  if (sqrt_information_valid_) sqrt_information_ = llt.matrixL().solve(Matrix15::Identity());
}

const ImuPreintegration::Matrix15& ImuPreintegration::sqrt_information() const {
  if (!sqrt_information_valid_) {
    throw std::logic_error("ImuPreintegration::sqrt_information: covariance not positive definite after " +
                           std::to_string(step_count()) + " step(s)");
  }
  return sqrt_information_;
}

ImuDelta ImuPreintegration::corrected(const ImuBias& bias) const {
  const Eigen::Vector3d dbg = bias.gyro - bias_.gyro;
  const Eigen::Vector3d dba = bias.accel - bias_.accel;
  ImuDelta out;
  out.q = (delta_.q * core::exp_quat(d_theta_d_bg() * dbg)).normalized();
  out.v = delta_.v + d_v_d_bg() * dbg + d_v_d_ba() * dba;
  out.p = delta_.p + d_p_d_bg() * dbg + d_p_d_ba() * dba;
  return out;
}

common::ImuKinematics ImuPreintegration::predict(const common::ImuKinematics& state_i, const ImuBias& bias,
                                                 const Eigen::Vector3d& g_w) const {
  const ImuDelta d = corrected(bias);
  common::ImuKinematics out;
  out.q_w_i = (state_i.q_w_i * d.q).normalized();
  out.v_w_i = state_i.v_w_i + g_w * dt_ + state_i.q_w_i * d.v;
  out.p_w_i = state_i.p_w_i + state_i.v_w_i * dt_ + 0.5 * g_w * dt_ * dt_ + state_i.q_w_i * d.p;
  return out;
}

ImuPreintegration preintegrate(const std::vector<ImuMeasurement>& samples, int64_t t0_ns, int64_t t1_ns,
                               const ImuNoise& noise, const ImuBias& linearization_bias) {
  if (t1_ns <= t0_ns) {
    throw std::invalid_argument("preintegrate: empty interval [" + std::to_string(t0_ns) + ", " +
                                std::to_string(t1_ns) + "] ns");
  }
  if (samples.empty() || samples.front().t_ns > t0_ns || samples.back().t_ns < t1_ns) {
    throw std::invalid_argument("preintegrate: samples do not cover [" + std::to_string(t0_ns) + ", " +
                                std::to_string(t1_ns) + "] ns");
  }
  ImuPreintegration out(noise, linearization_bias);
  std::size_t k = 0;
  while (k + 1 < samples.size() && samples[k + 1].t_ns <= t0_ns) ++k;
  out.add(samples[k].t_ns == t0_ns ? samples[k] : common::interpolate(samples[k], samples[k + 1], t0_ns));
  for (++k; k < samples.size() && samples[k].t_ns < t1_ns; ++k) {
    if (samples[k].t_ns > t0_ns) out.add(samples[k]);
  }
  out.add(samples[k].t_ns == t1_ns ? samples[k] : common::interpolate(samples[k - 1], samples[k], t1_ns));
  return out;
}

std::shared_ptr<ImuPreintegration> preintegrate_bridged(std::vector<ImuMeasurement> samples, int64_t t0_ns,
                                                        int64_t t1_ns, const ImuNoise& noise,
                                                        const ImuBias& linearization_bias) {
  if (samples.empty() || t1_ns <= t0_ns) return nullptr;
  if (samples.front().t_ns > t0_ns) {
    ImuMeasurement held = samples.front();
    held.t_ns = t0_ns;
    samples.insert(samples.begin(), held);
  }
  if (samples.back().t_ns < t1_ns) {
    ImuMeasurement held = samples.back();
    held.t_ns = t1_ns;
    samples.push_back(held);
  }
  return std::make_shared<ImuPreintegration>(preintegrate(samples, t0_ns, t1_ns, noise, linearization_bias));
}

common::NavState propagate_to(const common::NavState& state, const std::vector<ImuMeasurement>& samples, int64_t t_ns,
                              const ImuNoise& noise, const Eigen::Vector3d& g_w) {
  if (t_ns == state.t_ns || samples.empty()) return state;
  const ImuBias bias{state.b_g, state.b_a};
  common::NavState out = state;
  out.t_ns = t_ns;
  if (t_ns > state.t_ns) {
    const common::ImuKinematics k = preintegrate_bridged(samples, state.t_ns, t_ns, noise, bias)
                                        ->predict({state.q_w_i, state.p_w_i, state.v_w_i}, bias, g_w);
    out.q_w_i = k.q_w_i;
    out.p_w_i = k.p_w_i;
    out.v_w_i = k.v_w_i;
    return out;
  }
  const std::shared_ptr<ImuPreintegration> imu = preintegrate_bridged(samples, t_ns, state.t_ns, noise, bias);
  const ImuDelta& d = imu->delta();
  const double dt = imu->dt();
  out.q_w_i = (state.q_w_i * d.q.conjugate()).normalized();
  out.v_w_i = state.v_w_i - g_w * dt - (out.q_w_i * d.v);
  out.p_w_i = state.p_w_i - out.v_w_i * dt - 0.5 * g_w * dt * dt - (out.q_w_i * d.p);
  return out;
}

}  // namespace crvios::optimization
