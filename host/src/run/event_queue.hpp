// The queue between the reader thread and the estimator thread. IMU samples
// and lost-frame markers never count against the capacity; only frames
// waiting to be taken by the estimator thread do.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <vector>

#include "crvios/host/run/player.hpp"

namespace crvios::run::detail {

struct QueueItem {
  enum class Kind { Event, Lost, End };
  Kind kind = Kind::End;
  SensorEvent event;     ///< Event; Lost: t_ns and frame_index only
  size_t waiting = 0;    ///< Lost: frames that were waiting
  /// Wall-clock real time: when the frame was queued (steady clock ns) and
  /// how many frames were waiting then.
  int64_t arrival_ns = 0;
  size_t depth = 0;
};

class EventQueue {
 public:
  /// Appends without waiting (IMU samples, markers, the end).
  void push(QueueItem item);
  /// Appends a frame if fewer than `capacity` frames wait; otherwise
  /// appends a Lost marker instead. Returns true when the frame went in.
  bool push_frame_or_lose(QueueItem item, size_t capacity);
  /// Waits until fewer than `capacity` frames wait (or abort), then appends.
  /// Returns false when aborted.
  bool push_frame_waiting(QueueItem item, size_t capacity);
  /// Takes the oldest item, waiting for one; End once aborted.
  QueueItem pop();
  /// Frames queued now.
  size_t frames_queued() const;
  /// The sequence times of the queued frames, oldest first, up to the first
  /// for which `past(t_ns)` holds (not included) or `cap` of them. Waits
  /// until that list is final: such a frame queued, `cap` listed, the end
  /// queued, or abort. The reader must be able to queue `cap` frames.
  std::vector<int64_t> frame_times_until(const std::function<bool(int64_t)>& past, size_t cap);
  /// Makes every waiter return; later pops give End.
  void abort();
  bool aborted() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<QueueItem> items_;
  size_t frames_waiting_ = 0;
  bool aborted_ = false;
};

}  // namespace crvios::run::detail
