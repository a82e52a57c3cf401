// A dataset sequence (an ASL folder, a ROS bag) as a player source.
#pragma once

#include "crvios/host/dataset/sequence.hpp"
#include "crvios/host/run/play_window.hpp"
#include "crvios/host/run/player.hpp"

#include <optional>

namespace crvios::run::detail {

class EurocSource : public SensorSource {
 public:
  /// With a range: only the events in it (play_window.hpp).
  explicit EurocSource(dataset::Sequence& dataset, std::optional<PlayRange> range = std::nullopt)
      : dataset_(dataset), range_(range) {}
  bool next(SensorEvent& out) override;
  size_t frame_count() const override { return range_ ? range_->frames : dataset_.frame_count(); }
  /// Frames come with images_deferred: decoded here, on the estimator
  /// thread, only for frames that are processed.
  bool load_images(SensorEvent& event, std::string& error) override;

 private:
  dataset::Sequence& dataset_;
  dataset::Event event_;
  std::optional<PlayRange> range_;
};

}  // namespace crvios::run::detail
