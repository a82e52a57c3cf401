// What crvios_ros publishes of the player's run: nav_msgs/Odometry and the
// TF world -> imu per pose, the CRVIOS decisions per frame on a
// diagnostic_msgs/DiagnosticArray topic, and each frame's latency from its
// arrival (both images received) to its odometry published.
#pragma once

#include "crvios/host/run/player.hpp"
#include "node/live_source.hpp"

#include <ros/ros.h>
#include <tf2_ros/transform_broadcaster.h>

#include <string>
#include <vector>

namespace crvios::ros_node {

struct Frames {
  std::string world = "world";
  std::string imu = "imu";
};

class NodeObserver : public run::PlayerObserver {
 public:
  NodeObserver(ros::NodeHandle& nh, LiveSource& source, Frames frames);

  void on_start(const std::vector<std::string>& logged_params) override;
  void on_pose(const crvios_state& state) override;
  void on_frame(const run::FrameRecord& record) override;
  void on_message(const std::string& message) override;

  /// Latency of every frame that got a pose, ms, in stream order.
  const std::vector<double>& latencies_ms() const { return latencies_ms_; }
  size_t dropped() const { return dropped_; }
  size_t lost() const { return lost_; }

 private:
  LiveSource& source_;
  Frames frames_;
  ros::Publisher odometry_;
  ros::Publisher diagnostics_;
  tf2_ros::TransformBroadcaster tf_;
  std::vector<std::string> logged_params_;
  std::vector<double> latencies_ms_;
  size_t processed_ = 0, dropped_ = 0, lost_ = 0, failed_ = 0;
};

}  // namespace crvios::ros_node
