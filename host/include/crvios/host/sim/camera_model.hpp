// The projection of a calibrated camera (pinhole + radial-tangential or
// equidistant distortion, Kalibr/EuRoC conventions; pixel centres at integer
// coordinates, as OpenCV). The simulator renders through the inverse of this
// map and tests check rendered images against the forward map.
#pragma once

#include "crvios/host/calibration.hpp"

#include <Eigen/Core>

namespace crvios::sim {

class CameraModel {
 public:
  explicit CameraModel(const CameraCalibration& calibration);

  /// Normalized image point (x/z, y/z) -> distorted normalized point.
  Eigen::Vector2d distort(const Eigen::Vector2d& x) const;
  /// Inverse of distort by Newton iterations (converges to ~1e-12 over the
  /// whole EuRoC image).
  Eigen::Vector2d undistort(const Eigen::Vector2d& x_d) const;

  /// Pixel of a point in the camera frame; false when z <= 0.
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv) const;
  /// Unit bearing (camera frame) of a pixel.
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv) const;

  const CameraCalibration& calibration() const { return calibration_; }

 private:
  CameraCalibration calibration_;
  double k_[5] = {0, 0, 0, 0, 0};
};

}  // namespace crvios::sim
