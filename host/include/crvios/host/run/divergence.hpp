// Divergence detection: whether an estimator's output is one no vehicle
// produces, whatever the estimator. The player asks after every processed
// frame; what it does then (stop the run or reset the estimator) is the
// profile's "divergence" section (profiles/README.md).
//
// Criteria, in the order they are checked (the first one met is reported):
//   non_finite     a NaN or infinite position, orientation or (when flagged
//                  valid) velocity, or a zero quaternion;
//   covariance     (when flagged valid) a non-finite entry, a negative
//                  variance, or a position sigma above max_position_sigma_m;
//   speed          |v_w_i| above max_speed_mps;
//   position_jump  a step from the previous accepted pose longer than
//                  max_speed_mps * dt + step_tolerance_m.
// Only states the estimator flags valid are judged: an initializing
// estimator without a pose is not diverged.
#pragma once

#include <crvios/crvios.h>

#include <cstdint>
#include <optional>
#include <string>

#include "crvios/host/profile/profile.hpp"

namespace crvios::run {

struct DivergenceEvent {
  int64_t t_ns = 0;
  uint64_t frame_index = 0;
  std::string criterion;  ///< "non_finite", "covariance", "speed", "position_jump"
  std::string reason;     ///< the values that met it, e.g. "speed 500 m/s > 50 m/s"
  /// Action reset: how the fresh instance started, "warm" or "cold"
  /// (PlayerConfig::warm_restart); "" when the run stopped.
  std::string restart;
};

class DivergenceDetector {
 public:
  explicit DivergenceDetector(const profile::DivergenceSettings& settings) : settings_(settings) {}

  /// Judges the state after frame `frame_index` at `t_ns` (the frame's time,
  /// which the host knows, rather than the state's own stamp). A plausible
  /// pose becomes the reference of the next step; a diverged one does not.
  std::optional<DivergenceEvent> check(const crvios_state& state, int64_t t_ns, uint64_t frame_index);

  /// Forgets the reference pose: a reset estimator has a world frame of its own.
  void restart() { has_previous_ = false; }

 private:
  std::optional<std::string> non_finite(const crvios_state& state) const;
  std::optional<std::string> covariance(const crvios_state& state) const;

  profile::DivergenceSettings settings_;
  bool has_previous_ = false;
  int64_t previous_t_ns_ = 0;
  double previous_p_w_i_[3] = {0, 0, 0};
};

}  // namespace crvios::run
