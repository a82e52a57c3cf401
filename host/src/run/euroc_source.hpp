// The EuRoC dataset reader as a player source.
#pragma once

#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/run/player.hpp"

namespace crvios::run::detail {

class EurocSource : public SensorSource {
 public:
  explicit EurocSource(dataset::EurocDataset& dataset) : dataset_(dataset) {}
  bool next(SensorEvent& out) override;
  size_t frame_count() const override { return dataset_.frame_count(); }

 private:
  dataset::EurocDataset& dataset_;
  dataset::Event event_;
};

}  // namespace crvios::run::detail
