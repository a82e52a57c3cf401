// On-manifold IMU preintegration (Forster, Carlone, Dellaert, Scaramuzza,
// "On-Manifold Preintegration for Real-Time Visual-Inertial Odometry",
// T-RO 2017), with midpoint integration and the full 15x15 covariance.
//
// Model (as crvios/common/imu/propagation.hpp): w is a gravity-aligned world
// frame, b the IMU (body) frame, g_w = (0, 0, -g). The IMU measures
//   gyro  = w_b + b_g + n_g,      accel = R_w_b^T (a_w - g_w) + b_a + n_a,
// n_g, n_a white with densities sigma_g [rad/s/sqrt(Hz)], sigma_a
// [m/s^2/sqrt(Hz)]; the biases are random walks with densities sigma_bg
// [rad/s^2/sqrt(Hz)], sigma_ba [m/s^3/sqrt(Hz)].
//
// Preintegrated measurements between the first sample (time i) and the last
// (time j), at a fixed linearization bias b_bar:
//   dR = R_w_bi^T R_w_bj
//   dv = R_w_bi^T (v_j - v_i - g_w dt)
//   dp = R_w_bi^T (p_j - p_i - v_i dt - 1/2 g_w dt^2)
// Each step k -> k+1 (duration h) uses midpoint values:
//   w = (gyro_k + gyro_k+1)/2 - b_g,    dR_k+1 = dR_k Exp(w h),
//   a = (dR_k (accel_k - b_a) + dR_k+1 (accel_k+1 - b_a)) / 2,
//   dp_k+1 = dp_k + dv_k h + a h^2 / 2,  dv_k+1 = dv_k + a h.
//
// Error state and residual order (15): [dp (0..2), dtheta (3..5), dv (6..8),
// d b_g (9..11), d b_a (12..14)], every error being truth [-] estimate with
// the rotation on the right: dR_true = dR Exp(dtheta). The bias rows are the
// random-walk drift since time i, so that the covariance is that of the IMU
// factor's residual including the bias terms b_j - b_i.
//
// Linearization of one step (exact for the midpoint scheme above):
//   dtheta' = Exp(w h)^T dtheta - Jr(w h) h (db_g + eta_g)
//   da      = M_theta dtheta + M_bg (db_g + eta_g) + M_ba (db_a + eta_a)
//   dv'     = dv + da h,    dp' = dp + dv h + da h^2 / 2
// with M_theta = -1/2 (dR_k [a_k]x + dR_k+1 [a_k+1]x Exp(w h)^T),
// M_bg = 1/2 dR_k+1 [a_k+1]x Jr(w h) h, M_ba = -1/2 (dR_k + dR_k+1), and the
// step noises eta_g ~ N(0, sigma_g^2/h), eta_a ~ N(0, sigma_a^2/h) (the mean
// of white noise over the step), bias drift N(0, sigma_b^2 h) per step.
// The same recursion gives the bias Jacobians d(dp, dtheta, dv)/d(b_g, b_a).
//
// First-order bias correction for a bias b = b_bar + db (Forster eq. 44):
//   dR(b) = dR Exp(J^R_g db_g),  dv(b) = dv + J^v_g db_g + J^v_a db_a,
//   dp(b) = dp + J^p_g db_g + J^p_a db_a.
// The samples are kept, so the whole interval can be repropagated at a new
// linearization bias when the estimate moves beyond a threshold
// (repropagate_if_far), where the first-order correction stops being good.
#pragma once

#include <crvios/common/imu/nav_state.hpp>
#include <crvios/common/imu/propagation.hpp>
#include <crvios/types.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

namespace crvios::optimization {

/// Continuous-time IMU noise densities (units as crvios_imu_calibration).
struct ImuNoise {
  double gyro_noise_density = 0.0;   ///< rad/s/sqrt(Hz)
  double accel_noise_density = 0.0;  ///< m/s^2/sqrt(Hz)
  double gyro_random_walk = 0.0;     ///< rad/s^2/sqrt(Hz)
  double accel_random_walk = 0.0;    ///< m/s^3/sqrt(Hz)

  static ImuNoise from_abi(const crvios_imu_calibration& calibration);
};

struct ImuBias {
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

/// Preintegrated measurements corrected to some bias.
struct ImuDelta {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  ///< dR
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

class ImuPreintegration {
 public:
  using Matrix15 = Eigen::Matrix<double, 15, 15>;
  static constexpr int kP = 0, kTheta = 3, kV = 6, kBg = 9, kBa = 12;

  /// Throws std::invalid_argument unless all four densities are finite and
  /// > 0 (the square-root information needs a positive-definite covariance).
  ImuPreintegration(const ImuNoise& noise, const ImuBias& linearization_bias);

  /// Appends a sample. The first one only sets time i; each later one
  /// integrates a step. Throws std::invalid_argument if t_ns does not
  /// increase or a value is not finite.
  void add(const common::ImuMeasurement& sample);

  /// Integrates everything again at a new linearization bias.
  void repropagate(const ImuBias& linearization_bias);
  /// Repropagates if |b.gyro - b_bar.gyro| > gyro_threshold or
  /// |b.accel - b_bar.accel| > accel_threshold (Euclidean norms); returns
  /// whether it did.
  bool repropagate_if_far(const ImuBias& bias, double gyro_threshold, double accel_threshold);

  /// The measurements at the linearization bias, or corrected to `bias` to
  /// first order.
  const ImuDelta& delta() const { return delta_; }
  ImuDelta corrected(const ImuBias& bias) const;

  /// State at j predicted from the state at i (R_w_bi, p_w_bi, v_w_bi) with
  /// the measurements corrected to `bias`; g_w is gravity in w.
  common::ImuKinematics predict(const common::ImuKinematics& state_i, const ImuBias& bias,
                                const Eigen::Vector3d& g_w) const;

  /// The integrated samples, oldest first (the first at time i, the last at j).
  const std::vector<common::ImuMeasurement>& samples() const { return samples_; }
  int64_t start_ns() const { return samples_.empty() ? 0 : samples_.front().t_ns; }
  int64_t end_ns() const { return samples_.empty() ? 0 : samples_.back().t_ns; }
  /// dt = t_j - t_i in seconds.
  double dt() const { return dt_; }
  std::size_t step_count() const { return samples_.empty() ? 0 : samples_.size() - 1; }
  const ImuBias& linearization_bias() const { return bias_; }
  const ImuNoise& noise() const { return noise_; }

  /// Covariance of the 15-dim error (order above).
  const Matrix15& covariance() const { return covariance_; }
  /// Lower-triangular S = L^-1 (covariance = L L^T), so S^T S = covariance^-1:
  /// S r is the whitened residual.
  /// Throws std::logic_error while the covariance is not positive definite:
  /// before the second step (one step has six noise inputs for nine errors).
  const Matrix15& sqrt_information() const;

  /// First-order bias Jacobians (Forster's J^R_g, J^v_g, J^v_a, J^p_g, J^p_a).
  Eigen::Matrix3d d_theta_d_bg() const { return bias_jacobian_.block<3, 3>(kTheta, 0); }
  Eigen::Matrix3d d_v_d_bg() const { return bias_jacobian_.block<3, 3>(kV, 0); }
  Eigen::Matrix3d d_v_d_ba() const { return bias_jacobian_.block<3, 3>(kV, 3); }
  Eigen::Matrix3d d_p_d_bg() const { return bias_jacobian_.block<3, 3>(kP, 0); }
  Eigen::Matrix3d d_p_d_ba() const { return bias_jacobian_.block<3, 3>(kP, 3); }

 private:
  void reset_integration();
  void integrate_step(const common::ImuMeasurement& s0, const common::ImuMeasurement& s1);

  ImuNoise noise_;
  ImuBias bias_;
  std::vector<common::ImuMeasurement> samples_;
  ImuDelta delta_;
  double dt_ = 0.0;
  Matrix15 covariance_ = Matrix15::Zero();
  Matrix15 sqrt_information_ = Matrix15::Zero();
  bool sqrt_information_valid_ = false;
  Eigen::Matrix<double, 9, 6> bias_jacobian_ = Eigen::Matrix<double, 9, 6>::Zero();
};

/// Preintegration over [t0_ns, t1_ns] from samples sorted by time; the ends
/// are interpolated (common::interpolate) when they fall between samples.
/// Throws std::invalid_argument if t1_ns <= t0_ns or the samples do not
/// cover [t0_ns, t1_ns].
ImuPreintegration preintegrate(const std::vector<common::ImuMeasurement>& samples, int64_t t0_ns, int64_t t1_ns,
                               const ImuNoise& noise, const ImuBias& linearization_bias);

/// As preintegrate, with a shortfall at either end (the IMU stream starting
/// late, or not yet reaching t1_ns, as when the camera-IMU time offset puts
/// a frame after the newest sample) bridged by holding the nearest sample.
/// nullptr when samples is empty or t1_ns <= t0_ns.
std::shared_ptr<ImuPreintegration> preintegrate_bridged(std::vector<common::ImuMeasurement> samples, int64_t t0_ns,
                                                        int64_t t1_ns, const ImuNoise& noise,
                                                        const ImuBias& linearization_bias);

/// `state` carried by the IMU to t_ns with its biases held, forward, or
/// backward (the preintegration's prediction inverted:
///   R_i = R_j dR^T, v_i = v_j - g dt - R_i dv, p_i = p_j - v_i dt - g dt^2 / 2 - R_i dp),
/// over preintegrate_bridged's interval. `state` itself when t_ns is its
/// time or there are no samples. For an estimate at a frame's stamp when
/// the frame's state sits at stamp + t_d.
common::NavState propagate_to(const common::NavState& state, const std::vector<common::ImuMeasurement>& samples,
                              int64_t t_ns, const ImuNoise& noise, const Eigen::Vector3d& g_w);

}  // namespace crvios::optimization
