// The leading fields of a serialized sensor_msgs/Image (std_msgs/Header,
// height, width, encoding): what the bag reader checks of every image before
// a run without copying its pixels.
#pragma once

#include <ros/message_traits.h>
#include <ros/serialization.h>
#include <ros/time.h>

#include <cstdint>
#include <string>

namespace crvios::bag {

struct ImageHead {
  uint64_t stamp_ns = 0;
  uint32_t height = 0;
  uint32_t width = 0;
  std::string encoding;
};

}  // namespace crvios::bag

namespace ros {
namespace message_traits {
// "*": MessageInstance::instantiate accepts it for a connection of any type;
// the reader checks the topic's type (sensor_msgs/Image) itself.
template <>
struct MD5Sum<crvios::bag::ImageHead> {
  static const char* value() { return "*"; }
  static const char* value(const crvios::bag::ImageHead&) { return value(); }
};
template <>
struct DataType<crvios::bag::ImageHead> {
  static const char* value() { return "*"; }
  static const char* value(const crvios::bag::ImageHead&) { return value(); }
};
template <>
struct Definition<crvios::bag::ImageHead> {
  static const char* value() { return ""; }
  static const char* value(const crvios::bag::ImageHead&) { return value(); }
};
}  // namespace message_traits

namespace serialization {
template <>
struct Serializer<crvios::bag::ImageHead> {
  // Reads only: the rest of the message (is_bigendian, step, data) is left
  // in the buffer.
  template <typename Stream>
  static void read(Stream& stream, crvios::bag::ImageHead& m) {
    uint32_t seq = 0;
    ros::Time stamp;
    std::string frame_id;
    stream.next(seq);
    stream.next(stamp);
    stream.next(frame_id);
    stream.next(m.height);
    stream.next(m.width);
    stream.next(m.encoding);
    m.stamp_ns = stamp.toNSec();
  }
};
}  // namespace serialization
}  // namespace ros
