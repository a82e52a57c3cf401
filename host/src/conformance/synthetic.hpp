// A short synthetic stereo-inertial stream for the conformance suite,
// generated in memory: the rig at rest for 1 s, then a smooth yaw rotation
// about the gravity axis (up to 0.3 rad/s, no translation). IMU at 200 Hz with
// the calibration's white noise (seeded); gravity along +z of the IMU at
// rest. Images at 20 Hz: a deterministic blocky texture rotated about the
// principal point by the yaw angle, which is what a camera looking along the
// rotation axis at a far plane sees (the EuRoC cameras look roughly along the
// IMU z axis; distortion ignored). It exercises estimators; it is not meant
// to score them.
#pragma once

#include <crvios/crvios.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace crvios::conformance {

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

 private:
  void render(double yaw, uint32_t camera, std::vector<uint8_t>& out) const;

  crvios_calibration calibration_;
  uint64_t seed_;
  int64_t t0_ns_;
  std::vector<crvios_imu_sample> imu_;
  std::vector<int64_t> frame_times_;
  std::vector<double> frame_yaw_;
  std::vector<Item> items_;
  std::vector<std::vector<uint8_t>> pixels_;
  std::vector<crvios_image> images_;
  crvios_frame frame_{};
};

}  // namespace crvios::conformance
