// Speed and angular-rate statistics of a trajectory, the numbers by which
// the procedural presets are matched to EuRoC's Vicon-room sequences.
#pragma once

#include <crvios/core/spline/trajectory.hpp>

#include <string>

namespace crvios::sim {

struct Distribution {
  double mean = 0, median = 0, p95 = 0, max = 0;
};

struct MotionStats {
  double duration_s = 0;
  double length_m = 0;        ///< path length
  Distribution speed;         ///< |v_w_b|, m/s
  Distribution angular_rate;  ///< |omega_b|, rad/s
  Distribution acceleration;  ///< |a_w_b|, m/s^2 (without gravity)
  double stationary_start_s = 0;  ///< time until speed first exceeds 0.05 m/s
};

/// Samples the trajectory every dt over [t0, t1].
MotionStats measure_motion(const core::Trajectory& trajectory, double t0, double t1, double dt = 0.005);

/// One line: "len 75.9 m, speed mean/med/p95/max 0.91/0.92/1.60/2.18 m/s, ...".
std::string to_string(const MotionStats& stats);

}  // namespace crvios::sim
