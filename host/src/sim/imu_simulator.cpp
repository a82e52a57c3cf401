#include "crvios/host/sim/imu_simulator.hpp"

#include "crvios/host/sim/rng.hpp"

#include <algorithm>
#include <cmath>

namespace crvios::sim {

void ideal_imu(const core::BodyState& s, const ImuCalibration& imu, Eigen::Vector3d& gyro_i, Eigen::Vector3d& accel_i) {
  const Eigen::Matrix3d R_w_b = s.q_w_b.toRotationMatrix();
  const Eigen::Matrix3d R_b_i = imu.T_b_i.linear();
  const Eigen::Vector3d r = imu.T_b_i.translation();
  const Eigen::Vector3d a_w_i =
      s.a_w_b + R_w_b * (s.alpha_b.cross(r) + s.omega_b.cross(s.omega_b.cross(r)));
  const Eigen::Vector3d g_w(0, 0, -imu.gravity_magnitude);
  const Eigen::Matrix3d R_w_i = R_w_b * R_b_i;
  gyro_i = R_b_i.transpose() * s.omega_b;
  accel_i = R_w_i.transpose() * (a_w_i - g_w);
}

double vibration_onset_for(double stationary_start_s) { return std::max(0.0, stationary_start_s - 1.0); }

std::vector<ImuRecord> simulate_imu(const core::Trajectory& trajectory, const ImuCalibration& imu,
                                    const std::vector<int64_t>& t_ns, int64_t origin_ns,
                                    const ImuNoiseOptions& noise) {
  const double dt = 1.0 / imu.rate_hz;
  const double sd_g = imu.gyro_noise_density / std::sqrt(dt);
  const double sd_a = imu.accel_noise_density / std::sqrt(dt);
  const double sb_g = imu.gyro_random_walk * std::sqrt(dt);
  const double sb_a = imu.accel_random_walk * std::sqrt(dt);
  // Separate streams, so that switching one noise source off leaves the
  // others' draws unchanged.
  Rng white(stream_id(noise.seed, 0x1A1Full, 1));
  Rng walk(stream_id(noise.seed, 0x1A1Full, 2));
  auto draw3 = [](Rng& rng) {
    const double x = rng.gaussian(), y = rng.gaussian(), z = rng.gaussian();
    return Eigen::Vector3d(x, y, z);
  };

  Rng vib_g(stream_id(noise.seed, 0x1A1Full, 3)), vib_a(stream_id(noise.seed, 0x1A1Full, 4));
  const std::vector<Eigen::Vector3d> extra_g = colored_noise(t_ns.size(), imu.rate_hz, noise.gyro_vibration, vib_g);
  const std::vector<Eigen::Vector3d> extra_a = colored_noise(t_ns.size(), imu.rate_hz, noise.accel_vibration, vib_a);

  auto vibration_gain = [&](int64_t t) {
    const double since = static_cast<double>(t - t_ns.front()) * 1e-9 - noise.vibration_onset_s;
    if (noise.vibration_ramp_s <= 0.0) return since >= 0.0 ? 1.0 : 0.0;
    const double x = std::clamp(since / noise.vibration_ramp_s, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
  };

  std::vector<ImuRecord> out;
  out.reserve(t_ns.size());
  Eigen::Vector3d bg = noise.bias_gyro0, ba = noise.bias_accel0;
  for (int64_t t : t_ns) {
    ImuRecord r;
    r.t_ns = t;
    ideal_imu(trajectory.state(static_cast<double>(t - origin_ns) * 1e-9), imu, r.gyro_i, r.accel_i);
    r.bias_gyro = bg;
    r.bias_accel = ba;
    const double gain = vibration_gain(t);
    r.gyro_i += bg + gain * extra_g[out.size()];
    r.accel_i += ba + gain * extra_a[out.size()];
    if (noise.white_noise) {
      r.gyro_i += sd_g * draw3(white);
      r.accel_i += sd_a * draw3(white);
    }
    if (noise.bias_random_walk) {
      bg += sb_g * draw3(walk);
      ba += sb_a * draw3(walk);
    }
    out.push_back(r);
  }
  return out;
}

}  // namespace crvios::sim
