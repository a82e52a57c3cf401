// sensor_msgs/Image to the estimators' 8-bit grey image: one place for the
// bag reader and the ROS node.
#pragma once

#include <sensor_msgs/Image.h>

#include <opencv2/core/mat.hpp>

#include <string>

namespace crvios::bag {

/// How an encoding maps to grey.
struct Encoding {
  int channels = 0;  ///< 0: not an 8-bit encoding crvios reads
  int to_grey = -1;  ///< cv::COLOR_* code, -1 for grey
  bool sixteen = false;
};

/// mono8/8UC1 grey; rgb8, bgr8/8UC3, rgba8, bgra8/8UC4 colour; mono16/16UC1 16-bit.
Encoding parse_encoding(const std::string& encoding);

/// What crvios reads, for messages.
inline constexpr const char* kEncodingsRead = "mono8/8UC1 (rgb8, bgr8, rgba8, bgra8 are decoded to grey)";

/// The image as CV_8UC1 (a copy), colour converted. Empty, with `error`,
/// when its encoding is not one crvios reads or its data is shorter than
/// its size says.
cv::Mat to_grey(const sensor_msgs::Image& msg, std::string& error);

}  // namespace crvios::bag
