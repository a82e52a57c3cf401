#include "node/node_observer.hpp"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>

#include <Eigen/Geometry>

#include <chrono>
#include <sstream>

namespace crvios::ros_node {

namespace {

ros::Time ros_time(int64_t t_ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(t_ns));
  return t;
}

diagnostic_msgs::KeyValue key_value(const std::string& key, const std::string& value) {
  diagnostic_msgs::KeyValue kv;
  kv.key = key;
  kv.value = value;
  return kv;
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

}  // namespace

NodeObserver::NodeObserver(ros::NodeHandle& nh, LiveSource& source, Frames frames)
    : source_(source),
      frames_(std::move(frames)),
      odometry_(nh.advertise<nav_msgs::Odometry>("odometry", 100)),
      diagnostics_(nh.advertise<diagnostic_msgs::DiagnosticArray>("diagnostics", 100)) {}

void NodeObserver::on_start(const std::vector<std::string>& logged_params) { logged_params_ = logged_params; }

void NodeObserver::on_pose(const crvios_state& s) {
  const ros::Time stamp = ros_time(s.t_ns);
  nav_msgs::Odometry odom;
  odom.header.stamp = stamp;
  odom.header.frame_id = frames_.world;
  odom.child_frame_id = frames_.imu;
  odom.pose.pose.position.x = s.p_w_i[0];
  odom.pose.pose.position.y = s.p_w_i[1];
  odom.pose.pose.position.z = s.p_w_i[2];
  odom.pose.pose.orientation.x = s.q_w_i[0];
  odom.pose.pose.orientation.y = s.q_w_i[1];
  odom.pose.pose.orientation.z = s.q_w_i[2];
  odom.pose.pose.orientation.w = s.q_w_i[3];
  // Odometry's twist is in the child frame: v_i = R_w_i^T v_w.
  const Eigen::Quaterniond q_w_i(s.q_w_i[3], s.q_w_i[0], s.q_w_i[1], s.q_w_i[2]);
  const Eigen::Vector3d v_i = q_w_i.conjugate() * Eigen::Vector3d(s.v_w_i[0], s.v_w_i[1], s.v_w_i[2]);
  odom.twist.twist.linear.x = v_i.x();
  odom.twist.twist.linear.y = v_i.y();
  odom.twist.twist.linear.z = v_i.z();
  if ((s.flags & CRVIOS_STATE_COVARIANCE_VALID) != 0) {
    // crvios orders [dtheta, dp]; ROS's pose covariance is [dp, dtheta].
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c)
        odom.pose.covariance[static_cast<size_t>(r * 6 + c)] = s.covariance_pose[((r + 3) % 6) * 6 + (c + 3) % 6];
  } else {
    odom.pose.covariance[0] = -1;
  }
  odometry_.publish(odom);

  geometry_msgs::TransformStamped tf;
  tf.header = odom.header;
  tf.child_frame_id = frames_.imu;
  tf.transform.translation.x = s.p_w_i[0];
  tf.transform.translation.y = s.p_w_i[1];
  tf.transform.translation.z = s.p_w_i[2];
  tf.transform.rotation = odom.pose.pose.orientation;
  tf_.sendTransform(tf);

  const int64_t arrival = source_.take_arrival_ns(s.t_ns);
  if (arrival >= 0) {
    const int64_t now =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
    const double ms = static_cast<double>(now - arrival) * 1e-6;
    latencies_ms_.push_back(ms);
    ROS_INFO_NAMED("latency", "frame %lld: image arrival -> odometry published %.3f ms",
                   static_cast<long long>(s.t_ns), ms);
  }
}

void NodeObserver::on_frame(const run::FrameRecord& r) {
  switch (r.outcome) {
    case run::FrameOutcome::Processed: ++processed_; break;
    case run::FrameOutcome::Dropped: ++dropped_; break;
    case run::FrameOutcome::Lost: ++lost_; break;
    case run::FrameOutcome::Failed: ++failed_; break;
  }
  diagnostic_msgs::DiagnosticStatus status;
  status.name = "crvios";
  status.hardware_id = "crvios_ros";
  status.level = r.outcome == run::FrameOutcome::Failed ? diagnostic_msgs::DiagnosticStatus::WARN
                                                        : diagnostic_msgs::DiagnosticStatus::OK;
  status.message = std::string(run::to_string(r.outcome)) + (r.reason.empty() ? "" : ": " + r.reason);
  status.values.push_back(key_value("t_ns", std::to_string(r.t_ns)));
  status.values.push_back(key_value("outcome", run::to_string(r.outcome)));
  status.values.push_back(key_value("tracking", run::tracking_status_name(r.status)));
  // kappa_f, kappa_p: the counters of Algorithm 1; then the logged
  // parameters (Phi: features, Lambda: iterations ...), the policies' own
  // diagnostics (chi, delta ...) and the totals.
  status.values.push_back(key_value("kappa_f", std::to_string(r.kappa_f)));
  status.values.push_back(key_value("kappa_p", std::to_string(r.kappa_p)));
  for (size_t i = 0; i < r.param_values.size() && i < logged_params_.size(); ++i)
    status.values.push_back(key_value("param." + logged_params_[i], number(r.param_values[i])));
  if (!r.changes.empty()) status.values.push_back(key_value("changes", r.changes));
  if (r.has_resource) status.values.push_back(key_value("chi", number(r.resource.core_usage_percent)));
  // The real-time figures: frames waiting when this one arrived, and the
  // latency from its arrival to its pose (absent for a frame with no pose).
  if (r.queue_depth >= 0) status.values.push_back(key_value("queue_depth", std::to_string(r.queue_depth)));
  if (r.pose_latency_ns >= 0)
    status.values.push_back(key_value("pose_latency_ms", number(static_cast<double>(r.pose_latency_ns) * 1e-6)));
  std::stringstream diagnostics(r.diagnostics);
  std::string item;
  while (std::getline(diagnostics, item, ';')) {
    const size_t eq = item.find('=');
    if (eq != std::string::npos) status.values.push_back(key_value(item.substr(0, eq), item.substr(eq + 1)));
  }
  status.values.push_back(key_value("frames_processed", std::to_string(processed_)));
  status.values.push_back(key_value("frames_dropped_policy", std::to_string(dropped_)));
  status.values.push_back(key_value("frames_lost_lag", std::to_string(lost_)));
  status.values.push_back(key_value("frames_failed", std::to_string(failed_)));
  diagnostic_msgs::DiagnosticArray array;
  array.header.stamp = ros_time(r.t_ns);
  array.status.push_back(std::move(status));
  diagnostics_.publish(array);
}

void NodeObserver::on_message(const std::string& message) { ROS_WARN("%s", message.c_str()); }

}  // namespace crvios::ros_node
