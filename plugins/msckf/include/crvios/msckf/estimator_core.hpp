// The msckf estimator without images: IMU input, initialization (static at
// rest, dynamic in motion: initialization.cpp), the filter, the gyro prediction for the front-end and the tracking status. The
// plugin feeds it the front-end's features; tests feed it synthetic ones.
#pragma once

#include <crvios/common/imu/static_init.hpp>
#include <crvios/msckf/filter.hpp>
#include <crvios/optimization/dynamic_init.hpp>

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

namespace crvios::msckf {

struct InitialUncertainty {
  double tilt_std = 0.02;          ///< rad, about the world's horizontal axes
  double yaw_std = 0.0;            ///< rad, about world z; 0: the initial yaw defines the world frame
  double position_std = 0.0;       ///< m; 0: the initial position defines the world origin
  double velocity_std = 0.05;      ///< m/s
  double gyro_bias_std = 0.005;    ///< rad/s
  double accel_bias_std = 0.1;     ///< m/s^2
  /// The 15x15 initial covariance in the filter's order, for an IMU at
  /// attitude R_w_i (tilt and yaw are world-frame notions; the filter's
  /// orientation error is in the body frame).
  Eigen::Matrix<double, 15, 15> covariance(const Eigen::Matrix3d& R_w_i) const;
};

struct EstimatorOptions {
  FilterConfig filter;
  common::StaticInitOptions init;
  InitialUncertainty initial;
  /// The in-motion start (its noise and focal_px are the filter's, set by
  /// EstimatorCore); tried on every frame the static initializer refuses.
  bool dynamic_init = true;
  optimization::DynamicInitOptions dynamic;
  int min_features_ok = 10;         ///< fewer in a frame: DEGRADED
  double max_seconds_without_update = 1.5;  ///< longer: DEGRADED
};

/// options.dynamic with the filter's IMU noise, gravity and focal length.
optimization::DynamicInitOptions dynamic_options(const EstimatorOptions& options);

/// Tracking status values are the ABI's CRVIOS_TRACKING_*.
class EstimatorCore {
 public:
  EstimatorCore(EstimatorOptions options, StereoRig rig);

  void add_imu(const common::ImuMeasurement& m);

  /// R_c0prev_c0cur for the front-end: the rotation of cam0 between two
  /// frame times from the gyro (bias from the filter once initialized).
  Eigen::Matrix3d predict_camera_rotation(int64_t t_prev_ns, int64_t t_cur_ns) const;

  /// Processes one frame's features. Before initialization this tries to
  /// initialize, static first, then dynamic (the frame then becomes the
  /// first clone).
  UpdateReport process_frame(int64_t t_ns, const std::vector<FeatureMeasurement>& features);

  /// Starts directly from a known state (tests, or an outside initializer).
  void initialize(const ImuState& state, const Eigen::Matrix<double, 15, 15>& P, const common::ImuMeasurement& last);

  /// Warm start (crvios.warm_start/1), before any IMU sample: the filter
  /// starts at `state` with covariance P once the IMU stream passes
  /// state.t_ns (propagating from there), and the static initializer never
  /// runs. Frames before state.t_ns, or before an IMU sample after it, are
  /// not used.
  void initialize_from(const ImuState& state, const Eigen::Matrix<double, 15, 15>& P);

  bool initialized() const { return filter_.initialized(); }
  uint32_t status() const { return status_; }
  int64_t last_frame_ns() const { return last_frame_ns_; }
  const Filter& filter() const { return filter_; }
  Filter& filter() { return filter_; }
  const EstimatorOptions& options() const { return options_; }
  /// How the filter started: "" before, "static" or "dynamic".
  const std::string& init_kind() const { return init_kind_; }
  /// Why the dynamic initializer refused its latest window.
  std::string dynamic_init_rejection() const { return dynamic_ ? dynamic_->last_rejection() : std::string(); }

 private:
  /// Tries both initializers at frame t_ns (initialization.cpp); true when
  /// the filter is initialized.
  bool try_initialize(int64_t t_ns, const std::vector<FeatureMeasurement>& features);
  void add_imu_before_start(const common::ImuMeasurement& m);

  EstimatorOptions options_;
  StereoRig rig_;
  Filter filter_;
  common::StaticInitializer initializer_;
  std::optional<optimization::DynamicInitializer> dynamic_;
  std::string init_kind_;
  std::vector<common::ImuMeasurement> recent_;  ///< a few seconds, for the gyro prediction
  uint32_t status_;
  int64_t last_frame_ns_ = -1;
  int64_t last_update_ns_ = -1;
  bool have_imu_ = false;
  common::ImuMeasurement last_imu_;
  struct WarmStart {
    ImuState state;
    Eigen::Matrix<double, 15, 15> P;
    std::optional<common::ImuMeasurement> held;  ///< the last sample at or before state.t_ns
  };
  std::optional<WarmStart> warm_;  ///< given, the filter not started from it yet
};

}  // namespace crvios::msckf
