#include "crvios/msckf/online_calibration.hpp"

#include <crvios/core/geometry/so3.hpp>

#include <algorithm>

namespace crvios::msckf {

using core::skew;
using Eigen::Matrix3d;
using Eigen::Vector3d;

ShiftedPose shift_pose(const common::NavState& x, const Vector3d& gyro_corrected, const Vector3d& accel_corrected,
                       const Vector3d& g_w, double dt) {
  ShiftedPose s;
  const Matrix3d R = x.q_w_i.toRotationMatrix();
  const Vector3d phi = gyro_corrected * dt;
  const Vector3d a_w = R * accel_corrected + g_w;
  s.q_w_i = (x.q_w_i * core::exp_quat(phi)).normalized();
  s.p_w_i = x.p_w_i + x.v_w_i * dt + 0.5 * dt * dt * a_w;
  const Matrix3d R_s = s.q_w_i.toRotationMatrix();
  // R Exp(dtheta) Exp(phi) = R_s Exp(Exp(-phi) dtheta); the gyro bias enters
  // through phi = (w - b_g) dt, and d Exp(phi) = Exp(phi) Exp(J_r(phi) dphi).
  const Matrix3d Jr = core::right_jacobian(phi);
  s.J_imu.block<3, 3>(0, 0) = R_s.transpose() * R;
  s.J_imu.block<3, 3>(0, 9) = -dt * Jr;
  s.J_imu.block<3, 3>(3, 0) = -0.5 * dt * dt * R * skew(accel_corrected);
  s.J_imu.block<3, 3>(3, 3) = Matrix3d::Identity();
  s.J_imu.block<3, 3>(3, 6) = dt * Matrix3d::Identity();
  s.J_imu.block<3, 3>(3, 12) = -0.5 * dt * dt * R;
  s.J_dt.head<3>() = Jr * gyro_corrected;
  s.J_dt.tail<3>() = x.v_w_i + dt * a_w;
  return s;
}

common::ImuKinematics integrate_shift(const common::NavState& x, const common::ImuMeasurement& held,
                                      const std::deque<common::ImuMeasurement>& samples, int64_t t_ns,
                                      const Vector3d& g_w) {
  common::ImuKinematics k{x.q_w_i, x.p_w_i, x.v_w_i};
  int64_t t = x.t_ns;
  common::ImuMeasurement prev = held;
  for (const common::ImuMeasurement& m : samples) {
    if (m.t_ns <= t) {
      prev = m;
      continue;
    }
    // The rates at both ends of the step lie between the sample before it and m.
    const common::ImuMeasurement start = common::interpolate(prev, m, t);
    const common::ImuMeasurement end = common::interpolate(prev, m, std::min(m.t_ns, t_ns));
    k = common::integrate_imu(k, start.gyro - x.b_g, start.accel - x.b_a, end.gyro - x.b_g, end.accel - x.b_a,
                              1e-9 * static_cast<double>(end.t_ns - t), g_w);
    t = end.t_ns;
    prev = m;
    if (t >= t_ns) return k;
  }
  // Not covered: the last sample held, as process_frame does.
  return common::integrate_imu(k, prev.gyro - x.b_g, prev.accel - x.b_a, prev.gyro - x.b_g, prev.accel - x.b_a,
                               1e-9 * static_cast<double>(t_ns - t), g_w);
}

Eigen::Matrix<double, 3, 6> point_jacobian_extrinsics(const Vector3d& p_c, const Matrix3d& R_c_i) {
  // R_c_i becomes Exp(-dphi) R_c_i, so p_c becomes p_c + [p_c]x dphi.
  Eigen::Matrix<double, 3, 6> J;
  J.leftCols<3>() = skew(p_c);
  J.rightCols<3>() = -R_c_i;
  return J;
}

Eigen::Isometry3d correct_extrinsics(const Eigen::Isometry3d& T_i_c, const Eigen::Matrix<double, 6, 1>& d) {
  Eigen::Isometry3d out = T_i_c;
  Eigen::Quaterniond q(T_i_c.linear());
  out.linear() = (q * core::exp_quat(d.head<3>())).normalized().toRotationMatrix();
  out.translation() += d.tail<3>();
  return out;
}

}  // namespace crvios::msckf
