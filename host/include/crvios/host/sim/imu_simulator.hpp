// IMU measurements from a trajectory, in the IMU frame i:
//   gyro_i  = R_b_i^T omega_b + b_g + n_g
//   accel_i = R_w_i^T (a_w_i - g_w) + b_a + n_a,  g_w = (0, 0, -g)
// where a_w_i includes the lever arm p_b_i (zero for EuRoC, where the body
// frame is the IMU frame). The noise model is the Kalibr/EuRoC one, made
// discrete at the sample period dt:
//   white noise   n ~ N(0, (density / sqrt(dt))^2) per sample,
//   bias          b_{k+1} = b_k + N(0, (random_walk * sqrt(dt))^2).
// The realistic IMU adds rotor vibration and unmodelled effects as additive
// Gaussian processes of the spectrum measured on the real EuRoC V1_01 IMU
// (realistic_gyro_vibration / realistic_accel_vibration).
#pragma once

#include "crvios/host/calibration.hpp"
#include "crvios/host/sim/colored_noise.hpp"
#include <crvios/core/spline/trajectory.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace crvios::sim {

struct ImuNoiseOptions {
  bool white_noise = true;
  bool bias_random_walk = true;
  Eigen::Vector3d bias_gyro0 = Eigen::Vector3d::Zero();   ///< rad/s, at the first sample
  Eigen::Vector3d bias_accel0 = Eigen::Vector3d::Zero();  ///< m/s^2
  uint64_t seed = 1;
  /// Extra noise spectra (empty: none), in the IMU frame.
  std::vector<SpectralBand> gyro_vibration, accel_vibration;
  /// Rest gate of the vibration: none before this time (seconds after the
  /// first sample), full after a smooth ramp of vibration_ramp_s. The real
  /// rotors are off while the MAV stands at the start (V1_01: residual
  /// accelerometer std 0.2-0.4 m/s^2 over its first 4 s, 1.1-1.6 m/s^2 from
  /// the spin-up at about 4.2 s, 1 s before takeoff at 5.2 s). 0: from the start.
  double vibration_onset_s = 0.0;
  double vibration_ramp_s = 0.5;
};

/// The vibration onset for a trajectory that stands still for
/// `stationary_start_s` seconds: the spin-up lead of V1_01 (1 s) before
/// the takeoff, never before the first sample.
double vibration_onset_for(double stationary_start_s);

/// The excess of the real V1_01 residual spectrum over the datasheet white
/// noise, per band and axis (measured with `crvios sim-compare`; see
/// host/src/sim/README.md).
std::vector<SpectralBand> realistic_gyro_vibration();
std::vector<SpectralBand> realistic_accel_vibration();

/// One simulated sample and the true biases it contains.
struct ImuRecord {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro_i = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_i = Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_accel = Eigen::Vector3d::Zero();
};

/// Noise-free, bias-free reading of an IMU mounted at T_b_i on a body in
/// state s.
void ideal_imu(const core::BodyState& s, const ImuCalibration& imu, Eigen::Vector3d& gyro_i, Eigen::Vector3d& accel_i);

/// Samples at t_ns[k]; trajectory time of t_ns is (t_ns - origin_ns) * 1e-9.
/// dt of the noise model = 1 / imu.rate_hz.
std::vector<ImuRecord> simulate_imu(const core::Trajectory& trajectory, const ImuCalibration& imu,
                                    const std::vector<int64_t>& t_ns, int64_t origin_ns,
                                    const ImuNoiseOptions& noise);

}  // namespace crvios::sim
