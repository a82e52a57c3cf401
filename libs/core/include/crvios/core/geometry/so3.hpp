// Rotation helpers on SO(3) shared by the estimators and the host.
//
// Conventions: Hamilton quaternions (Eigen), R_a_b maps vectors from frame b
// to frame a. Exp/Log are the exponential and logarithm maps between so(3)
// (a rotation vector, axis * angle) and SO(3). Near zero angle the closed
// forms lose precision (sin(t)/t, (1-cos t)/t^2 are 0/0), so below a small
// threshold the Taylor series are used instead, as Sophus does; near pi, Log
// goes through the quaternion with atan2, which stays well conditioned.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace crvios::core {

/// Angles below this use series expansions (their error is below 1e-16 there).
inline constexpr double kSmallAngle = 1e-8;

/// [v]x: skew(v) * w == v.cross(w).
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// Inverse of skew() for a skew-symmetric matrix (uses the antisymmetric part).
inline Eigen::Vector3d vee(const Eigen::Matrix3d& m) {
  return 0.5 * Eigen::Vector3d(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
}

/// Exp as a unit quaternion.
inline Eigen::Quaterniond exp_quat(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  double real, imag_factor;
  if (theta < kSmallAngle) {
    // cos(t/2) and sin(t/2)/t to second order.
    real = 1.0 - theta2 / 8.0;
    imag_factor = 0.5 - theta2 / 48.0;
  } else {
    real = std::cos(0.5 * theta);
    imag_factor = std::sin(0.5 * theta) / theta;
  }
  Eigen::Quaterniond q(real, imag_factor * phi.x(), imag_factor * phi.y(), imag_factor * phi.z());
  q.normalize();
  return q;
}

/// Exp as a rotation matrix (Rodrigues).
inline Eigen::Matrix3d exp_so3(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta2 < kSmallAngle * kSmallAngle) return Eigen::Matrix3d::Identity() + W + 0.5 * W * W;
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() + (std::sin(theta) / theta) * W + ((1.0 - std::cos(theta)) / theta2) * W * W;
}

/// Log of a unit quaternion: the rotation vector with angle in [0, pi].
inline Eigen::Vector3d log_quat(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  // q and -q are the same rotation; pick w >= 0 so the angle is <= pi.
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < kSmallAngle) {
    // 2 * atan2(s, w) / s ~= 2 / w * (1 - s^2 / (3 w^2)).
    return (2.0 / q.w()) * (1.0 - s * s / (3.0 * q.w() * q.w())) * v;
  }
  return (2.0 * std::atan2(s, q.w()) / s) * v;
}

/// Log of a rotation matrix.
inline Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) { return log_quat(Eigen::Quaterniond(R)); }

/// Right Jacobian of SO(3): Exp(phi + d) ~= Exp(phi) Exp(Jr(phi) d).
inline Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta2 < 1e-10) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 6.0;
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() - ((1.0 - std::cos(theta)) / theta2) * W +
         ((theta - std::sin(theta)) / (theta2 * theta)) * W * W;
}

/// Inverse of the right Jacobian.
inline Eigen::Matrix3d right_jacobian_inverse(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta2 < 1e-10) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 12.0;
  const double theta = std::sqrt(theta2);
  const double coeff = 1.0 / theta2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() + 0.5 * W + coeff * W * W;
}

/// Nearest rotation matrix (polar decomposition through the quaternion);
/// removes the drift accumulated by repeated products.
inline Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& R) {
  return Eigen::Quaterniond(R).normalized().toRotationMatrix();
}

/// Rotation R_w_i (yaw left free at 0) that takes the measured specific force
/// direction at rest, f_i (reads +g upward), to +z of the world.
/// Out of line (so3.cpp): Eigen's FromTwoVectors instantiates an SVD, which
/// took 6 s of compile time in every file that includes this header.
Eigen::Quaterniond gravity_aligned_rotation(const Eigen::Vector3d& f_i);

/// Yaw of R_w_b about world z (ZYX convention), radians.
inline double yaw_of(const Eigen::Matrix3d& R_w_b) { return std::atan2(R_w_b(1, 0), R_w_b(0, 0)); }

}  // namespace crvios::core
