// The StereoTracker's parts as stages of crvios.stage_times/1 (see
// stage_times.h), for an estimator built on the C++ SDK: construct it in the
// estimator's constructor with the SDK's stage table, call add() in
// on_frame after StereoTracker::process.
//
// Stage names, in this order (TrackerStats has their exact extent):
//   frontend.pyramids   resize, brightness normalization and matching, pyramids
//   frontend.tracking   temporal KLT of the tracked features
//   frontend.stereo     left-right matching of tracked and new features
//   frontend.ransac     two-point RANSAC on the temporal matches
//   frontend.detection  grid pruning, FAST detection, the output list
#pragma once

#include <crvios/common/frontend/stereo_tracker.hpp>
#include <crvios/sdk/plugin.hpp>

#include <cstddef>

namespace crvios::common {

class TrackerStages {
 public:
  explicit TrackerStages(sdk::StageTable& table)
      : first_(table.declare({"frontend.pyramids", "resize, brightness normalization and matching, image pyramids"})) {
    table.declare({"frontend.tracking", "temporal KLT of the tracked features (gyro-predicted)"});
    table.declare({"frontend.stereo", "left-right KLT matching of tracked and new features"});
    table.declare({"frontend.ransac", "two-point RANSAC on the temporal matches"});
    table.declare({"frontend.detection", "grid pruning, FAST detection of new features"});
  }

  /// Adds the last process() call's parts to the frame being processed.
  void add(const TrackerStats& s, sdk::StageTable& table) const {
    table.add(first_, s.pyramid_ns);
    table.add(first_ + 1, s.tracking_ns);
    table.add(first_ + 2, s.stereo_ns);
    table.add(first_ + 3, s.ransac_ns);
    table.add(first_ + 4, s.detection_ns);
  }

 private:
  size_t first_;
};

}  // namespace crvios::common
