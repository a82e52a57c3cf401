#include "crvios/host/sim/motion_stats.hpp"

#include <crvios/core/stats/percentile.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace crvios::sim {

namespace {

Distribution distribution(std::vector<double> v) {
  Distribution d;
  if (v.empty()) return d;
  double sum = 0;
  for (double x : v) sum += x;
  d.mean = sum / static_cast<double>(v.size());
  d.median = core::percentile(v, 0.5);
  d.p95 = core::percentile(v, 0.95);
  d.max = *std::max_element(v.begin(), v.end());
  return d;
}

}  // namespace

MotionStats measure_motion(const core::Trajectory& trajectory, double t0, double t1, double dt) {
  MotionStats out;
  out.duration_s = t1 - t0;
  std::vector<double> speed, rate, accel;
  Eigen::Vector3d previous = trajectory.position(t0);
  bool moved = false;
  const auto n = static_cast<size_t>(std::floor((t1 - t0) / dt + 1e-9));
  for (size_t k = 0; k <= n; ++k) {
    const double t = t0 + static_cast<double>(k) * dt;
    const core::BodyState s = trajectory.state(t);
    speed.push_back(s.v_w_b.norm());
    rate.push_back(s.omega_b.norm());
    accel.push_back(s.a_w_b.norm());
    out.length_m += (s.p_w_b - previous).norm();
    previous = s.p_w_b;
    if (!moved && s.v_w_b.norm() > 0.05) {
      moved = true;
      out.stationary_start_s = t - t0;
    }
  }
  out.speed = distribution(std::move(speed));
  out.angular_rate = distribution(std::move(rate));
  out.acceleration = distribution(std::move(accel));
  return out;
}

std::string to_string(const MotionStats& s) {
  char text[400];
  std::snprintf(text, sizeof text,
                "%.1f s, %.1f m; speed mean/median/p95/max %.2f/%.2f/%.2f/%.2f m/s; angular rate %.2f/%.2f/%.2f/%.2f "
                "rad/s; accel %.2f/%.2f/%.2f/%.2f m/s^2; at rest for the first %.2f s",
                s.duration_s, s.length_m, s.speed.mean, s.speed.median, s.speed.p95, s.speed.max,
                s.angular_rate.mean, s.angular_rate.median, s.angular_rate.p95, s.angular_rate.max,
                s.acceleration.mean, s.acceleration.median, s.acceleration.p95, s.acceleration.max,
                s.stationary_start_s);
  return text;
}

}  // namespace crvios::sim
