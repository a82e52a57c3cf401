// ROS 1 bags as crvios sequences, through librosbag_storage (built only
// where CMake finds ROS; see ros/README.md).
//
// Reading (open_bag): the topics of OpenOptions::topics. cam0/cam1 are
// sensor_msgs/Image (mono8 or 8UC1; rgb8, bgr8, rgba8, bgra8 decoded to
// grey and counted; any other encoding, a 16-bit one included, is an error
// naming the bag, the topic and the message), imu is sensor_msgs/Imu, the
// optional ground truth geometry_msgs/TransformStamped, PoseStamped or
// PointStamped (position only: its orientation is taken as identity and
// log.txt says the rotation error means nothing). Times are the messages'
// header stamps; within a topic they must increase strictly in the bag's
// order (an unsorted topic is an error naming the message, as an unsorted
// data.csv is). A missing topic, or one of another type, is an error that
// lists the bag's topics. The bag has no calibration: OpenOptions gives
// Kalibr files or a sensor.yaml folder (calibration_dir).
//
// Opening reads every image message's header fields (the bag index has no
// sensor stamps; the pixels are not copied), so that sizes, depths and
// colour are checked before the run as for an ASL folder; an image's pixels
// are copied out only when the player decodes its frame. IMU and ground
// truth are read whole. Messages name themselves "<bag>:<topic>:<n>", n
// counting the topic's messages from 1 in bag order.
#pragma once

#include "crvios/host/dataset/sequence.hpp"

#include <cstddef>
#include <memory>
#include <string>

namespace crvios::bag {

/// Throws InputError (a file that is no bag, a missing or mistyped topic,
/// an unsorted topic, a wrong encoding, a non-finite IMU value ...).
std::unique_ptr<dataset::Sequence> open_bag(const std::string& path, const dataset::OpenOptions& options);

/// Makes dataset::open_sequence read bags (crvios and crvios_ros call it).
void register_bag_reader();

struct WriteOptions {
  dataset::BagTopics topics;
  /// Where the ground truth goes when topics.groundtruth is "".
  std::string default_groundtruth_topic = "/vicon/firefly_sbx/firefly_sbx";
  int cameras = 2;
  std::string frame_id_cam0 = "cam0";
  std::string frame_id_cam1 = "cam1";
  std::string frame_id_imu = "imu4";  ///< EuRoC's bags name the IMU frame imu4
};

struct WriteStats {
  size_t frames = 0;
  size_t imu_samples = 0;
  size_t groundtruth_poses = 0;
};

/// Writes the ASL folder `asl_root` as a bag in EuRoC's layout: each frame
/// as sensor_msgs/Image mono8 on cam0/cam1 (both stamped with the frame's
/// time), each IMU sample as sensor_msgs/Imu, the ground truth
/// (state_groundtruth_estimate0: body poses, where EuRoC's bags carry the
/// raw Vicon or Leica measurement) as geometry_msgs/TransformStamped
/// world->body; bag time = header stamp. Every frame and IMU sample of the
/// folder is written (EurocDataset read with no trimming: what crvios would
/// read from the folder, unpaired frames and frames outside the IMU's span
/// left out as it leaves them out). Throws InputError.
WriteStats write_bag_from_asl(const std::string& asl_root, const std::string& bag_path, const WriteOptions& options);

}  // namespace crvios::bag
