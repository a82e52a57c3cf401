// The player's sensor source fed by ROS callbacks: IMU samples and stereo
// frames as they arrive, handed to the player in time order.
#pragma once

#include "crvios/host/run/player.hpp"

#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>

namespace crvios::ros_node {

/// Ordering: a frame at t goes to the player once an IMU sample at or after
/// t has arrived (so every sample up to t precedes it, as in a dataset
/// stream), IMU samples up to it before it; IMU samples after the newest
/// frame wait for the next one. A frame older than what was already handed
/// on (its IMU went out), or a sample older than the newest one, is dropped
/// and counted: the stream stays ordered.
class LiveSource : public run::SensorSource {
 public:
  /// 10 s at 200 Hz.
  static constexpr size_t kMaxImuWaiting = 2000;
  /// Callback threads. `images` are cam0 (and cam1), already synchronized.
  void add_imu(const sensor_msgs::Imu& msg);
  void add_frame(const std::vector<const sensor_msgs::Image*>& images);
  /// No more events: next() returns false once the queue is drained.
  void close();

  /// Player thread: blocks until an event is ready or close().
  bool next(run::SensorEvent& out) override;

  /// steady_clock ns when the frame of stamp t_ns arrived (both images
  /// received); -1 when unknown. Forgets it.
  int64_t take_arrival_ns(int64_t t_ns);

  struct Counts {
    size_t frames_in = 0;
    size_t frames_late = 0;        ///< older than what had gone to the player
    size_t frames_bad_image = 0;   ///< encoding crvios does not read, short data
    size_t imu_in = 0;
    size_t imu_late = 0;           ///< not after the previous sample
    size_t imu_discarded = 0;      ///< more than kMaxImuWaiting waited for a frame
  };
  Counts counts() const;
  /// The first bad image's reason, for the log.
  std::string first_bad_image() const;

 private:
  void release_locked();

  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<run::SensorEvent> imu_waiting_;
  std::map<int64_t, run::SensorEvent> frames_waiting_;
  std::deque<run::SensorEvent> out_;
  std::map<int64_t, int64_t> arrival_ns_;
  int64_t last_imu_ns_ = INT64_MIN;
  int64_t released_until_ns_ = INT64_MIN;
  uint64_t next_frame_index_ = 0;
  bool closed_ = false;
  Counts counts_;
  std::string first_bad_image_;
};

}  // namespace crvios::ros_node
