// Rendering the scene through a calibrated camera. Every pixel's undistorted
// bearing is computed once per camera (inverse of the calibrated distortion),
// so a frame costs one rotation and one ray cast per pixel.
#pragma once

#include "crvios/host/calibration.hpp"
#include "crvios/host/sim/camera_effects.hpp"
#include "crvios/host/sim/scene.hpp"
#include <crvios/core/spline/trajectory.hpp>

#include <crvios/core/camera/camera_model.hpp>

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <vector>

namespace crvios::sim {

/// The camera model the estimator plugins use (crvios::core), for one
/// calibrated camera: images are rendered through the very projection the
/// estimators invert, not through a second implementation of it. Throws
/// InputError naming the camera for a calibration the model refuses (e.g. a
/// wrong number of distortion coefficients).
core::CameraModel camera_model(const CameraCalibration& camera);

/// Per-pixel unit bearings in the camera frame, and each pixel's angular
/// size (rad; for the mipmap footprint).
struct CameraRays {
  explicit CameraRays(const CameraCalibration& camera);
  int width = 0, height = 0;
  std::vector<Eigen::Vector3f> ray;
  std::vector<float> angle;
  double max_off_axis = 0;  ///< largest angle of any pixel's ray from the optical axis (rad)
};

/// Adds weight * albedo (times the irradiance, with lighting) of rows
/// [row_begin, row_end) seen from T_w_c into accum (CV_32F, height x width).
/// Pixels whose ray leaves the room (camera outside it) get nothing. With
/// depth (CV_32F), writes each pixel's distance along its ray (0: no hit).
void render_albedo(const Scene& scene, const CameraRays& rays, const Eigen::Isometry3d& T_w_c, float weight,
                   cv::Mat& accum, int row_begin, int row_end, const Lighting* lighting = nullptr,
                   cv::Mat* depth = nullptr, float lod_bias = 0.0f);

/// Image effects. The defaults are the clean renderer (`crvios sim --clean`);
/// realistic() is what `crvios sim` renders by default.
struct ImageEffects {
  bool motion_blur = false;       ///< blur over the exposure (sub-frame renders, or velocity_blur)
  bool exposure_changes = false;  ///< slowly varying brightness, per camera
  bool sensor_noise = false;      ///< read + shot noise
  double exposure_time_s = 0.015;
  double base_gain = 0.85;          ///< grey level of albedo 1 is 255 * gain
  double read_noise_dn = 1.5;       ///< sigma, grey levels
  double shot_noise_dn_per_dn = 0.06;  ///< variance added per grey level
  int max_blur_samples = 12;

  bool velocity_blur = false;   ///< motion blur from one render and the per-pixel image motion (cheap)
  bool exposure_steps = false;  ///< auto-exposure: brightness and exposure time change in steps
  double exposure_step_ratio = 1.15, exposure_step_rate_hz = 0.5;
  int exposure_max_steps = 3;
  /// Auto-exposure from the frame itself: the exposure (time and gain)
  /// level that brings the mean grey level nearest ae_target_mean, in whole
  /// steps of exposure_step_ratio (within +-ae_max_steps of base_gain).
  bool auto_exposure = false;
  double ae_target_mean = 145;  ///< the real V1_01 frames' mean (both clips: 146, 148)
  int ae_max_steps = 12;
  bool lighting = false;  ///< ceiling lights (Lambert, inverse square) + ambient
  float ambient = 0.45f;
  double vignetting = 0;       ///< gain loss at the image corners (0 = none)
  /// Sensitivity of cam1 relative to cam0 (two sensors, two AE loops: the
  /// real V1_01_micro cam1 is 10 % darker, 130 vs 145 grey levels).
  double cam1_sensitivity = 1.0;
  double optics_blur_px = 0;   ///< Gaussian sigma of the lens' point spread (0 = none)
  /// Shift of the texture's mipmap level, octaves (< 0: sharper, closer to
  /// a pixel's own box filter than trilinear mipmapping; 0 = the clean
  /// renderer's anti-aliasing).
  double texture_lod_bias = 0;

  /// The realistic camera, calibrated against real EuRoC V1_01 frames with
  /// `crvios sim-compare` (host/src/sim/README.md).
  static ImageEffects realistic();
};

/// Renders 8-bit frames of a rig moving along a trajectory.
class FrameRenderer {
 public:
  FrameRenderer(const Scene& scene, const Calibration& calibration, const core::Trajectory& trajectory,
                const ImageEffects& effects, uint64_t seed);

  /// Image of camera cam at trajectory time t; frame_index names the noise
  /// stream, so that the same (seed, frame, camera) gives the same noise.
  cv::Mat render(size_t cam, double t, uint64_t frame_index) const;

  /// Gain (grey level per unit albedo / 255) of camera cam at time t.
  double gain(size_t cam, double t) const;
  /// T_w_c of camera cam at trajectory time t.
  Eigen::Isometry3d camera_pose(size_t cam, double t) const;
  /// Sub-frame renders the blur uses at time t (1 without blur, and with
  /// velocity blur, which renders once).
  int blur_samples(size_t cam, double t) const;
  /// Exposure time of camera cam at t (random exposure steps scale it;
  /// auto-exposure scales it further per frame).
  double exposure_time(size_t cam, double t) const;
  /// The auto-exposure factor (a whole power of exposure_step_ratio) for a
  /// raw render of mean albedo x irradiance x vignetting `raw_mean`.
  double auto_exposure_factor(double raw_mean, size_t cam, double t) const;

  const CameraRays& rays(size_t cam) const { return rays_[cam]; }

 private:
  const Scene& scene_;
  const Calibration& calibration_;
  const core::Trajectory& trajectory_;
  ImageEffects effects_;
  uint64_t seed_;
  std::vector<CameraRays> rays_;
  double phase_[4] = {0, 0, 0, 0};
  Lighting lighting_;
  std::vector<ExposureSteps> exposure_;
  std::vector<std::vector<float>> vignette_;
};

}  // namespace crvios::sim
