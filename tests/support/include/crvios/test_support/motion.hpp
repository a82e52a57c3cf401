// Image-free ground truth for estimator tests: a smooth trajectory through a
// box room (stationary at the start, as EuRoC), exact or noisy 200 Hz IMU
// with the EuRoC noise model, and a cloud of landmarks on the walls. Header
// only; shared by the tests of the shared estimator code and of every
// estimator.
#pragma once

#include <crvios/common/imu/propagation.hpp>
#include <crvios/core/geometry/so3.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>
#include <crvios/test_support/draws.hpp>

namespace crvios::test_support {

struct TruthSample {
  Eigen::Matrix3d R_w_i;
  Eigen::Vector3d p_w_i, v_w_i, a_w, w_i;
};

/// Stationary until t_still, then a smooth 3D motion ramping in over 2 s;
/// `shake` (rad) adds a 2-3 Hz attitude oscillation, as a hand-held or
/// flying rig has, whose rates change within a frame period.
class Trajectory {
 public:
  explicit Trajectory(double t_still = 1.5, double amplitude = 1.0, double shake = 0.0)
      : t_still_(t_still), amp_(amplitude), shake_(shake) {}

  Eigen::Vector3d position(double t) const {
    const double r = ramp(t);
    return Eigen::Vector3d(0.0, 0.0, 1.5) +
           r * amp_ * Eigen::Vector3d(1.6 * std::sin(0.55 * t), 1.2 * std::sin(0.8 * t + 0.7) - 1.2 * std::sin(0.7),
                                      0.4 * std::sin(1.1 * t + 0.3) - 0.4 * std::sin(0.3));
  }
  Eigen::Matrix3d rotation(double t) const {
    const double r = ramp(t);
    double yaw = r * 0.9 * std::sin(0.35 * t), pitch = r * 0.15 * std::sin(0.9 * t), roll = r * 0.12 * std::sin(1.3 * t);
    if (shake_ != 0.0) {
      yaw += r * shake_ * std::sin(2.0 * M_PI * 2.3 * t);
      pitch += r * shake_ * std::sin(2.0 * M_PI * 3.1 * t + 1.0);
      roll += r * shake_ * std::sin(2.0 * M_PI * 2.7 * t + 2.0);
    }
    // Base attitude of the EuRoC MAV: IMU x up, the cameras (IMU z) looking along world x.
    Eigen::Matrix3d R0;
    R0 << 0, 0, 1, 0, -1, 0, 1, 0, 0;
    return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
               .toRotationMatrix() *
           R0;
  }
  TruthSample at(double t) const {
    TruthSample s;
    s.R_w_i = rotation(t);
    s.p_w_i = position(t);
    // Fourth-order central differences: truncation ~h^4, rounding ~eps/h^2.
    const double h = 1e-3;
    const Eigen::Vector3d pm2 = position(t - 2 * h), pm1 = position(t - h), pp1 = position(t + h),
                          pp2 = position(t + 2 * h);
    s.v_w_i = (pm2 - 8.0 * pm1 + 8.0 * pp1 - pp2) / (12.0 * h);
    s.a_w = (-pm2 + 16.0 * pm1 - 30.0 * s.p_w_i + 16.0 * pp1 - pp2) / (12.0 * h * h);
    const double hr = 1e-5;
    s.w_i = crvios::core::log_so3(rotation(t - hr).transpose() * rotation(t + hr)) / (2.0 * hr);
    return s;
  }
  double t_still() const { return t_still_; }

 private:
  double ramp(double t) const {
    // Quintic smoothstep: C2, so acceleration is continuous at the start.
    const double x = std::clamp((t - t_still_) / 2.0, 0.0, 1.0);
    return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
  }
  double t_still_, amp_, shake_;
};

struct ImuNoise {
  double gyro_nd = 1.6968e-4, gyro_rw = 1.9393e-5, accel_nd = 2.0e-3, accel_rw = 3.0e-3;
};

struct ImuStream {
  std::vector<crvios::common::ImuMeasurement> samples;
  std::vector<Eigen::Vector3d> bias_g, bias_a;  ///< true biases per sample
};

inline ImuStream make_imu(const Trajectory& traj, double duration, double rate, bool noisy, uint32_t seed,
                          const ImuNoise& n = {}, Eigen::Vector3d bg = Eigen::Vector3d(0.002, -0.003, 0.001),
                          Eigen::Vector3d ba = Eigen::Vector3d(0.03, -0.02, 0.04)) {
  ImuStream out;
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  auto randn = [&] { return draw3(N, rng); };
  const double dt = 1.0 / rate;
  const Eigen::Vector3d g(0, 0, -9.81);
  if (!noisy) {
    bg.setZero();
    ba.setZero();
  }
  const int count = static_cast<int>(duration * rate) + 1;
  for (int k = 0; k < count; ++k) {
    const double t = k * dt;
    const TruthSample s = traj.at(t);
    crvios::common::ImuMeasurement m;
    m.t_ns = static_cast<int64_t>(std::llround(t * 1e9));
    m.gyro = s.w_i + bg;
    m.accel = s.R_w_i.transpose() * (s.a_w - g) + ba;
    if (noisy) {
      m.gyro += n.gyro_nd / std::sqrt(dt) * randn();
      m.accel += n.accel_nd / std::sqrt(dt) * randn();
    }
    out.samples.push_back(m);
    out.bias_g.push_back(bg);
    out.bias_a.push_back(ba);
    if (noisy) {
      bg += n.gyro_rw * std::sqrt(dt) * randn();
      ba += n.accel_rw * std::sqrt(dt) * randn();
    }
  }
  return out;
}

/// Landmarks on the walls, floor and ceiling of a 10 x 10 x 4 m room.
inline std::vector<Eigen::Vector3d> make_room(int count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  for (int k = 0; k < count; ++k) {
    const int face = static_cast<int>(U(rng) * 6.0) % 6;
    const double a = -5.0 + 10.0 * U(rng), b = -5.0 + 10.0 * U(rng), h = 4.0 * U(rng);
    // Small depth relief so the walls are not exact planes.
    const double e = 0.2 * (U(rng) - 0.5);
    switch (face) {
      case 0: pts.emplace_back(5.0 + e, a, h); break;
      case 1: pts.emplace_back(-5.0 + e, a, h); break;
      case 2: pts.emplace_back(a, 5.0 + e, h); break;
      case 3: pts.emplace_back(a, -5.0 + e, h); break;
      case 4: pts.emplace_back(a, b, 0.0 + std::abs(e)); break;
      default: pts.emplace_back(a, b, 4.0 - std::abs(e)); break;
    }
  }
  return pts;
}

}  // namespace crvios::test_support
