// What the vins back-end and its initializer get from the front-end for one
// frame: the features seen in cam0, by track id.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>

namespace crvios::vins {

struct FeaturePoint {
  Eigen::Vector2d n;   ///< normalized undistorted (x, y) on the z = 1 plane of cam0
  Eigen::Vector2d uv;  ///< pixel in the original (distorted) cam0 image
  /// Image-plane velocities from the previous tracked frame (zero on a new
  /// track): the time-offset factor moves the observation along them.
  Eigen::Vector2d n_velocity = Eigen::Vector2d::Zero();   ///< normalized plane, 1/s
  Eigen::Vector2d uv_velocity = Eigen::Vector2d::Zero();  ///< pixels, px/s
  /// The camera-IMU time offset (s) the window's slot for this frame was
  /// stamped with (slot time = image stamp + td_s); set by the window.
  double td_s = 0.0;
  /// The observation moved to its slot's time at time offset td (s): the
  /// time-offset factor's correction, (td - td_s) x velocity; n and uv
  /// themselves when td is the slot's.
  Eigen::Vector2d n_at(double td) const { return n - (td - td_s) * n_velocity; }
  Eigen::Vector2d uv_at(double td) const { return uv - (td - td_s) * uv_velocity; }
};

/// Track id -> observation; ids are the front-end's (unique, never reused).
/// Ordered so that every loop over a frame's features is deterministic.
using FrameFeatures = std::map<uint64_t, FeaturePoint>;

}  // namespace crvios::vins
