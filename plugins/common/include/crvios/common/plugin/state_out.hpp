// An estimator's state and per-frame statistics in the ABI's structs and
// conventions (types.h): Hamilton x y z w, pose covariance [dtheta, dp] with
// a right orientation perturbation and dp in w, -1 for absent statistics.
#pragma once

#include <crvios/common/frontend/stereo_tracker.hpp>
#include <crvios/common/imu/nav_state.hpp>
#include <crvios/types.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>

namespace crvios::common::plugin {

struct StateEstimate {
  NavState state;  ///< state.t_ns: the time the state is reported at (the last processed frame's)
  /// In the ABI's order and perturbation convention (see above); absent
  /// when the estimator has none in that convention.
  std::optional<Eigen::Matrix<double, 6, 6>> pose_covariance;
  /// 15x15 [dtheta, dp, dv, dbg, dba] in the same convention
  /// (crvios_state.covariance_nav); absent when the estimator has none.
  std::optional<Eigen::Matrix<double, 15, 15>> nav_covariance;
};

/// Fills pose, velocity, biases (and the covariances present) and the flags;
/// leaves status alone.
void fill_state(const StateEstimate& estimate, crvios_state& out);

/// Statistics of frame t_ns with every count and time -1 (not reported).
crvios_frame_stats blank_frame_stats(int64_t t_ns);

/// The front-end's counts; stereo matches -1 in mono.
void add_tracker_stats(const TrackerStats& tracker, bool stereo, crvios_frame_stats& out);

}  // namespace crvios::common::plugin
