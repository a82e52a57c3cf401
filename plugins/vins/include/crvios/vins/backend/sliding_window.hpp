// The vins back-end: a sliding window of frames with poses, velocities and
// biases, optimized jointly with the inverse depths of the features they
// see, after VINS-Mono (Qin, Li, Shen, T-RO 2018, Sec. VI-VII).
//
// Window. Slots 0..W hold the W keyframes and the newest frame (W =
// backend.window_size). Each slot has a pose block [p_w_i, q_w_i] and a
// speed-and-bias block [v_w_i, b_g, b_a] (plugins/optimization), and the
// preintegrated IMU from the previous slot.
//
// Keyframes and two-way marginalization. When a frame arrives, the
// average parallax of the features seen in both slot n-2 and slot n-1
// (compensated for nothing: VINS-Mono measures it on the raw normalized
// plane) decides whether slot n-1 is a keyframe: parallax >= keyframe
// parallax, or few tracked features, or features tracked for the first
// time. Once the window is full:
//  - slot n-1 a keyframe: the OLDEST slot is marginalized, with its IMU
//    factor, the reprojection factors of the features anchored in it and
//    the previous prior, into a new prior (Schur complement); those
//    features move their anchor to the next slot that sees them.
//  - slot n-1 not a keyframe: its visual observations are dropped and its
//    IMU interval is merged into the newest slot's; its states are
//    marginalized out of the prior only (VINS-Mono's MARGIN_SECOND_NEW).
//
// Optimization, every frame once initialized: IMU factors between
// consecutive slots, reprojection factors (pixel residuals, Cauchy loss)
// of every feature observed at least twice with a valid depth, and the
// prior; at most max_iterations Dogleg iterations and a solver time cap.
// The camera-IMU extrinsic starts at the calibration and is refined online
// (a free block once a prior exists; estimate_extrinsic).
//
// Time offset t_d (t_imu = t_cam + t_d, VINS-Mono's td): a frame stamped t
// gets a slot at IMU time t + t_d (t_d as it is then), and the IMU intervals
// run between slot times. Held (estimate_time_offset false): t_d is the
// calibration's. Online: t_d is one more block; each observation keeps the
// t_d its slot was stamped with and its image-plane velocity, and the
// reprojection factor moves it by (t_d - that t_d) x velocity
// (InverseDepthTdFactor), so slots never move in time. t_d has a prior
// around the calibration's value (time_offset_std_s) until the first
// marginalization moves it into the window's prior, where t_d stays a kept
// block. A reset starts again from the calibration's value.
//
// Initialization: until it succeeds, frames fill the window with the
// same keyframe rule (nothing is marginalized into a prior) and the
// initializer (initialization/initializer.hpp) runs on the full window.
//
// Failure detection: a non-finite state, |b_a| or |b_g| beyond the limits,
// or a position or rotation jump between the two newest slots beyond the
// limits resets the window to initialization (counted in resets()).
//
// Threading: one thread at a time; no internal threads (Ceres runs with one).
#pragma once

#include <crvios/common/imu/nav_state.hpp>
#include <crvios/common/imu/propagation.hpp>
#include <crvios/core/camera/camera_model.hpp>
#include <crvios/optimization/imu_preintegration.hpp>
#include <crvios/vins/frame_features.hpp>
#include <crvios/vins/initialization/initializer.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace crvios::vins {

struct WindowOptions {
  int window_size = 10;              ///< W keyframes (backend.window_size), >= 4
  int max_iterations = 8;            ///< Lambda (backend.max_iterations), online
  double max_solver_time_s = 0.1;    ///< thread-CPU-time cap of one solve, seconds (VINS-Mono: 0.04 wall)
  /// Average parallax (normalized units) that makes the second newest frame
  /// a keyframe; VINS-Mono's 10 px at its virtual focal length 460.
  double keyframe_parallax = 10.0 / 460.0;
  /// Fewer features tracked into the newest frame than this: a keyframe.
  int min_tracked_for_keyframe = 20;
  double sigma_px = 1.5;             ///< reprojection noise std, pixels (VINS-Mono: 1.5 px at focal 460)
  double cauchy_scale = 1.0;         ///< Cauchy loss scale on the whitened reprojection residual
  optimization::ImuNoise imu_noise;  ///< continuous-time densities used by the IMU factors
  double gravity = 9.81;
  double min_depth = 0.1;            ///< metres; triangulated or optimized closer: dropped
  double max_depth = 100.0;          ///< metres; farther: not used (no parallax)
  /// A feature is removed when its reprojection error in some frame exceeds
  /// this after a solve (pixels).
  double outlier_px = 3.0 * 1.5 * 2.0;
  /// Repropagate a preintegration when the bias estimate moved this far
  /// from its linearization point (rad/s, m/s^2).
  double repropagate_gyro = 0.01, repropagate_accel = 0.1;
  // Failure limits (VINS-Mono's failureDetection).
  double max_accel_bias = 2.5;       ///< m/s^2
  double max_gyro_bias = 1.0;        ///< rad/s
  double max_translation_jump = 5.0; ///< metres between the two newest slots
  double max_rotation_jump_deg = 50.0;
  int min_init_interval_frames = 2;  ///< frames between two initialization attempts
  /// Refine the camera-IMU extrinsic online, as VINS-Mono's
  /// ESTIMATE_EXTRINSIC: a calibration as users have it is off by about
  /// 0.1-0.2 deg and a few mm, which a monocular window turns into drift.
  bool estimate_extrinsic = true;
  /// t_d of the calibration (seconds; t_imu = t_cam + t_d).
  double time_offset_s = 0.0;
  /// Estimate t_d online (VINS-Mono's ESTIMATE_TD) with a prior of
  /// time_offset_std_s around time_offset_s.
  bool estimate_time_offset = false;
  double time_offset_std_s = 0.02;
  InitOptions init;
};

/// What one frame did, for the frame statistics.
struct WindowReport {
  bool initialized = false;          ///< after this frame
  bool init_attempted = false;
  bool init_succeeded = false;
  std::string init_failure;          ///< the initializer's reason when it failed
  bool keyframe = false;             ///< the second newest slot was a keyframe
  bool reset = false;                ///< failure detected, window reset
  std::string reset_reason;
  int features_used = 0;             ///< features with reprojection factors in the solve
  int window_states = 0;             ///< slots in use
  int iterations = -1;               ///< solver iterations, -1 when no solve ran
  int64_t preintegration_ns = 0, triangulation_ns = 0, solve_ns = 0, marginalization_ns = 0, init_ns = 0;
  int64_t pose_ns = 0;               ///< track_frame's motion-only pose
  bool pending = false;              ///< track_frame: the solve waits for solve_pending
};

class SlidingWindow {
 public:
  /// camera: cam0; T_i_c: cam0 in the IMU frame. Throws std::invalid_argument
  /// on a window_size below 4, max_iterations below 1, or non-positive noise.
  SlidingWindow(const WindowOptions& options, std::shared_ptr<const core::CameraModel> camera,
                const Eigen::Isometry3d& T_i_c);
  ~SlidingWindow();
  SlidingWindow(const SlidingWindow&) = delete;
  SlidingWindow& operator=(const SlidingWindow&) = delete;

  /// IMU samples, strictly increasing in time (older ones are ignored).
  void add_imu(const common::ImuMeasurement& sample);
  /// One frame stamped t_ns (camera clock; after the IMU up to t_ns was
  /// added). Its slot is at t_ns + t_d; IMU missing up to there (t_d > 0) is
  /// bridged by holding the last sample.
  WindowReport process_frame(int64_t t_ns, const FrameFeatures& features);
  /// process_frame's first part (crvios.pose_first/1): the frame's slot,
  /// its IMU prediction and its tracks; once initialized, its pose from the
  /// tracks that have a depth (the shared motion-only step under the IMU
  /// prior, optimization/motion_only.hpp), and the solve waits for
  /// solve_pending (report.pending). Before initialization it is
  /// process_frame. track_frame then solve_pending is process_frame.
  WindowReport track_frame(int64_t t_ns, const FrameFeatures& features);
  /// The waiting solve, failure check and slide; the whole frame's report.
  WindowReport solve_pending();
  bool has_pending() const;

  /// Warm start (crvios.warm_start/1), before any frame: the visual-inertial
  /// structure from motion never runs. The first frame at or after
  /// state.t_ns gets `state` propagated by the IMU, each later frame its
  /// predecessor's state propagated, and once the window is full the
  /// features are triangulated from those poses and the window solved, its
  /// position and yaw held at the oldest slot's (the given world frame).
  /// No prior on velocity and biases: with one (sigmas of a static start)
  /// the posyaw ATE of V1_02-s1 with three restarts was 0.075 m against
  /// 0.059 m without (experiments/warm-restart).
  void initialize_from(const common::NavState& state);
  /// A warm start is under way (given, the window not solved from it yet)
  /// and a frame is in the window: newest_state() and predict_state() are
  /// then the IMU-propagated states, in the given world frame.
  bool warm_predicting() const;

  bool initialized() const;
  /// The newest slot's state; meaningful only when initialized().
  common::NavState newest_state() const;  ///< while a solve waits, track_frame's pose
  /// The newest slot's state propagated with the buffered IMU to IMU time
  /// t_ns (biases held): forward for a frame the window does not solve
  /// (backend.solve_interval), backward when t_ns is before the newest slot
  /// (a frame's own stamp when t_d > 0). The newest state itself when t_ns is
  /// the newest slot's time or no IMU is buffered; meaningful only when
  /// initialized().
  common::NavState predict_state(int64_t t_ns) const;
  /// Predicted rotation R_c(t0)_c(t1) of cam0 from the gyro and the current
  /// bias estimate, for the front-end's KLT seeds.
  Eigen::Matrix3d predict_camera_rotation(int64_t t0_ns, int64_t t1_ns) const;

  /// Replaces the image-plane velocities (normalized 1/s, pixels/s, by track
  /// id) of the newest slot's observations: the plugin's central
  /// differences once the frame after it is tracked.
  void set_newest_velocities(const std::map<uint64_t, std::pair<Eigen::Vector2d, Eigen::Vector2d>>& velocities);
  /// t_d now (seconds): the calibration's when held.
  double time_offset_s() const;
  /// cam0 in the IMU frame now: the calibration's when held.
  Eigen::Isometry3d T_i_c() const;

  void set_max_iterations(int n);
  int resets() const;
  const WindowOptions& options() const;

 private:
  WindowReport track_frame_impl(int64_t stamp_ns, const FrameFeatures& stamped, bool split);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace crvios::vins
