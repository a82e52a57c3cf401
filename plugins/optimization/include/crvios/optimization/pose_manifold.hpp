// Pose parameter block and its manifold, shared by every factor of the
// optimization library.
//
// Layout (7 doubles, ambient):  x = [p_x, p_y, p_z, q_x, q_y, q_z, q_w]
//   p: position of the body frame b in the world frame w (p_w_b);
//   q: Hamilton unit quaternion R_w_b (maps body vectors to world), stored
//      x, y, z, w as Eigen::Quaterniond::coeffs() so Eigen::Map works on it.
// The same block type holds the camera-IMU extrinsic T_i_c (p_i_c, q_i_c).
//
// Tangent (6 doubles): delta = [dp (3), dtheta (3)], with
//   x [+] delta = ( p + dp,  q * Exp(dtheta) )
// i.e. the position is perturbed additively in the world frame and the
// rotation on the RIGHT (a body-frame rotation vector). Minus is the inverse:
//   y [-] x = ( p_y - p_x,  Log(q_x^-1 * q_y) ).
//
// Jacobian convention ("lifted" ambient Jacobians, as VINS-Mono): every cost
// function in this library computes its Jacobian with respect to the tangent
// perturbation delta above at delta = 0, and reports it as the 7-column
// ambient Jacobian [J_tangent | 0]. PlusJacobian() is accordingly the 7x6
// matrix [I_6; 0] and MinusJacobian() the 6x7 matrix [I_6 | 0], so that
// Ceres's product J_ambient * PlusJacobian is exactly J_tangent. These are not
// the derivatives of the quaternion coefficients; a cost function that is not
// written to this convention (autodiff on the quaternion, say) must not share
// a pose block that uses this manifold.
#pragma once

#include <ceres/manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace crvios::optimization {

inline constexpr int kPoseSize = 7;
inline constexpr int kPoseTangentSize = 6;

/// Views of a pose block (no copies).
inline Eigen::Map<const Eigen::Vector3d> pose_position(const double* x) { return Eigen::Map<const Eigen::Vector3d>(x); }
inline Eigen::Map<const Eigen::Quaterniond> pose_rotation(const double* x) {
  return Eigen::Map<const Eigen::Quaterniond>(x + 3);
}

/// Writes (p, q) into a pose block; q is normalized.
void set_pose(double* x, const Eigen::Vector3d& p, const Eigen::Quaterniond& q);

/// Writes a tangent Jacobian (rows x 6, any storage) into the lifted
/// row-major rows x 7 ambient layout [J | 0] that Ceres gets from a cost
/// function on a pose block.
void write_lifted_pose_jacobian(const Eigen::Ref<const Eigen::MatrixXd>& J_tangent, double* ambient);

/// y [-] x as above; y_minus_x has 6 entries.
void pose_minus(const double* y, const double* x, double* y_minus_x);

/// d((x [+] d) [-] x0)/dd at d = 0: diag(I_3, Jr^-1(Log(q0^-1 q))). The
/// marginalization prior uses it to turn its fixed Jacobian into the
/// Jacobian at the current estimate.
Eigen::Matrix<double, 6, 6> pose_minus_jacobian(const double* x, const double* x0);

class PoseManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kPoseSize; }
  int TangentSize() const override { return kPoseTangentSize; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  /// [I_6; 0] (lifted convention, see the file comment), row-major 7x6.
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  /// [I_6 | 0] (lifted convention), row-major 6x7.
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

}  // namespace crvios::optimization
