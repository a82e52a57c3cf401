// A short synthetic stereo-inertial stream for the conformance suite,
// generated in memory: the rig at rest for 1 s, then a smooth yaw rotation
// about the gravity axis (up to 0.3 rad/s) together with a horizontal
// translation (0.5 m and 0.3 m sways, up to 2.5 m/s^2), so that a
// monocular estimator sees parallax and metric acceleration and can
// initialize, as a stereo one can at rest. IMU at 200 Hz with the
// calibration's white noise (seeded); gravity along +z of the IMU at rest.
// Images at 20 Hz, one per calibrated camera: the cameras (which look
// roughly along the IMU z axis, as EuRoC's) see a ceiling 2.5 m above the
// IMU with a deterministic blocky texture, rendered through each camera's
// calibrated model and extrinsic, so image motion, stereo disparity and
// IMU agree. It exercises estimators; it is not meant to score them.
#pragma once

#include <crvios/crvios.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace crvios::conformance {

/// The longest stream a check feeds an estimator (estimator.replay,
/// estimator.produces_state, params.online_streaming).
inline constexpr double kLongestImageStreamSeconds = 3.0;

class SyntheticStream {
 public:
  struct Item {
    bool is_frame;
    std::size_t index;  ///< into imu() or frame_times()
  };

  SyntheticStream(const crvios_calibration& calibration, double duration_s, uint64_t seed);

  const std::vector<crvios_imu_sample>& imu() const { return imu_; }
  const std::vector<int64_t>& frame_times() const { return frame_times_; }
  /// All samples and frames in delivery order (an IMU sample at the same
  /// time as a frame comes first).
  const std::vector<Item>& items() const { return items_; }
  int64_t t0_ns() const { return t0_ns_; }

  /// A frame with one image per calibrated camera; valid until the next
  /// call of frame() on this object.
  const crvios_frame& frame(size_t index);

  /// Renders the images of the first `duration_s` seconds of the stream of
  /// (calibration, seed) into a cache of this process, which frame() of
  /// every later stream of the same calibration and seed reads instead of
  /// rendering. The suite calls it in the parent before it forks the
  /// checks: they replay the same seconds, each in its own child, and
  /// rendering was most of their time under the sanitizers.
  static void prerender(const crvios_calibration& calibration, double duration_s, uint64_t seed);

 private:
  /// Renders camera `camera` at the IMU pose of frame `index`.
  void render(size_t index, uint32_t camera, std::vector<uint8_t>& out);

  crvios_calibration calibration_;
  uint64_t seed_;
  int64_t t0_ns_;
  std::vector<crvios_imu_sample> imu_;
  std::vector<int64_t> frame_times_;
  std::vector<double> frame_yaw_;
  std::vector<std::array<double, 2>> frame_xy_;  ///< IMU position in the horizontal plane, m
  /// Per camera: the normalized undistorted ray (x, y) of every pixel,
  /// computed on first use.
  std::vector<std::vector<float>> rays_;
  std::vector<Item> items_;
  std::vector<std::vector<uint8_t>> pixels_;
  std::vector<crvios_image> images_;
  crvios_frame frame_{};
};

}  // namespace crvios::conformance
