// Initialization of a stereo-inertial estimator in motion, from a short
// window of stereo-tracked features and preintegrated IMU (after the dynamic
// initializer of OpenVINS and the visual-inertial alignment of VINS-Mono,
// with the metric scale given by the stereo baseline):
//   1. poses of cam0 in the window, at metric scale: stereo points of the
//      first frame, then 3D-2D RANSAC PnP frame by frame against the points
//      triangulated so far (stereo_window_poses);
//   2. gyro bias by rotation alignment (gyro_bias_alignment.hpp), the
//      preintegrations repropagated at it;
//   3. linear alignment of the preintegrations from the first frame with
//      the known positions for the first velocity and the gravity vector,
//      hence every frame's velocity (align_known_scale); |g| must match the
//      calibrated gravity;
//   4. a visual-inertial bundle adjustment (poses, velocities, biases,
//      points) in the gravity-aligned frame: the IMU factors hold gravity
//      fixed, so the frames' tilt is what refines its direction;
//   5. gates on the result: reprojection RMS, inlier share, IMU residuals,
//      bias magnitudes.
// A window that fails any step is rejected with a reason; the next frame
// slides the window and tries again. A rig at rest or only rotating moves too
// little to pass step 1's translation gate: the static initializer
// (crvios/common/imu/static_init.hpp) is the one for starts at rest.
//
// Frames: w gravity-aligned world (z up), i (= b) the IMU, c0 and c1 the
// cameras, T_i_c mapping camera points to the IMU. The result's w has the
// yaw convention of the static initializer (core::gravity_aligned_rotation
// of the newest frame's up direction) and its origin at the newest IMU
// position, so a filter or window starts from it as from a static start.
#pragma once

#include "crvios/optimization/imu_preintegration.hpp"

#include <crvios/common/imu/nav_state.hpp>
#include <crvios/common/imu/propagation.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace crvios::optimization {

/// One feature of a frame as a stereo tracker gives it: an id kept along the
/// track, the normalized undistorted bearing in cam0 and, when matched in
/// this frame, in cam1.
struct StereoFeature {
  uint64_t id = 0;
  Eigen::Vector2d n0 = Eigen::Vector2d::Zero();
  Eigen::Vector2d n1 = Eigen::Vector2d::Zero();  ///< valid when stereo
  bool stereo = false;
};

struct DynamicInitOptions {
  double window_s = 0.75;        ///< span of the frames used (newest minus oldest)
  int min_frames = 8;            ///< fewer frames in the span: wait
  int max_frames = 30;           ///< more: the oldest are dropped
  int min_points = 20;           ///< PnP inliers every frame must have
  /// Largest distance of the IMU from its first position in the window, of
  /// the PnP poses and again after the adjustment; less: degenerate (at rest,
  /// or rotating in place).
  double min_translation_m = 0.05;
  double gravity = 9.81;         ///< m/s^2, the calibrated magnitude
  double max_gravity_error = 1.0;   ///< m/s^2 between |g| of the linear alignment and gravity (VINS-Mono's bound)
  double focal_px = 460.0;       ///< turns the pixel values below into normalized units
  double sigma_px = 1.0;         ///< reprojection noise std
  double ransac_px = 2.0;        ///< PnP inlier threshold
  double min_depth_m = 0.2, max_depth_m = 40.0;  ///< stereo points kept
  double max_stereo_error_px = 2.0;  ///< stereo triangulation's reprojection error in cam1
  double max_reprojection_rms_px = 1.5;  ///< after the bundle adjustment, over its inliers
  double min_inlier_share = 0.8;  ///< observations within 3 sigma after the adjustment
  /// Mean whitened squared IMU residual per factor after the adjustment (15
  /// dof: 15 expected; the 99.9 % chi-square bound is 37.7).
  double max_imu_chi2 = 37.7;
  double gyro_bias_prior_std = 0.05;   ///< rad/s, about the rotation alignment's value
  double accel_bias_prior_std = 0.2;   ///< m/s^2, about 0
  double max_gyro_bias = 0.2, max_accel_bias = 1.0;  ///< larger estimates: rejected
  int max_points = 200;          ///< points in the adjustment (the longest tracks)
  int max_iterations = 20;
  /// The covariance handed on: the adjustment's marginal covariance of the
  /// newest state (its yaw and position removed: they define w), times
  /// inflation^2 (a short window is over-confident), plus these floors.
  double covariance_inflation = 2.0;
  double min_tilt_std = 0.005, min_velocity_std = 0.02, min_gyro_bias_std = 0.002, min_accel_bias_std = 0.05;
  ImuNoise noise;
};

struct DynamicInitResult {
  /// The newest window frame's state (t_ns the frame's time).
  common::NavState state;
  /// 15x15 in the order [dtheta (body, right perturbation), dp (w), dv (w),
  /// db_g, db_a]; the position and yaw rows are zero.
  Eigen::Matrix<double, 15, 15> covariance = Eigen::Matrix<double, 15, 15>::Zero();
  /// The IMU at the state's time (interpolated): where propagation resumes.
  common::ImuMeasurement imu_at_state;
  int frames = 0, points = 0;
  double window_s = 0.0;
  double gravity_error = 0.0;       ///< m/s^2, | |g| - gravity | of the linear alignment
  double reprojection_rms_px = 0.0;
  double imu_chi2 = 0.0;            ///< mean per IMU factor
};

/// Frame times, features and their cam0 poses T_r_c0 in the window's
/// reference frame r (cam0 of its first frame).
struct WindowPoses {
  std::vector<Eigen::Isometry3d> T_r_c0;
  std::map<uint64_t, Eigen::Vector3d> points_r;  ///< first stereo triangulation of each point, in r
  int min_inliers = 0;
};

struct WindowFrame {
  int64_t t_ns = 0;
  std::vector<StereoFeature> features;
};

/// Step 1. nullopt (and a reason) when a frame has fewer than min_points
/// PnP inliers or the first frame fewer stereo points.
std::optional<WindowPoses> stereo_window_poses(const std::vector<WindowFrame>& frames, const Eigen::Isometry3d& T_c1_c0,
                                               const DynamicInitOptions& options, std::string& reason);

struct KnownScaleAlignment {
  std::vector<Eigen::Vector3d> v_r_b;  ///< per frame, the IMU velocity in r
  Eigen::Vector3d g_r = Eigen::Vector3d::Zero();  ///< gravity in r (as solved, before any normalization)
};

/// Step 3: least squares over x = [v_r_b0, g_r] of, for each frame k >= 1
/// (T_k, dp_0k of from_first[k], the preintegration from frame 0 to frame k
/// at its linearization bias, the accelerometer bias taken as that bias),
///   R_0^T (p_k - p_0 - v_0 T_k - 1/2 g T_k^2) = dp_0k
/// with R = R_r_b, p = p_r_b known (metric); then
/// v_k = v_0 + g T_k + R_0 dv_0k. Long intervals from the first frame keep
/// the pose noise small against the gravity term. nullopt when
/// rank-deficient (fewer than three frames) or not finite.
std::optional<KnownScaleAlignment> align_known_scale(const std::vector<Eigen::Matrix3d>& R_r_b,
                                                     const std::vector<Eigen::Vector3d>& p_r_b,
                                                     const std::vector<ImuPreintegration*>& from_first,
                                                     std::string& reason);

class DynamicInitializer {
 public:
  /// Throws std::invalid_argument on bad options (window, counts, noise).
  DynamicInitializer(DynamicInitOptions options, const Eigen::Isometry3d& T_i_c0, const Eigen::Isometry3d& T_i_c1);

  /// Samples in time order.
  void add_imu(const common::ImuMeasurement& m);
  /// One frame's features, after the IMU up to its time. Tries the window
  /// ending at this frame once it spans window_s; the state at this frame
  /// when it passes. A frame before the first IMU sample, or more than 20 ms
  /// after the newest, is ignored; up to 20 ms after it, the newest sample
  /// is held to the frame (the host gives a frame before the samples after it).
  std::optional<DynamicInitResult> add_frame(int64_t t_ns, const std::vector<StereoFeature>& features);
  /// Why the latest attempt failed ("" before any).
  const std::string& last_rejection() const { return last_rejection_; }
  int attempts() const { return attempts_; }
  void clear();

 private:
  std::optional<DynamicInitResult> attempt(const std::vector<common::ImuMeasurement>& imu, std::string& reason) const;

  DynamicInitOptions options_;
  Eigen::Isometry3d T_i_c0_, T_i_c1_;
  std::deque<WindowFrame> frames_;
  std::vector<common::ImuMeasurement> imu_;
  std::string last_rejection_;
  int attempts_ = 0;
};

}  // namespace crvios::optimization
