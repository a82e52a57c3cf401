// msckf's stages of crvios.stage_times/1: the shared front-end's
// (tracker_stages.hpp), then the filter's parts of a frame (UpdateReport):
//   backend.propagation  propagation to the frame time and the new clone
//   backend.features     triangulation, residuals and gating of ended tracks
//   backend.pruning      residuals of the pruned clones' features, clone removal
//   backend.update       the EKF update
// The gyro prediction for the front-end, the feature hand-over and the
// static initializer's attempts are in no stage.
#pragma once

#include <crvios/common/frontend/tracker_stages.hpp>
#include <crvios/msckf/filter.hpp>
#include <crvios/sdk/plugin.hpp>

#include <cstddef>

namespace crvios::msckf {

class MsckfStages {
 public:
  explicit MsckfStages(sdk::StageTable& table)
      : frontend_(table),
        propagation_(table.declare({"backend.propagation", "IMU propagation to the frame time, new clone"})) {
    table.declare({"backend.features", "triangulation, residuals and gating of the tracks that ended"});
    table.declare({"backend.pruning", "residuals of the pruned clones' features, clone removal"});
    table.declare({"backend.update", "EKF update: compression, gain, covariance"});
  }

  void add(const common::TrackerStats& tracker, const UpdateReport& filter, sdk::StageTable& table) const {
    frontend_.add(tracker, table);
    table.add(propagation_, filter.propagation_ns);
    table.add(propagation_ + 1, filter.features_ns);
    table.add(propagation_ + 2, filter.pruning_ns);
    table.add(propagation_ + 3, filter.update_ns);
  }

 private:
  common::TrackerStages frontend_;
  size_t propagation_;
};

}  // namespace crvios::msckf
