// Visual-inertial initialization from an unknown state, after VINS-Mono
// (Qin, Li, Shen, T-RO 2018, Sec. V; Qin & Shen, IROS 2017):
//  1. vision-only structure from motion over the window: a reference frame l
//     with enough parallax and correspondences to the newest frame, their
//     relative pose from the essential matrix (five-point RANSAC),
//     triangulation, PnP for the other frames, then a bundle adjustment of
//     every camera pose and point (up to scale);
//  2. visual-inertial alignment: the gyro bias from the SfM relative
//     rotations against the preintegrated ones (then repropagation), then
//     one linear least-squares problem for every frame's velocity, gravity
//     in the reference camera frame and the metric scale; gravity refined
//     with its magnitude fixed (two tangent directions, a few iterations);
//  3. the result rotated into a gravity-aligned world frame (z up, the
//     yaw of the first frame's IMU zero, its position the origin).
//
// Frames: c cam0, i (= b) the IMU; T_i_c maps cam0 points into the IMU
// frame. Gravity in w is (0, 0, -g), as crvios/common/imu/propagation.hpp.
#pragma once

#include <crvios/common/imu/nav_state.hpp>
#include <crvios/optimization/imu_preintegration.hpp>
#include <crvios/vins/frame_features.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace crvios::vins {

struct InitFrame {
  int64_t t_ns = 0;
  FrameFeatures features;
  /// Preintegrated IMU from the previous frame of the window to this one
  /// (nullptr for the first frame). The initializer repropagates it at the
  /// gyro bias it estimates (ImuPreintegration::repropagate), so the caller
  /// sees the preintegrations at that bias afterwards.
  std::shared_ptr<optimization::ImuPreintegration> imu_from_previous;
};

struct InitOptions {
  /// Smallest average parallax (normalized image-plane units: pixels /
  /// focal) between the reference frame l and the newest frame; VINS-Mono's
  /// 30 px at its virtual focal length 460.
  double min_parallax = 30.0 / 460.0;
  /// Smallest number of features seen in both l and the newest frame.
  int min_correspondences = 20;
  /// Essential-matrix RANSAC threshold (normalized units) and least inliers.
  double essential_threshold = 0.3 / 460.0;
  int min_essential_inliers = 12;
  /// Gravity magnitude, m/s^2.
  double gravity = 9.81;
  /// Refused when the scale is not positive or the estimated gravity's
  /// magnitude before refinement is off by more than this fraction.
  double max_gravity_error = 0.3;
  /// Refused when the IMU excitation is too low: the standard deviation of
  /// the preintegrated accelerations (dv / dt over the window) below this,
  /// m/s^2 (VINS-Mono's 0.25).
  double min_accel_excitation = 0.25;
  /// Bundle-adjustment iterations.
  int ba_max_iterations = 50;
  /// Fewest triangulated points a frame must see for its PnP (VINS-Mono's
  /// hard limit of 10).
  int min_pnp_points = 10;
  /// Tracks whose rays (rotated into one frame) span less than this angle,
  /// radians, are not triangulated by the SfM: their depth would be mostly
  /// noise (0.5 deg: 0.5 px of noise at f = 460 is 0.06 deg, a 12 % depth
  /// error).
  double min_triangulation_angle = 0.5 * 3.14159265358979323846 / 180.0;
  /// Refused when the RMS of the 2D reprojection errors after the SfM
  /// bundle adjustment exceeds this (normalized units; 2 px at f = 460).
  double max_sfm_reprojection_rms = 2.0 / 460.0;
};

struct InitResult {
  /// One state per input frame (same order and t_ns), in the gravity-aligned
  /// world frame, metric: q_w_i, p_w_i, v_w_i; b_g estimated, b_a zero.
  std::vector<common::NavState> states;
  /// Triangulated landmarks (metric, in w), by track id: those with at least
  /// two observations in the window and a positive depth in every frame
  /// that sees them.
  std::map<uint64_t, Eigen::Vector3d> p_w_landmarks;
  double scale = 0.0;                      ///< metric scale applied to the SfM solution
  std::size_t reference_frame = 0;         ///< index of the SfM reference frame l
  Eigen::Vector3d gravity_c0 = Eigen::Vector3d::Zero();  ///< refined gravity in frame l's camera frame
  /// RMS of the 2D reprojection errors after the SfM bundle adjustment,
  /// normalized units.
  double sfm_reprojection_rms = 0.0;
};

/// Tries to initialize over `frames` (oldest first, at least 3). On failure
/// returns nullopt and writes a short reason ("not enough parallax", "sfm:
/// pnp failed on frame 4", "alignment: scale -0.3", ...) into `reason`.
/// Never throws on bad data (degenerate geometry, too few features); throws
/// std::invalid_argument only on a malformed call (fewer than 3 frames, a
/// missing preintegration, a non-finite extrinsic).
std::optional<InitResult> initialize(std::vector<InitFrame>& frames, const Eigen::Isometry3d& T_i_c,
                                     const InitOptions& options, std::string& reason);

}  // namespace crvios::vins
