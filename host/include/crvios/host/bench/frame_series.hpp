// One run's per-frame numbers as the player reports them (processed frames
// only), in ms of thread CPU time:
//   frame_ms        the estimator thread in add_frame (the player measures it)
//   frontend_ms     the estimator's own frontend_ns (frames that report it)
//   backend_ms      the estimator's own backend_ns (frames that report it)
//   backend_frame_ms frame_ms of the frames whose backend_ns is above 0 (an
//                   estimator that solves on some frames only: vins)
//   features        features_detected + features_tracked (frames that report both)
//   unattributed_ms frame_ms minus the sum of the stages (with stages only)
// and, for an estimator with crvios.stage_times/1, one series per stage
// named as the estimator names it.
#pragma once

#include <string>
#include <vector>

#include "crvios/host/bench/stats.hpp"
#include "crvios/host/run/player.hpp"

namespace crvios::bench {

class FrameSeries : public run::PlayerObserver {
 public:
  /// collect_stages false: the stage series stay empty even if the
  /// estimator reports stages (stage_names() still lists them).
  explicit FrameSeries(bool collect_stages = true) : collect_stages_(collect_stages) {}

  void on_stages(const std::vector<std::string>& names) override { stage_names_ = names; }
  void on_frame(const run::FrameRecord& record) override;

  const Series& frames() const { return frames_; }
  const Series& stages() const { return stages_; }
  /// The estimator's stages; empty when it reports none.
  const std::vector<std::string>& stage_names() const { return stage_names_; }

 private:
  bool collect_stages_;
  std::vector<std::string> stage_names_;
  Series frames_, stages_;
};

}  // namespace crvios::bench
