// The okvis estimator after OKVIS (Leutenegger, Lynen, Bosse, Siegwart,
// Furgale, "Keyframe-based visual-inertial odometry using nonlinear
// optimization", IJRR 2015): a stereo front-end of Harris corners and BRISK
// descriptors matched to the landmarks of the window, and a Ceres window of
// `keyframe_window` keyframes and the `imu_window` most recent frames over
// poses, speed-and-bias states and 3D landmarks, partially marginalized.
//
// Frames: w gravity-aligned world (z up, yaw of the first state 0), i the
// IMU (body), c0 and c1 the cameras; T_i_c maps camera points to the IMU.
#pragma once

#include <crvios/common/imu/nav_state.hpp>
#include <crvios/common/imu/start_sigmas.hpp>
#include <crvios/common/imu/propagation.hpp>
#include <crvios/common/frontend/stereo_tracker.hpp>
#include <crvios/common/imu/static_init.hpp>
#include <crvios/core/camera/camera_model.hpp>
#include <crvios/okvis/keypoints.hpp>
#include <crvios/optimization/dynamic_init.hpp>
#include <crvios/optimization/imu_preintegration.hpp>

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace crvios::okvis {

struct EstimatorOptions {
  DetectorOptions detector;
  StereoMatchOptions stereo;
  ProjectionMatchOptions projection;
  int keyframe_window = 5;   ///< backend.keyframe_window
  int imu_window = 3;        ///< backend.imu_window
  int max_iterations = 4;    ///< backend.max_iterations
  double max_solver_time_s = 0.1;
  /// Reprojection noise std at kReferenceSize; a keypoint of size s has
  /// sigma_px * s / kReferenceSize (OKVIS weights by keypoint scale).
  double sigma_px = 1.0;
  double cauchy_scale = 1.0;       ///< robust loss, in sigmas
  double outlier_sigmas = 4.0;     ///< an observation this far after the solve is dropped
  double ransac_px = 2.0;          ///< 3D-2D RANSAC inlier threshold
  /// New keyframe when the matched keypoints' hull covers less than this
  /// share of all keypoints' hull, or fewer than match_ratio of them match.
  double keyframe_area_ratio = 0.5;
  double keyframe_match_ratio = 0.3;
  optimization::ImuNoise imu_noise;
  double gravity = 9.81;
  common::StaticInitOptions init;
  /// The start in motion, tried on every frame the static initializer
  /// refuses: the shared dynamic initializer (its noise, gravity and focal
  /// length are imu_noise, gravity and cam0's) on the shared KLT stereo
  /// tracker, which runs only until the window starts (src/init/).
  bool dynamic_init = true;
  optimization::DynamicInitOptions dynamic;
  common::TrackerParams init_tracker;
  /// Failure: fewer matched landmarks than this in min_tracked_frames
  /// frames in a row, a non-finite state, implausible biases.
  int min_tracked = 8;
  int min_tracked_frames = 3;
  /// Online calibration of both cameras' extrinsics T_i_c (OKVIS's online
  /// extrinsics: one pose block per camera in the window's optimization),
  /// under a prior around the given calibration with these standard
  /// deviations per axis. false: the extrinsics are held constant.
  bool estimate_extrinsics = true;
  /// Estimated in every frame's solve; false: only in the solves of new
  /// keyframes, held in between (a solve with them free costs about 70 %
  /// more; measured less accurate on V2_01, see the README).
  bool extrinsics_every_frame = true;
  /// Detect and match in cam1 in every frame (OKVIS); false: only in the
  /// frames that become keyframes (and at starts), where new landmarks are
  /// triangulated from the stereo pairs (okvis.stereo_every_frame).
  bool stereo_every_frame = true;
  double extrinsic_sigma_rot_rad = 0.5 * 3.14159265358979323846 / 180.0;
  double extrinsic_sigma_trans_m = 0.005;
  /// Failure: an extrinsic estimate this far from the calibration.
  double extrinsic_max_rot_rad = 3.0 * 3.14159265358979323846 / 180.0;
  double extrinsic_max_trans_m = 0.05;
  /// The camera-IMU time offset t_d, held (t_imu = t_cam + t_d): a frame
  /// stamped t is a window frame at IMU time t + t_d; IMU missing up to
  /// there (t_d > 0) is bridged by holding the newest sample.
  int64_t time_offset_ns = 0;
};

struct FrameReport {
  int detected = 0;        ///< cam0 + cam1 keypoints
  int matched = 0;         ///< cam0 keypoints matched to landmarks (after RANSAC)
  int stereo_matched = 0;  ///< new stereo pairs triangulated
  int landmarks_used = 0;  ///< landmarks in the optimization
  int window_states = 0;   ///< frames in the window
  int iterations = 0;
  bool keyframe = false;
  bool initialized_now = false;
  bool reset = false;
  std::string reset_reason;
  int64_t detection_ns = 0, matching_ns = 0, ransac_ns = 0, solve_ns = 0, marginalization_ns = 0;
  /// track(): the frame's back-end work waits for solve_pending().
  bool pending = false;
};

class Estimator {
 public:
  /// Throws std::invalid_argument on bad options (window sizes < 1 or a
  /// keyframe window smaller than 1, zero budgets).
  Estimator(const EstimatorOptions& options, const core::CameraModel& cam0, const core::CameraModel& cam1,
            const Eigen::Isometry3d& T_i_c0, const Eigen::Isometry3d& T_i_c1);
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  void add_imu(const common::ImuMeasurement& m);
  /// Warm start (crvios.warm_start/1), before any data: the first frame at
  /// or after state.t_ns starts the window at `state` propagated by the IMU
  /// to it, under a prior that holds its position and yaw (the world frame
  /// stays the given one) with these standard deviations on tilt (rad),
  /// velocity (m/s) and the biases; the static initializer never runs.
  void initialize_from(const common::NavState& state, const common::StartSigmas& sigmas);
  /// One stereo frame (CV_8UC1 images, cam0 and cam1 stamped stamp_ns on
  /// the camera clock: taken at IMU time stamp_ns + time_offset_ns).
  FrameReport process_frame(int64_t stamp_ns, const cv::Mat& cam0, const cv::Mat& cam1);
  /// The same frame's front-end only (crvios.pose_first/1): detection,
  /// matching and RANSAC, the frame in the window; its pose (newest_state)
  /// is the RANSAC pose refined on the inliers, with the IMU-predicted
  /// velocity, or the IMU prediction without one. When the report says
  /// pending, solve_pending() does the rest: track then solve_pending is
  /// process_frame.
  FrameReport track(int64_t stamp_ns, const cv::Mat& cam0, const cv::Mat& cam1);
  /// The back-end work of the frame track() left waiting: the window solve,
  /// outlier removal, marginalization. Returns the whole frame's report.
  FrameReport solve_pending();
  bool has_pending() const;
  /// Whether track() computes the front-end's pose (a host may give it
  /// before the solve); without it, newest_state() of a waiting frame is
  /// the IMU prediction.
  void set_split(bool on);

  /// Most keypoints per image from the next frame on (the deadline policy's lever).
  void set_max_features(int n);
  /// Most solver iterations per frame from the next solve on (Lambda, the
  /// deadline policy's second lever).
  void set_max_iterations(int n);

  bool initialized() const;
  /// The newest frame's state (meaningful once initialized()); while its
  /// back-end work waits, track()'s pose.
  common::NavState newest_state() const;
  /// The newest frame's state carried by the IMU to IMU time t_ns (back by
  /// t_d to its own stamp; optimization::propagate_to).
  common::NavState state_at(int64_t t_ns) const;
  /// The current estimate of camera `cam`'s extrinsic T_i_c (the
  /// calibration while estimate_extrinsics is false).
  Eigen::Isometry3d T_i_c(int cam) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace crvios::okvis
