// okvis's start in motion: its own front-end matches descriptors against
// the landmarks of a running window, which does not exist yet, so until the
// window starts the shared KLT stereo tracker follows features over the
// frames for the shared dynamic initializer (crvios/optimization/
// dynamic_init.hpp). Both are dropped once the estimator runs.
#pragma once

#include <crvios/common/frontend/stereo_tracker.hpp>
#include <crvios/core/camera/camera_model.hpp>
#include <crvios/optimization/dynamic_init.hpp>

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace crvios::okvis::init {

class InMotionStart {
 public:
  /// Throws std::invalid_argument on bad options.
  InMotionStart(const optimization::DynamicInitOptions& options, const common::TrackerParams& tracker,
                const core::CameraModel& cam0, const core::CameraModel& cam1, const Eigen::Isometry3d& T_i_c0,
                const Eigen::Isometry3d& T_i_c1);

  void add_imu(const common::ImuMeasurement& m);
  /// Tracks the frame and tries the window ending at it.
  std::optional<optimization::DynamicInitResult> add_frame(int64_t t_ns, const cv::Mat& cam0, const cv::Mat& cam1);
  const std::string& last_rejection() const { return initializer_.last_rejection(); }

 private:
  Eigen::Matrix3d R_c0_i_;
  common::StereoTracker tracker_;
  optimization::DynamicInitializer initializer_;
  std::vector<common::ImuMeasurement> imu_;  ///< the last two seconds, for the tracker's rotation prediction
  int64_t prev_frame_ns_ = -1;
};

}  // namespace crvios::okvis::init
