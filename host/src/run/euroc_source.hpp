// A dataset sequence (an ASL folder, a ROS bag) as a player source.
#pragma once

#include "crvios/host/dataset/sequence.hpp"
#include "crvios/host/run/player.hpp"

namespace crvios::run::detail {

class EurocSource : public SensorSource {
 public:
  explicit EurocSource(dataset::Sequence& dataset) : dataset_(dataset) {}
  bool next(SensorEvent& out) override;
  size_t frame_count() const override { return dataset_.frame_count(); }
  /// Frames come with images_deferred: decoded here, on the estimator
  /// thread, only for frames that are processed.
  bool load_images(SensorEvent& event, std::string& error) override;

 private:
  dataset::Sequence& dataset_;
  dataset::Event event_;
};

}  // namespace crvios::run::detail
