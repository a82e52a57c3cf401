// The prior an estimator puts on a start state when its prior takes one
// standard deviation per block (okvis's first-frame prior, vins's warm
// window), filled from a covariance: a warm start's (plugin/warm_start.hpp)
// or the dynamic initializer's.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace crvios::common {

/// Roll and pitch (rad), velocity (m/s), gyro bias (rad/s), accelerometer
/// bias (m/s^2); the defaults are those of a static start.
struct StartSigmas {
  double tilt = 0.02, velocity = 0.05, gyro_bias = 0.01, accel_bias = 0.1;
};

/// The largest standard deviation of each block of a 15x15 covariance in
/// the order [dtheta, dp, dv, db_g, db_a], clamped to a plausible range so
/// that an over-confident or degenerate covariance neither pins nor frees
/// the start.
inline StartSigmas start_sigmas_from_covariance(const Eigen::Matrix<double, 15, 15>& P) {
  auto sigma = [&](int first, double lo, double hi) {
    return std::clamp(std::sqrt(std::max(P.diagonal().segment<3>(first).maxCoeff(), 0.0)), lo, hi);
  };
  StartSigmas s;
  s.tilt = sigma(0, 0.002, 0.1);
  s.velocity = sigma(6, 0.01, 1.0);
  s.gyro_bias = sigma(9, 1e-4, 0.05);
  s.accel_bias = sigma(12, 0.005, 0.5);
  return s;
}

}  // namespace crvios::common
