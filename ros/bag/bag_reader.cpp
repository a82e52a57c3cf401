#include "crvios/ros/bag.hpp"

#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/error.hpp"
#include "bag/image_convert.hpp"
#include "bag/image_head.hpp"

#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include <cmath>
#include <map>
#include <mutex>

namespace crvios::bag {

namespace {

const char* const kImageType = "sensor_msgs/Image";
const char* const kImuType = "sensor_msgs/Imu";

std::string topics_text(const std::map<std::string, std::string>& types) {
  std::string out;
  for (const auto& [topic, type] : types) out += (out.empty() ? "" : ", ") + topic + " (" + type + ")";
  return out.empty() ? "no topic" : out;
}

/// The bag's topics and their types; a topic recorded with two types is an error.
std::map<std::string, std::string> topic_types(const rosbag::Bag& bag, const std::string& path) {
  rosbag::View all(bag);
  std::map<std::string, std::string> types;
  for (const rosbag::ConnectionInfo* c : all.getConnections()) {
    auto [it, added] = types.emplace(c->topic, c->datatype);
    if (!added && it->second != c->datatype)
      throw InputError::at(path, 0, "topic " + c->topic + " holds both " + it->second + " and " + c->datatype);
  }
  return types;
}

void require_topic(const std::map<std::string, std::string>& types, const std::string& path, const std::string& topic,
                   const std::string& key, const std::vector<std::string>& expected) {
  const auto it = types.find(topic);
  if (it == types.end())
    throw InputError::at(path, 0,
                         "no topic " + topic + " (profile dataset.topics." + key + "); the bag has " +
                             topics_text(types));
  for (const std::string& type : expected)
    if (it->second == type) return;
  std::string want;
  for (const std::string& type : expected) want += (want.empty() ? "" : " or ") + type;
  throw InputError::at(path, 0, "topic " + topic + " (dataset.topics." + key + ") is " + it->second + ", expected " + want);
}

/// Stamps of a topic must increase strictly in bag order, as a data.csv's rows.
void check_order(int64_t t_ns, int64_t previous, long n, const std::string& source) {
  if (n > 1 && t_ns <= previous)
    throw InputError::at(source, n,
                         "header stamp " + std::to_string(t_ns) + " ns is " + (t_ns == previous ? "equal to" : "earlier than") +
                             " " + std::to_string(previous) + " ns of message " + std::to_string(n - 1) +
                             "; a topic's messages must be in stamp order (rosbag filter or re-record the bag sorted)");
}

std::string image_name(const std::string& source, long n) { return source + ":" + std::to_string(n); }

/// The image messages of a bag; handle = index into messages[camera].
class BagImageStore : public dataset::ImageStore {
 public:
  explicit BagImageStore(std::unique_ptr<rosbag::Bag> bag) : bag_(std::move(bag)) {}

  const rosbag::Bag& bag() const { return *bag_; }
  std::vector<std::vector<rosbag::MessageInstance>> messages;
  std::vector<std::vector<dataset::ImageHeader>> headers;

  bool exists(size_t, size_t) override { return true; }

  std::optional<dataset::ImageHeader> header(size_t camera, size_t handle) override {
    return headers[camera][handle];
  }

  cv::Mat decode(size_t camera, size_t handle, std::string& reason, bool& exists) override {
    exists = true;
    sensor_msgs::ImageConstPtr msg;
    try {
      // rosbag::Bag reads through one file position and buffer.
      std::lock_guard<std::mutex> lock(mutex_);
      msg = messages[camera][handle].instantiate<sensor_msgs::Image>();
    } catch (const std::exception& e) {
      reason += std::string(" (") + e.what() + ")";
      return {};
    }
    if (!msg) return {};
    std::string error;
    cv::Mat grey = to_grey(*msg, error);
    // The headers were checked before the run: a message that reads
    // differently now is damage to this frame only.
    if (grey.empty()) reason = error;
    return grey;
  }

 private:
  std::unique_ptr<rosbag::Bag> bag_;
  std::mutex mutex_;
};

dataset::ImageHeader header_of(const ImageHead& head) {
  dataset::ImageHeader out;
  out.width = static_cast<int>(head.width);
  out.height = static_cast<int>(head.height);
  const Encoding enc = parse_encoding(head.encoding);
  if (enc.sixteen) out.not_8bit = "encoding " + head.encoding;
  if (enc.to_grey >= 0) out.colour = "encoding " + head.encoding;
  return out;
}

void read_camera(const rosbag::Bag& bag, const std::string& path, const std::string& topic, BagImageStore& store,
                 dataset::CameraIndex& index) {
  index.source = path + ":" + topic;
  std::vector<rosbag::MessageInstance> messages;
  std::vector<dataset::ImageHeader> headers;
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  int64_t previous = 0;
  for (const rosbag::MessageInstance& m : view) {
    const long n = static_cast<long>(messages.size()) + 1;
    boost::shared_ptr<ImageHead> head;
    try {
      head = m.instantiate<ImageHead>();
    } catch (const std::exception& e) {
      throw InputError::at(index.source, n, std::string("cannot read the image message (") + e.what() + ")");
    }
    const Encoding enc = parse_encoding(head->encoding);
    if (enc.channels == 0 && !enc.sixteen)
      throw InputError::at(index.source, n,
                           "encoding '" + head->encoding + "': crvios reads " + kEncodingsRead);
    const int64_t t_ns = static_cast<int64_t>(head->stamp_ns);
    check_order(t_ns, previous, n, index.source);
    previous = t_ns;
    dataset::CameraIndexEntry e;
    e.t_ns = t_ns;
    e.position = n;
    e.image = image_name(index.source, n);
    e.handle = messages.size();
    index.entries.push_back(std::move(e));
    headers.push_back(header_of(*head));
    messages.push_back(m);
  }
  if (index.entries.empty()) throw InputError::at(index.source, 0, "the topic has no message");
  store.messages.push_back(std::move(messages));
  store.headers.push_back(std::move(headers));
}

bool finite(const geometry_msgs::Vector3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

void read_imu(const rosbag::Bag& bag, const std::string& path, const std::string& topic, dataset::ImuIndex& imu) {
  imu.source = path + ":" + topic;
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  int64_t previous = 0;
  for (const rosbag::MessageInstance& m : view) {
    const long n = static_cast<long>(imu.samples.size()) + 1;
    const sensor_msgs::ImuConstPtr msg = m.instantiate<sensor_msgs::Imu>();
    if (!msg) throw InputError::at(imu.source, n, "not a sensor_msgs/Imu message");
    const int64_t t_ns = static_cast<int64_t>(msg->header.stamp.toNSec());
    check_order(t_ns, previous, n, imu.source);
    previous = t_ns;
    if (!finite(msg->angular_velocity) || !finite(msg->linear_acceleration))
      throw InputError::at(imu.source, n, "angular_velocity or linear_acceleration is not finite");
    dataset::ImuSample s;
    s.t_ns = t_ns;
    s.gyro_i = {msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z};
    s.accel_i = {msg->linear_acceleration.x, msg->linear_acceleration.y, msg->linear_acceleration.z};
    imu.samples.push_back(s);
    imu.positions.push_back(n);
  }
}

Eigen::Quaterniond quaternion(const geometry_msgs::Quaternion& q) { return Eigen::Quaterniond(q.w, q.x, q.y, q.z); }
Eigen::Vector3d vector(double x, double y, double z) { return {x, y, z}; }

/// Ground truth poses of a TransformStamped, PoseStamped or PointStamped topic.
std::vector<dataset::GroundTruthPose> read_groundtruth(const rosbag::Bag& bag, const std::string& source,
                                                       const std::string& topic, std::vector<std::string>& warnings) {
  std::vector<dataset::GroundTruthPose> out;
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  bool positions_only = false;
  int64_t previous = 0;
  for (const rosbag::MessageInstance& m : view) {
    const long n = static_cast<long>(out.size()) + 1;
    dataset::GroundTruthPose pose;
    ros::Time stamp;
    if (auto t = m.instantiate<geometry_msgs::TransformStamped>()) {
      stamp = t->header.stamp;
      pose.p_w_i = vector(t->transform.translation.x, t->transform.translation.y, t->transform.translation.z);
      pose.q_w_i = quaternion(t->transform.rotation);
    } else if (auto p = m.instantiate<geometry_msgs::PoseStamped>()) {
      stamp = p->header.stamp;
      pose.p_w_i = vector(p->pose.position.x, p->pose.position.y, p->pose.position.z);
      pose.q_w_i = quaternion(p->pose.orientation);
    } else if (auto q = m.instantiate<geometry_msgs::PointStamped>()) {
      stamp = q->header.stamp;
      pose.p_w_i = vector(q->point.x, q->point.y, q->point.z);
      positions_only = true;
    } else {
      throw InputError::at(source, n, "not a TransformStamped, PoseStamped or PointStamped message");
    }
    pose.t_ns = static_cast<int64_t>(stamp.toNSec());
    check_order(pose.t_ns, previous, n, source);
    previous = pose.t_ns;
    const double norm = pose.q_w_i.norm();
    if (!pose.p_w_i.allFinite() || !std::isfinite(norm) || std::abs(norm - 1.0) > 1e-2)
      throw InputError::at(source, n, "position not finite or orientation not a unit quaternion");
    pose.q_w_i.normalize();
    out.push_back(pose);
  }
  if (positions_only)
    warnings.push_back(source + ": ground truth of positions only (geometry_msgs/PointStamped): orientation taken as "
                                "identity, the ATE's rotation error means nothing");
  return out;
}

}  // namespace

std::unique_ptr<dataset::Sequence> open_bag(const std::string& path, const dataset::OpenOptions& options) {
  if (options.cameras != 1 && options.cameras != 2)
    throw InputError("dataset cameras must be 1 (mono) or 2 (stereo), got " + std::to_string(options.cameras));
  auto bag = std::make_unique<rosbag::Bag>();
  try {
    bag->open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw InputError::at(path, 0, std::string("cannot be read as a ROS 1 bag (") + e.what() + ")");
  }
  const std::map<std::string, std::string> types = topic_types(*bag, path);
  const dataset::BagTopics& topics = options.topics;
  require_topic(types, path, topics.cam0, "cam0", {kImageType});
  if (options.cameras == 2) require_topic(types, path, topics.cam1, "cam1", {kImageType});
  require_topic(types, path, topics.imu, "imu", {kImuType});
  const std::vector<std::string> gt_types = {"geometry_msgs/TransformStamped", "geometry_msgs/PoseStamped",
                                             "geometry_msgs/PointStamped"};
  std::string gt_topic = topics.groundtruth;
  if (gt_topic.empty()) {
    for (const char* euroc : {"/leica/position", "/vicon/firefly_sbx/firefly_sbx"})
      if (types.count(euroc) != 0 && gt_topic.empty()) gt_topic = euroc;
  }
  if (!gt_topic.empty()) require_topic(types, path, gt_topic, "groundtruth", gt_types);

  dataset::SequenceParts parts;
  parts.options = options;
  parts.name = path;
  dataset::read_sequence_calibration("", parts);

  auto store = std::make_unique<BagImageStore>(std::move(bag));
  const std::vector<std::string> cam_topics = {topics.cam0, topics.cam1};
  for (int k = 0; k < options.cameras; ++k) {
    parts.cameras.emplace_back();
    read_camera(store->bag(), path, cam_topics[static_cast<size_t>(k)], *store, parts.cameras.back());
  }
  read_imu(store->bag(), path, topics.imu, parts.imu);
  if (!gt_topic.empty()) {
    parts.groundtruth = read_groundtruth(store->bag(), path + ":" + gt_topic, gt_topic, parts.warnings);
    parts.warnings.push_back(path + ": ground truth from " + gt_topic + " (" + std::to_string(parts.groundtruth.size()) +
                             " poses)");
  }
  return std::make_unique<dataset::Sequence>(std::move(parts), std::move(store));
}

void register_bag_reader() { dataset::register_bag_reader(&open_bag); }

}  // namespace crvios::bag
