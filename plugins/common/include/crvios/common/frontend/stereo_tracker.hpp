// Stereo (or mono) feature front-end after S-MSCKF's image processor (Sun et
// al., "Robust Stereo Visual Inertial Odometry for Fast Autonomous Flight",
// RA-L 2018):
//  - FAST corners detected per cell of a grid over the left image where
//    features are missing, away from existing features, strongest first;
//  - pyramidal KLT tracking previous left -> current left, seeded with the
//    gyro-predicted position (rotation-only homography on undistorted points);
//  - KLT matching current left -> current right, seeded with the extrinsic
//    rotation, checked against the stereo epipolar constraint;
//  - two-point RANSAC (translation-only model after de-rotating with the
//    gyro rotation) on the left and the right temporal matches;
//  - grid pruning keeping the longest-lived features in each cell.
//
// Stereo policy (as S-MSCKF): with require_stereo (the default) a feature
// lives only while it is matched left-right in every frame; a feature whose
// stereo match fails is dropped. With require_stereo = false it survives as
// a mono feature (stereo = false) and is not matched again.
//
// Mono mode (no cam1): the stereo steps are skipped; every feature has
// stereo = false and uv1/n1 are NaN.
//
// Threading: one StereoTracker is used by one thread at a time. OpenCV's own
// worker threads would hide the real per-core cost (the plugin runs on one
// pinned core), so the constructor calls cv::setNumThreads(opencv_threads)
// when opencv_threads > 0; that setting is process-wide in OpenCV.
#pragma once

#include <crvios/core/camera/camera_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace crvios::common {

struct TrackerParams {
  int max_features = 200;    ///< Phi: most features alive after a frame (online, >= 1)
  int grid_rows = 4;         ///< detection grid over the (scaled) left image
  int grid_cols = 5;
  int min_per_cell = 3;      ///< a cell with fewer features after FAST at fast_threshold is
                             ///< re-detected at half the threshold (low texture, dim frames)
  int fast_threshold = 10;   ///< FAST intensity threshold (S-MSCKF default); the lowest one with
                             ///< adaptive_fast_threshold
  /// Per-cell FAST thresholds that rise where a cell yields far more corners
  /// than it needs and fall back to fast_threshold where it yields too few
  /// (see DetectionParams::cell_thresholds): detection cost stops growing
  /// with the texture's corner density; the strongest corners are kept.
  bool adaptive_fast_threshold = true;
  int klt_window = 15;       ///< KLT window side, pixels of the processed image (odd)
  int pyramid_levels = 3;    ///< KLT max pyramid level (levels 0..pyramid_levels)
  int klt_max_iterations = 30;
  double klt_epsilon = 0.01; ///< KLT stop when the update is below this (pixels)
  /// Largest distance of a right point to the epipolar line of its left
  /// point, pixels of the processed image (converted to normalized units
  /// with the mean focal length of both cameras).
  double stereo_epipolar_threshold_px = 3.0;
  /// Smallest zero-mean normalized cross-correlation between the left and
  /// right KLT windows for the stereo match of a NEW feature (after the
  /// right image's brightness matching); <= -1 disables the check. Rejects
  /// corners the right camera does not see, which KLT otherwise "matches"
  /// onto other structure along the epipolar line.
  double stereo_min_zncc = 0.8;
  /// Largest Sampson distance to the two-point RANSAC model, pixels of the
  /// processed image.
  double ransac_threshold_px = 3.0;
  double ransac_confidence = 0.999;
  int ransac_max_iterations = 200;
  double image_scale = 1.0;       ///< r: images resized by this before processing, (0, 1]
  int min_feature_distance = 12;  ///< pixels of the processed image, between feature centres
  bool require_stereo = true;     ///< see the stereo policy above (ignored in mono mode)
  /// Scale the right image by a smooth gain map so that its local mean
  /// brightness matches the left image before left-right KLT (the EuRoC
  /// cameras differ by 10-15 grey levels; without it about half of the
  /// stereo matches on V1_01 are lost). Costs ~0.5 ms per frame.
  bool stereo_brightness_matching = true;
  /// Scale each left image so that its mean stays that of the first frame
  /// (after construction or reset()), so that exposure changes between
  /// frames do not break KLT's brightness constancy. Gain clamped to
  /// [0.4, 2.5].
  bool normalize_brightness = true;
  int opencv_threads = 1;         ///< cv::setNumThreads in the constructor; <= 0 leaves it alone
};

struct FeatureObservation {
  uint64_t id;          ///< unique over the tracker's life, never reused
  Eigen::Vector2d uv0;  ///< left pixel, ORIGINAL image pixels (distorted), independent of image_scale
  Eigen::Vector2d uv1;  ///< right pixel, original pixels; NaN when !stereo
  Eigen::Vector2d n0;   ///< left normalized undistorted (x, y) on z = 1 of cam0
  Eigen::Vector2d n1;   ///< right normalized undistorted (x, y) on z = 1 of cam1; NaN when !stereo
  bool stereo;          ///< matched left-right in this frame
  int track_length;     ///< frames this feature has been seen in, this one included (1 = new)
};

struct TrackerStats {
  int detected = 0;         ///< new features added this frame
  int tracked = 0;          ///< features carried over from the previous frame (after RANSAC, pruning)
  int stereo_matched = 0;   ///< features in the output with stereo = true
  int ransac_rejected = 0;  ///< temporal matches rejected by the two-point RANSAC
  int features = 0;         ///< size of the output (tracked + detected)
  int64_t cpu_ns = 0;       ///< thread CPU time of process()
  // Its disjoint parts (thread CPU time), the front-end stages an estimator
  // reports (tracker_stages.hpp); their sum falls short of cpu_ns only by
  // the bookkeeping between them.
  int64_t pyramid_ns = 0;    ///< resize, brightness normalization and matching, pyramids
  int64_t tracking_ns = 0;   ///< temporal KLT of the tracked features (gyro-predicted seeds)
  int64_t stereo_ns = 0;     ///< left-right matching, tracked and new features (with the new ones' seeds)
  int64_t ransac_ns = 0;     ///< two-point RANSAC on the temporal matches, the surviving tracks
  int64_t detection_ns = 0;  ///< grid pruning, FAST detection of new features, the output list
};

class StereoTracker {
 public:
  /// cam0/cam1 at the ORIGINAL image resolution; the tracker scales them by
  /// params.image_scale itself. T_c1_c0 maps cam0 points to cam1
  /// (p_c1 = T_c1_c0 * p_c0). Throws std::invalid_argument for bad params.
  StereoTracker(core::CameraModel cam0, std::optional<core::CameraModel> cam1, Eigen::Isometry3d T_c1_c0,
                TrackerParams params);
  ~StereoTracker();
  StereoTracker(StereoTracker&&) noexcept;
  StereoTracker& operator=(StereoTracker&&) noexcept;
  StereoTracker(const StereoTracker&) = delete;
  StereoTracker& operator=(const StereoTracker&) = delete;

  /// Phi, online: takes effect at the next process(); clamped to >= 1.
  void set_max_features(int n);
  int max_features() const;
  const TrackerParams& params() const;
  bool is_stereo() const;

  /// Processes one frame. img0/img1: CV_8UC1 at the original resolution of
  /// cam0/cam1 (img1 empty in mono mode, required in stereo mode).
  /// R_c0prev_c0cur: orientation of the current left camera expressed in the
  /// previous left camera frame (v_c0prev = R * v_c0cur), from gyro
  /// integration; identity if unknown. Ignored on the first frame.
  /// Returns the features alive after this frame (valid until the next call).
  /// Throws std::invalid_argument for a wrong image type/size or a
  /// non-finite rotation.
  const std::vector<FeatureObservation>& process(int64_t t_ns, const cv::Mat& img0, const cv::Mat& img1,
                                                 const Eigen::Matrix3d& R_c0prev_c0cur);

  const std::vector<FeatureObservation>& features() const;
  const TrackerStats& stats() const;

  /// Forgets every feature (ids continue to increase); the next frame
  /// detects afresh.
  void reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace crvios::common
