#include "crvios/optimization/reprojection_factors.hpp"

#include "crvios/optimization/pose_manifold.hpp"

#include <crvios/core/geometry/so3.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

namespace crvios::optimization {

using core::skew;
using Matrix23 = Eigen::Matrix<double, 2, 3>;
using Matrix26 = Eigen::Matrix<double, 2, 6>;

namespace {

void check_arguments(const std::shared_ptr<const core::CameraModel>& camera, double sigma_px, const char* who) {
  if (!camera) throw std::invalid_argument(std::string(who) + ": null camera");
  if (!std::isfinite(sigma_px) || sigma_px <= 0.0) {
    throw std::invalid_argument(std::string(who) + ": sigma_px must be finite and > 0, got " +
                                std::to_string(sigma_px));
  }
}

/// Whitened pixel residual of p_c and, if wanted, d r / d p_c. False when the
/// point is not in front of the camera.
bool pixel_residual(const core::CameraModel& camera, const Eigen::Vector3d& p_c, const Eigen::Vector2d& uv,
                    double inv_sigma, double* residuals, Matrix23* J_r_pc) {
  if (!(p_c.z() >= kMinDepth)) return false;
  Matrix23 J_uv_pc;
  const Eigen::Vector2d predicted = camera.project(p_c, J_r_pc != nullptr ? &J_uv_pc : nullptr);
  Eigen::Map<Eigen::Vector2d>{residuals} = inv_sigma * (predicted - uv);
  if (J_r_pc != nullptr) *J_r_pc = inv_sigma * J_uv_pc;
  return true;
}

/// d p_c / d(T_b_c tangent) of p_c = R_b_c^T (p_b - p_b_c) with p_b held
/// fixed; the inverse-depth factor adds the anchor side, where p_b moves too.
Eigen::Matrix<double, 3, 6> d_pc_d_extrinsic_outer(const Eigen::Matrix3d& R_c_b, const Eigen::Vector3d& p_c) {
  Eigen::Matrix<double, 3, 6> J;
  J.leftCols<3>() = -R_c_b;
  J.rightCols<3>() = skew(p_c);
  return J;
}

/// A pose block as a rotation matrix and a translation.
struct Rigid {
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
};
Rigid rigid(const double* pose) { return {pose_rotation(pose).toRotationMatrix(), pose_position(pose)}; }

/// A world point seen from target body pose T_w_b through extrinsic T_b_c:
/// the shared second half of both factors.
struct TargetView {
  Eigen::Vector3d p_b, p_c;
  Eigen::Matrix3d R_c_b, R_c_w;
  Matrix23 J_r_pc;  ///< set when Jacobians are wanted
};

/// Residual of p_w in the target camera; false when it is not in front.
bool view_from_target(const core::CameraModel& camera, const Rigid& T_w_b, const Rigid& T_b_c,
                      const Eigen::Vector3d& p_w, const Eigen::Vector2d& uv, double inv_sigma, double* residuals,
                      bool want_jacobians, TargetView& view) {
  view.p_b = T_w_b.R.transpose() * (p_w - T_w_b.p);
  view.R_c_b = T_b_c.R.transpose();
  view.p_c = view.R_c_b * (view.p_b - T_b_c.p);
  view.R_c_w = view.R_c_b * T_w_b.R.transpose();
  return pixel_residual(camera, view.p_c, uv, inv_sigma, residuals, want_jacobians ? &view.J_r_pc : nullptr);
}

/// d r / d(target pose tangent).
Matrix26 target_pose_jacobian(const TargetView& view) {
  Matrix26 J;
  J.leftCols<3>() = -view.J_r_pc * view.R_c_w;
  J.rightCols<3>() = view.J_r_pc * view.R_c_b * skew(view.p_b);
  return J;
}

}  // namespace

InverseDepthFactor::InverseDepthFactor(std::shared_ptr<const core::CameraModel> camera,
                                       const Eigen::Vector2d& anchor_normalized, const Eigen::Vector2d& target_uv,
                                       double sigma_px)
    : camera_(std::move(camera)), f_a_(anchor_normalized.x(), anchor_normalized.y(), 1.0), uv_(target_uv) {
  check_arguments(camera_, sigma_px, "InverseDepthFactor");
  inv_sigma_ = 1.0 / sigma_px;
}

namespace {

/// The inverse-depth residual of anchor bearing f_a observed at uv, with the
/// Jacobians of blocks 0-3 where wanted; *J_r_pca (if given) is d r / d p_ca,
/// through which the time-offset factor adds its column.
bool inverse_depth_residual(const core::CameraModel& camera, const Eigen::Vector3d& f_a, const Eigen::Vector2d& uv,
                            double inv_sigma, double const* const* parameters, double* residuals, double** jacobians,
                            Matrix23* J_r_pca) {
  const double rho = parameters[3][0];
  if (!(rho > 0.0)) return false;
  const Rigid T_w_ba = rigid(parameters[0]);
  const Rigid T_b_c = rigid(parameters[2]);
  const Eigen::Vector3d p_ca = f_a / rho;
  const Eigen::Vector3d p_ba = T_b_c.R * p_ca + T_b_c.p;
  const Eigen::Vector3d p_w = T_w_ba.R * p_ba + T_w_ba.p;
  TargetView view;
  const bool want = jacobians != nullptr || J_r_pca != nullptr;
  if (!view_from_target(camera, rigid(parameters[1]), T_b_c, p_w, uv, inv_sigma, residuals, want, view)) {
    return false;
  }
  if (!want) return true;
  const Eigen::Matrix3d R_ct_ca = view.R_c_w * T_w_ba.R * T_b_c.R;
  if (J_r_pca != nullptr) *J_r_pca = view.J_r_pc * R_ct_ca;
  if (jacobians == nullptr) return true;

  if (jacobians[0] != nullptr) {
    Matrix26 J;
    J.leftCols<3>() = view.J_r_pc * view.R_c_w;
    J.rightCols<3>() = view.J_r_pc * view.R_c_w * T_w_ba.R * -skew(p_ba);
    write_lifted_pose_jacobian(J, jacobians[0]);
  }
  if (jacobians[1] != nullptr) write_lifted_pose_jacobian(target_pose_jacobian(view), jacobians[1]);
  if (jacobians[2] != nullptr) {
    // T_b_c enters twice: where the anchor ray leaves the anchor camera, and
    // where the point enters the target camera.
    Eigen::Matrix<double, 3, 6> J_pc = d_pc_d_extrinsic_outer(view.R_c_b, view.p_c);
    J_pc.leftCols<3>() += view.R_c_w * T_w_ba.R;
    J_pc.rightCols<3>() += -R_ct_ca * skew(p_ca);
    write_lifted_pose_jacobian(view.J_r_pc * J_pc, jacobians[2]);
  }
  if (jacobians[3] != nullptr) {
    Eigen::Map<Eigen::Vector2d>{jacobians[3]} = view.J_r_pc * R_ct_ca * (-f_a / (rho * rho));
  }
  return true;
}

}  // namespace

bool InverseDepthFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  return inverse_depth_residual(*camera_, f_a_, uv_, inv_sigma_, parameters, residuals, jacobians, nullptr);
}

InverseDepthTdFactor::InverseDepthTdFactor(std::shared_ptr<const core::CameraModel> camera,
                                           const Eigen::Vector2d& anchor_normalized, const ObservationTiming& anchor,
                                           const Eigen::Vector2d& target_uv, const ObservationTiming& target,
                                           double sigma_px)
    : camera_(std::move(camera)), n_a_(anchor_normalized), uv_(target_uv), anchor_(anchor), target_(target) {
  check_arguments(camera_, sigma_px, "InverseDepthTdFactor");
  inv_sigma_ = 1.0 / sigma_px;
}

bool InverseDepthTdFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double td = parameters[4][0];
  const Eigen::Vector2d n_a = n_a_ - (td - anchor_.td_s) * anchor_.velocity;
  const Eigen::Vector3d f_a(n_a.x(), n_a.y(), 1.0);
  const Eigen::Vector2d uv = uv_ - (td - target_.td_s) * target_.velocity;
  const bool want_td = jacobians != nullptr && jacobians[4] != nullptr;
  Matrix23 J_r_pca;
  if (!inverse_depth_residual(*camera_, f_a, uv, inv_sigma_, parameters, residuals, jacobians,
                              want_td ? &J_r_pca : nullptr)) {
    return false;
  }
  if (want_td) {
    // d p_ca / d t_d = -(v_a, 0) / rho; d(-uv) / d t_d = w_t, whitened.
    const Eigen::Vector3d d_pca(-anchor_.velocity.x() / parameters[3][0], -anchor_.velocity.y() / parameters[3][0], 0.0);
    Eigen::Map<Eigen::Vector2d>{jacobians[4]} = J_r_pca * d_pca + inv_sigma_ * target_.velocity;
  }
  return true;
}

PointFactor::PointFactor(std::shared_ptr<const core::CameraModel> camera, const Eigen::Vector2d& uv,
                         double sigma_px)
    : camera_(std::move(camera)), uv_(uv) {
  check_arguments(camera_, sigma_px, "PointFactor");
  inv_sigma_ = 1.0 / sigma_px;
}

bool PointFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> p_w(parameters[2]);
  TargetView view;
  if (!view_from_target(*camera_, rigid(parameters[0]), rigid(parameters[1]), p_w, uv_, inv_sigma_, residuals,
                        jacobians != nullptr, view)) {
    return false;
  }
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) write_lifted_pose_jacobian(target_pose_jacobian(view), jacobians[0]);
  if (jacobians[1] != nullptr) {
    write_lifted_pose_jacobian(view.J_r_pc * d_pc_d_extrinsic_outer(view.R_c_b, view.p_c), jacobians[1]);
  }
  if (jacobians[2] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>{jacobians[2]} = view.J_r_pc * view.R_c_w;
  }
  return true;
}

}  // namespace crvios::optimization
