// The prior an estimator puts on a start state when its prior takes one
// standard deviation per block (okvis's first-frame prior, vins's warm
// window), filled from a warm start's covariance (plugin/warm_start.hpp).
#pragma once

namespace crvios::common {

/// Roll and pitch (rad), velocity (m/s), gyro bias (rad/s), accelerometer
/// bias (m/s^2); the defaults are those of a static start.
struct StartSigmas {
  double tilt = 0.02, velocity = 0.05, gyro_bias = 0.01, accel_bias = 0.1;
};

}  // namespace crvios::common
