// The part of a sequence `crvios run --start S --duration D` plays (as
// OpenVINS's bag_start / bag_durr): the frames from S seconds after the
// first frame, for D seconds, and only the IMU samples from the first played
// frame on, so that an estimator starts as it would in flight, with no IMU
// history.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace crvios::run {

struct PlayWindow {
  std::optional<double> start_s;     ///< seconds after the first frame; unset: 0
  std::optional<double> duration_s;  ///< seconds from the first played frame; unset: to the end
  bool set() const { return start_s.has_value() || duration_s.has_value(); }
};

struct PlayRange {
  int64_t begin_ns = 0;    ///< the first played frame; nothing earlier is played
  int64_t end_ns = 0;      ///< nothing later is played
  size_t frames = 0;       ///< frames in [begin_ns, end_ns]
  bool clipped = false;    ///< the duration went past the last frame
};

/// The range of frame_times_ns (sorted) that `window` selects. Throws
/// crvios::InputError naming `what` (the dataset) for a negative or
/// non-finite start or duration, a zero duration, or a start at or beyond
/// the last frame.
PlayRange resolve_play_window(const std::vector<int64_t>& frame_times_ns, const PlayWindow& window,
                              const std::string& what);

}  // namespace crvios::run
