#include "crvios/common/imu/propagation.hpp"

#include <algorithm>

#include "crvios/core/geometry/so3.hpp"

namespace crvios::common {

namespace {

/// Rotation over one step with a rate linear from w0 to w1: the midpoint
/// exponential plus the commutator correction (dt^2/12) w0 x w1 of the
/// Magnus expansion, which makes it third-order accurate.
Eigen::Quaterniond step_rotation(const Eigen::Vector3d& w0, const Eigen::Vector3d& w1, double dt) {
  const Eigen::Vector3d phi = 0.5 * (w0 + w1) * dt + (dt * dt / 12.0) * w0.cross(w1);
  return core::exp_quat(phi);
}

}  // namespace

ImuKinematics integrate_imu(const ImuKinematics& start, const Eigen::Vector3d& w0, const Eigen::Vector3d& a0,
                            const Eigen::Vector3d& w1, const Eigen::Vector3d& a1, double dt,
                            const Eigen::Vector3d& g_w) {
  ImuKinematics out;
  if (dt <= 0.0) return start;
  const Eigen::Vector3d w_mid = 0.5 * (w0 + w1);
  const Eigen::Vector3d a_mid = 0.5 * (a0 + a1);
  const Eigen::Quaterniond q_half = start.q_w_i * step_rotation(w0, w_mid, 0.5 * dt);
  const Eigen::Quaterniond q_end = start.q_w_i * step_rotation(w0, w1, dt);
  const Eigen::Matrix3d R0 = start.q_w_i.toRotationMatrix();
  const Eigen::Matrix3d Rh = q_half.toRotationMatrix();
  const Eigen::Matrix3d R1 = q_end.toRotationMatrix();

  // RK4 on (p, v): acceleration depends on time only (through R(t), a(t)).
  const Eigen::Vector3d acc0 = R0 * a0 + g_w;
  const Eigen::Vector3d acch = Rh * a_mid + g_w;
  const Eigen::Vector3d acc1 = R1 * a1 + g_w;
  const Eigen::Vector3d& v0 = start.v_w_i;
  const Eigen::Vector3d k1v = acc0, k1p = v0;
  const Eigen::Vector3d k2v = acch, k2p = v0 + 0.5 * dt * k1v;
  const Eigen::Vector3d k3v = acch, k3p = v0 + 0.5 * dt * k2v;
  const Eigen::Vector3d k4v = acc1, k4p = v0 + dt * k3v;
  out.q_w_i = q_end.normalized();
  out.v_w_i = v0 + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  out.p_w_i = start.p_w_i + dt / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
  return out;
}

ImuMeasurement interpolate(const ImuMeasurement& a, const ImuMeasurement& b, int64_t t_ns) {
  ImuMeasurement m;
  m.t_ns = t_ns;
  if (b.t_ns <= a.t_ns) {
    m.gyro = b.gyro;
    m.accel = b.accel;
    return m;
  }
  const double s = std::clamp(static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns), 0.0, 1.0);
  m.gyro = (1.0 - s) * a.gyro + s * b.gyro;
  m.accel = (1.0 - s) * a.accel + s * b.accel;
  return m;
}

Eigen::Quaterniond integrate_gyro(const std::vector<ImuMeasurement>& samples, int64_t t0_ns, int64_t t1_ns,
                                  const Eigen::Vector3d& bias_gyro) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (t1_ns <= t0_ns || samples.empty()) return q;
  // Rate at an arbitrary time: interpolated inside the span, held outside.
  auto rate_at = [&](int64_t t) -> Eigen::Vector3d {
    if (t <= samples.front().t_ns) return samples.front().gyro - bias_gyro;
    if (t >= samples.back().t_ns) return samples.back().gyro - bias_gyro;
    const auto it = std::lower_bound(samples.begin(), samples.end(), t,
                                     [](const ImuMeasurement& m, int64_t tt) { return m.t_ns < tt; });
    return interpolate(*(it - 1), *it, t).gyro - bias_gyro;
  };
  // Breakpoints: t0, every sample strictly inside (t0, t1), t1.
  int64_t t_prev = t0_ns;
  Eigen::Vector3d w_prev = rate_at(t0_ns);
  auto it = std::upper_bound(samples.begin(), samples.end(), t0_ns,
                             [](int64_t tt, const ImuMeasurement& m) { return tt < m.t_ns; });
  for (; it != samples.end() && it->t_ns < t1_ns; ++it) {
    const Eigen::Vector3d w = it->gyro - bias_gyro;
    q = q * step_rotation(w_prev, w, 1e-9 * static_cast<double>(it->t_ns - t_prev));
    t_prev = it->t_ns;
    w_prev = w;
  }
  const Eigen::Vector3d w_end = rate_at(t1_ns);
  q = q * step_rotation(w_prev, w_end, 1e-9 * static_cast<double>(t1_ns - t_prev));
  return q.normalized();
}

}  // namespace crvios::common
