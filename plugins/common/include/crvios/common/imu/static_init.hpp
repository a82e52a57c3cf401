// Initialization of an inertial estimator from the IMU at rest: the mean
// specific force gives the gravity direction (roll and pitch; yaw is
// unobservable and set to 0), the mean angular rate the gyro bias. The
// accelerometer bias cannot be separated from tilt at rest and starts at 0.
#pragma once

#include <crvios/common/imu/propagation.hpp>

#include <Eigen/Geometry>
#include <deque>
#include <optional>

namespace crvios::common {

struct StaticInitOptions {
  double window_s = 1.0;          ///< span of samples averaged
  double max_accel_std = 0.25;    ///< m/s^2, per axis, to call the IMU static
  double max_gyro_std = 0.05;     ///< rad/s, per axis
  double max_gravity_error = 0.5; ///< m/s^2 between |mean accel| and gravity
  double gravity = 9.81;
  /// After this many seconds of samples without a static window, initialize
  /// from the latest window anyway with a loose attitude; 0 (the default)
  /// never does. Not the in-motion path of the stereo estimators, which is
  /// the dynamic initializer (crvios/optimization/dynamic_init.hpp); only the
  /// mono glue example uses it.
  double force_after_s = 0.0;
};

struct StaticInitResult {
  int64_t t_ns = 0;                      ///< time of the latest sample used
  Eigen::Quaterniond q_w_i;              ///< gravity aligned, yaw 0
  Eigen::Vector3d bias_gyro;
  double accel_std = 0.0, gyro_std = 0.0;  ///< largest per-axis std of the window
  bool forced = false;                   ///< taken without a static window
  ImuMeasurement last;                   ///< the latest sample
};

class StaticInitializer {
 public:
  explicit StaticInitializer(StaticInitOptions options = {}) : options_(options) {}
  /// Samples in time order.
  void add(const ImuMeasurement& m);
  /// The initial attitude and gyro bias if the latest window is static.
  std::optional<StaticInitResult> try_initialize() const;
  void clear() { samples_.clear(); }

 private:
  StaticInitOptions options_;
  std::deque<ImuMeasurement> samples_;
  int64_t first_ns_ = -1;
};

}  // namespace crvios::common
