// Reprojection factors on the shared camera model (crvios::core::CameraModel).
//
// Residual: in PIXELS, r = S (project(p_c) - uv), with S = I / sigma_px.
// Why pixels and not the normalized plane: the camera model's project()
// applies the distortion (radtan or equidistant) exactly, with its analytic
// Jacobian, so observations need no undistortion and the noise is isotropic
// where it arises (the detector and KLT work in pixels); on the normalized
// plane the pixel noise is anisotropic after undistortion of a wide or
// fisheye lens. One residual space for both forms keeps vins and okvis
// weights comparable (sigma_px; okvis scales it with the keypoint size).
//
// Frames: w world, b body (IMU), c camera. T_b_c is the camera-IMU extrinsic
// (crvios_camera_calibration::T_i_c), stored as a pose block [p_b_c, q_b_c].
// Every pose-like block uses pose_manifold.hpp: Jacobians are with respect to
// (dp additive, dtheta on the right) and reported lifted, [J | 0] (2 x 7).
//
// InverseDepthFactor (VINS-Mono): a feature first seen in anchor frame a with
// normalized undistorted bearing f_a = (x, y, 1), parameterized by its
// inverse depth rho along f_a (so p_ca = f_a / rho), observed at pixel uv in
// target frame t:
//   p_ba = R_b_c p_ca + p_b_c,      p_w = R_w_ba p_ba + p_w_ba,
//   p_bt = R_w_bt^T (p_w - p_w_bt),  p_ct = R_b_c^T (p_bt - p_b_c).
//   Blocks: [0] pose_a 7, [1] pose_t 7, [2] T_b_c 7, [3] rho 1.
// InverseDepthTdFactor (VINS-Mono's ProjectionTdFactor, on pixels): the same
// with the camera-IMU time offset t_d (t_imu = t_cam + t_d) as a fifth
// block. Each slot's time was set at stamp + t_d as it was then (td_a, td_t);
// at the current t_d the image lies (t_d - td_x) after its slot, so the
// observations are moved back along their measured velocities:
//   f_a = (n_a - (t_d - td_a) v_a, 1),   uv = uv_t - (t_d - td_t) w_t
// with v_a on the normalized plane (1/s) and w_t in pixels (px/s).
//   Blocks: [0] pose_a 7, [1] pose_t 7, [2] T_b_c 7, [3] rho 1, [4] t_d 1 (s).
// PointFactor (okvis): a world point p_w observed at uv in frame t:
//   Blocks: [0] pose_t 7, [1] T_b_c 7, [2] p_w 3.
//
// Evaluate returns false (Ceres then rejects the step; the marginalizer drops
// the residual) when the point is not in front of the target camera
// (z < kMinDepth) or, for the inverse depth, rho <= 0. jacobians == nullptr or
// jacobians[k] == nullptr: that Jacobian is not wanted. The robust loss is
// the caller's: pass it to ceres::Problem::AddResidualBlock (and to the
// marginalizer) with this cost function.
#pragma once

#include <crvios/core/camera/camera_model.hpp>

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <memory>

namespace crvios::optimization {

/// Points closer than this along the optical axis (metres) are rejected.
inline constexpr double kMinDepth = 1e-3;

class InverseDepthFactor final : public ceres::SizedCostFunction<2, 7, 7, 7, 1> {
 public:
  /// anchor_normalized: (x, y) of the anchor observation on the normalized
  /// undistorted plane (CameraModel::pixel_to_normalized); target_uv: pixel
  /// in the target frame; sigma_px > 0. Throws std::invalid_argument on a
  /// null camera or a non-positive sigma.
  InverseDepthFactor(std::shared_ptr<const core::CameraModel> camera, const Eigen::Vector2d& anchor_normalized,
                     const Eigen::Vector2d& target_uv, double sigma_px);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::shared_ptr<const core::CameraModel> camera_;
  Eigen::Vector3d f_a_;
  Eigen::Vector2d uv_;
  double inv_sigma_;
};

/// One observation's time: its velocity and the t_d its slot was stamped with.
struct ObservationTiming {
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  ///< normalized 1/s (anchor) or px/s (target)
  double td_s = 0.0;                                   ///< t_d when the slot's time was set, seconds
};

class InverseDepthTdFactor final : public ceres::SizedCostFunction<2, 7, 7, 7, 1, 1> {
 public:
  /// As InverseDepthFactor, with each side's timing (anchor: normalized
  /// velocity; target: pixel velocity).
  InverseDepthTdFactor(std::shared_ptr<const core::CameraModel> camera, const Eigen::Vector2d& anchor_normalized,
                       const ObservationTiming& anchor, const Eigen::Vector2d& target_uv,
                       const ObservationTiming& target, double sigma_px);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::shared_ptr<const core::CameraModel> camera_;
  Eigen::Vector2d n_a_, uv_;
  ObservationTiming anchor_, target_;
  double inv_sigma_;
};

class PointFactor final : public ceres::SizedCostFunction<2, 7, 7, 3> {
 public:
  PointFactor(std::shared_ptr<const core::CameraModel> camera, const Eigen::Vector2d& uv, double sigma_px);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::shared_ptr<const core::CameraModel> camera_;
  Eigen::Vector2d uv_;
  double inv_sigma_;
};

}  // namespace crvios::optimization
