#include "crvios/host/sim/presets.hpp"

#include "crvios/host/error.hpp"
#include "crvios/host/sim/rng.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace crvios::sim {

Preset parse_preset(const std::string& text) {
  if (text == "easy") return Preset::Easy;
  if (text == "medium") return Preset::Medium;
  if (text == "difficult") return Preset::Difficult;
  throw InputError("--preset: expected easy, medium or difficult, found '" + text + "'");
}

std::string to_string(Preset preset) {
  switch (preset) {
    case Preset::Easy:
      return "easy";
    case Preset::Medium:
      return "medium";
    case Preset::Difficult:
      return "difficult";
  }
  return "?";
}

PresetTargets preset_targets(Preset preset) {
  switch (preset) {
    case Preset::Easy:
      return {0.33, 0.25, 0.3, "V2_01_easy ground truth, measured (0.33 m/s, 0.25 rad/s mean)"};
    case Preset::Medium:
      return {0.91, 0.56, 0.5, "V1_02_medium ground truth, measured (0.91 m/s, 0.56 rad/s mean)"};
    case Preset::Difficult:
      return {0.75, 0.62, 0.35,
              "V1_03_difficult as tabulated in the EuRoC paper (0.75 m/s, 0.62 rad/s; not measured here: no "
              "difficult ground truth on this machine)"};
  }
  return {};
}

namespace {

/// Random draws of one preset trajectory, reused while its scales are
/// searched, so that the search changes amplitudes and nothing else.
struct Draws {
  std::vector<double> heading_step, length_ar, climb_ar, yaw_rate_ar, pitch_ar, roll_ar;
  Eigen::Vector3d start;
  double heading0 = 0, yaw0 = 0;
};

std::vector<double> ar1(Rng& rng, size_t n, double rho) {
  std::vector<double> out(n);
  double x = rng.gaussian();
  const double innovation = std::sqrt(1 - rho * rho);
  for (size_t k = 0; k < n; ++k) {
    x = rho * x + innovation * rng.gaussian();
    out[k] = x;
  }
  return out;
}

Draws draw(size_t n, const Eigen::AlignedBox3d& volume, uint64_t seed) {
  Rng rng(stream_id(seed, 0x94E5E7u));
  Draws d;
  d.start = volume.center() + 0.5 * (volume.sizes().array() * Eigen::Array3d(rng.uniform(-0.5, 0.5),
                                                                             rng.uniform(-0.5, 0.5),
                                                                             rng.uniform(-0.5, 0.5)))
                                        .matrix();
  d.heading0 = rng.uniform(-M_PI, M_PI);
  d.yaw0 = rng.uniform(-M_PI, M_PI);
  d.heading_step.resize(n);
  for (double& h : d.heading_step) h = rng.gaussian();
  d.length_ar = ar1(rng, n, 0.8);
  d.climb_ar = ar1(rng, n, 0.7);
  d.yaw_rate_ar = ar1(rng, n, 0.6);
  d.pitch_ar = ar1(rng, n, 0.7);
  d.roll_ar = ar1(rng, n, 0.5);
  return d;
}

std::vector<Eigen::Vector3d> position_controls(const Draws& d, size_t rest, size_t n, double step,
                                               const Eigen::AlignedBox3d& volume) {
  std::vector<Eigen::Vector3d> c(rest, d.start);
  double heading = d.heading0;
  double climb_sign = 1;
  Eigen::Vector3d p = d.start;
  for (size_t k = rest; k < n; ++k) {
    heading += 0.7 * d.heading_step[k];
    const double length = step * std::exp(0.45 * d.length_ar[k]);
    Eigen::Vector3d delta(std::cos(heading), std::sin(heading), climb_sign * 0.3 * d.climb_ar[k]);
    delta *= length;
    Eigen::Vector3d next = p + delta;
    // Reflect at the walls of the flight volume, as a ball would.
    if (next.x() < volume.min().x() || next.x() > volume.max().x()) {
      heading = M_PI - heading;
      delta.x() = -delta.x();
    }
    if (next.y() < volume.min().y() || next.y() > volume.max().y()) {
      heading = -heading;
      delta.y() = -delta.y();
    }
    if (next.z() < volume.min().z() || next.z() > volume.max().z()) {
      climb_sign = -climb_sign;
      delta.z() = -delta.z();
    }
    next = (p + delta).cwiseMax(volume.min()).cwiseMin(volume.max());
    p = next;
    c.push_back(p);
  }
  return c;
}

std::vector<Eigen::Quaterniond> rotation_controls(const Draws& d, size_t rest, size_t n, double amplitude,
                                                  const Eigen::Isometry3d& T_b_c0) {
  std::vector<Eigen::Quaterniond> q;
  const Eigen::Matrix3d R_c_b = T_b_c0.linear().transpose();
  double yaw = d.yaw0;
  for (size_t k = 0; k < n; ++k) {
    const bool moving = k >= rest;
    if (moving) yaw += amplitude * 0.6 * d.yaw_rate_ar[k];
    const double pitch = 0.25 + (moving ? amplitude * 0.12 * d.pitch_ar[k] : 0.0);  // down-tilt, rad
    const double roll = moving ? amplitude * 0.10 * d.roll_ar[k] : 0.0;
    // Camera looking horizontally along yaw: z forward, x right, y down.
    Eigen::Matrix3d R_w_c;
    R_w_c.col(2) = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
    R_w_c.col(0) = Eigen::Vector3d(std::sin(yaw), -std::cos(yaw), 0);
    R_w_c.col(1) = Eigen::Vector3d(0, 0, -1);
    R_w_c = R_w_c * Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX()).toRotationMatrix() *
            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    q.emplace_back(R_w_c * R_c_b);
  }
  return q;
}

/// Scale in [lo, hi] at which measure(scale) == target (measure increasing).
template <class F>
double bisect(F measure, double target, double lo, double hi) {
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    (measure(mid) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

core::Trajectory make_preset_trajectory(Preset preset, double duration_s, double stationary_s,
                                  const Eigen::AlignedBox3d& flight_volume, const Eigen::Isometry3d& T_b_c0,
                                  uint64_t seed, MotionStats* stats) {
  return make_procedural_trajectory(preset_targets(preset), duration_s, stationary_s, flight_volume, T_b_c0, seed,
                                    stats);
}

core::Trajectory make_procedural_trajectory(const PresetTargets& target, double duration_s, double stationary_s,
                                      const Eigen::AlignedBox3d& flight_volume, const Eigen::Isometry3d& T_b_c0,
                                      uint64_t seed, MotionStats* stats) {
  if (!(duration_s > 0)) throw InputError("--duration must be > 0 s");
  const double h = target.knot_spacing_s;
  const double total = stationary_s + duration_s;
  // Control points c_0..c_{rest-1} coincide: the curve is constant on the
  // segments they alone span, i.e. until (rest - 3) h >= stationary_s.
  const auto rest = static_cast<size_t>(std::ceil(stationary_s / h)) + 3;
  const auto n = static_cast<size_t>(std::ceil(total / h)) + 4;
  const Draws d = draw(n, flight_volume, seed);
  const double t_end = total;

  auto make_position = [&](double step) {
    return core::UniformBSpline<3>(0.0, h, position_controls(d, rest, n, step, flight_volume));
  };
  auto make_rotation = [&](double amplitude) {
    std::vector<Eigen::Quaterniond> q = rotation_controls(d, rest, n, amplitude, T_b_c0);
    return core::UniformBSpline<4>(0.0, h, core::continuous_quaternions(q));
  };
  const core::UniformBSpline<4> still = make_rotation(0.0);
  const double step = bisect(
      [&](double s) { return measure_motion(core::Trajectory(make_position(s), still), 0, t_end, 0.02).speed.mean; },
      target.speed_mean, 0.0, 4.0 * h * target.speed_mean + 1.0);
  const core::UniformBSpline<3> position = make_position(step);
  const double amplitude = bisect(
      [&](double a) { return measure_motion(core::Trajectory(position, make_rotation(a)), 0, t_end, 0.02).angular_rate.mean; },
      target.angular_rate_mean, 0.0, 10.0);
  core::Trajectory trajectory(position, make_rotation(amplitude));
  if (stats) *stats = measure_motion(trajectory, 0, t_end, 0.005);
  return trajectory;
}

}  // namespace crvios::sim
