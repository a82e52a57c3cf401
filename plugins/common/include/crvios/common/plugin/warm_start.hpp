// crvios.warm_start/1 (warm_start.h) on the estimator side: the C struct
// checked and converted into the shared navigation state and covariance, so
// that every estimator refuses the same bad input with the same words.
#pragma once

#include <crvios/common/imu/nav_state.hpp>
#include <crvios/common/imu/start_sigmas.hpp>
#include <crvios/warm_start.h>

#include <Eigen/Core>
#include <optional>
#include <string>

namespace crvios::common::plugin {

struct WarmStart {
  NavState state;  ///< at state.t_ns, in the host's world frame
  /// 15x15, order [dtheta, dp, dv, dbg, dba] (warm_start.h); absent when
  /// the host had none.
  std::optional<Eigen::Matrix<double, 15, 15>> covariance;
};

/// The state, or nullopt with `error` saying what is wrong: a struct_size
/// below the covariance's end, a non-finite value, a quaternion not unit
/// within 1e-6, a covariance that is not symmetric or has a negative
/// diagonal (only with CRVIOS_WARM_START_COVARIANCE_VALID).
std::optional<WarmStart> warm_start_from_abi(const crvios_warm_state& in, std::string& error);

/// The sigmas of a prior on the warm state for an estimator whose prior
/// takes one per block: each block's largest standard deviation in the
/// host's covariance, clamped to what a window can still correct, or a
/// static start's (StartSigmas{}) without a covariance.
StartSigmas start_sigmas(const WarmStart& start);

}  // namespace crvios::common::plugin
