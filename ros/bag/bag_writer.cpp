#include "crvios/ros/bag.hpp"

#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/eval/trajectory.hpp"

#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

namespace crvios::bag {

namespace {

ros::Time stamp_of(int64_t t_ns, const std::string& what) {
  // ros::Time holds unsigned seconds; rosbag refuses times before TIME_MIN.
  if (t_ns <= 0)
    throw InputError(what + ": time " + std::to_string(t_ns) + " ns cannot be a ROS time (must be > 0)");
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(t_ns));
  return t;
}

sensor_msgs::Image image_message(const cv::Mat& image, const ros::Time& stamp, const std::string& frame_id, uint32_t seq) {
  sensor_msgs::Image msg;
  msg.header.seq = seq;
  msg.header.stamp = stamp;
  msg.header.frame_id = frame_id;
  msg.height = static_cast<uint32_t>(image.rows);
  msg.width = static_cast<uint32_t>(image.cols);
  msg.encoding = "mono8";
  msg.is_bigendian = 0;
  msg.step = static_cast<uint32_t>(image.cols);
  msg.data.resize(static_cast<size_t>(image.rows) * static_cast<size_t>(image.cols));
  for (int r = 0; r < image.rows; ++r)
    std::copy(image.ptr<uint8_t>(r), image.ptr<uint8_t>(r) + image.cols,
              msg.data.begin() + static_cast<std::ptrdiff_t>(r) * image.cols);
  return msg;
}

}  // namespace

WriteStats write_bag_from_asl(const std::string& asl_root, const std::string& bag_path, const WriteOptions& options) {
  dataset::OpenOptions open;
  open.cameras = options.cameras;
  open.imu_lead_s = -1;
  open.trim_imu_after_last_frame = false;
  dataset::EurocDataset data = dataset::EurocDataset::open(asl_root, open);
  const std::string gt_topic =
      options.topics.groundtruth.empty() ? options.default_groundtruth_topic : options.topics.groundtruth;

  rosbag::Bag bag;
  try {
    bag.open(bag_path, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw InputError::at(bag_path, 0, std::string("cannot be written (") + e.what() + ")");
  }
  WriteStats stats;
  try {
    dataset::Event event;
    const std::string cam_topics[2] = {options.topics.cam0, options.topics.cam1};
    const std::string frame_ids[2] = {options.frame_id_cam0, options.frame_id_cam1};
    while (data.next(event)) {
      if (event.kind == dataset::Event::Kind::Imu) {
        const ros::Time t = stamp_of(event.imu.t_ns, data.name() + " imu0");
        sensor_msgs::Imu msg;
        msg.header.seq = static_cast<uint32_t>(stats.imu_samples);
        msg.header.stamp = t;
        msg.header.frame_id = options.frame_id_imu;
        // No orientation estimate (REP 145: covariance[0] = -1).
        msg.orientation_covariance[0] = -1;
        msg.angular_velocity.x = event.imu.gyro_i.x();
        msg.angular_velocity.y = event.imu.gyro_i.y();
        msg.angular_velocity.z = event.imu.gyro_i.z();
        msg.linear_acceleration.x = event.imu.accel_i.x();
        msg.linear_acceleration.y = event.imu.accel_i.y();
        msg.linear_acceleration.z = event.imu.accel_i.z();
        bag.write(options.topics.imu, t, msg);
        ++stats.imu_samples;
        continue;
      }
      const ros::Time t = stamp_of(event.frame.t_ns, data.name() + " frame");
      for (size_t k = 0; k < event.frame.images.size(); ++k)
        bag.write(cam_topics[k], t,
                  image_message(event.frame.images[k], t, frame_ids[k], static_cast<uint32_t>(stats.frames)));
      ++stats.frames;
    }
    if (const auto gt = data.groundtruth_path()) {
      for (const eval::StampedPose& pose : eval::read_trajectory(*gt)) {
        const ros::Time t = stamp_of(pose.t_ns, *gt);
        geometry_msgs::TransformStamped msg;
        msg.header.seq = static_cast<uint32_t>(stats.groundtruth_poses);
        msg.header.stamp = t;
        msg.header.frame_id = "world";
        msg.child_frame_id = "body";
        msg.transform.translation.x = pose.p.x();
        msg.transform.translation.y = pose.p.y();
        msg.transform.translation.z = pose.p.z();
        msg.transform.rotation.w = pose.q.w();
        msg.transform.rotation.x = pose.q.x();
        msg.transform.rotation.y = pose.q.y();
        msg.transform.rotation.z = pose.q.z();
        bag.write(gt_topic, t, msg);
        ++stats.groundtruth_poses;
      }
    }
    bag.close();
  } catch (const rosbag::BagException& e) {
    throw InputError::at(bag_path, 0, std::string("writing failed (") + e.what() + ")");
  }
  return stats;
}

}  // namespace crvios::bag
