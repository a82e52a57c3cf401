#include "bag/image_convert.hpp"

#include <opencv2/imgproc.hpp>

namespace crvios::bag {

Encoding parse_encoding(const std::string& e) {
  if (e == "mono8" || e == "8UC1") return {1, -1, false};
  if (e == "rgb8") return {3, cv::COLOR_RGB2GRAY, false};
  if (e == "bgr8" || e == "8UC3") return {3, cv::COLOR_BGR2GRAY, false};
  if (e == "rgba8") return {4, cv::COLOR_RGBA2GRAY, false};
  if (e == "bgra8" || e == "8UC4") return {4, cv::COLOR_BGRA2GRAY, false};
  if (e == "mono16" || e == "16UC1") return {0, -1, true};
  return {};
}

cv::Mat to_grey(const sensor_msgs::Image& msg, std::string& error) {
  const Encoding enc = parse_encoding(msg.encoding);
  if (enc.channels == 0) {
    error = "encoding '" + msg.encoding + "': crvios reads " + kEncodingsRead;
    return {};
  }
  const size_t row = static_cast<size_t>(msg.width) * static_cast<size_t>(enc.channels);
  if (msg.height == 0 || msg.width == 0 || msg.step < row ||
      msg.data.size() < static_cast<size_t>(msg.step) * msg.height) {
    error = "has " + std::to_string(msg.data.size()) + " data bytes for " + std::to_string(msg.width) + "x" +
            std::to_string(msg.height) + " " + msg.encoding + " (step " + std::to_string(msg.step) + ")";
    return {};
  }
  // A view of the message's bytes; the result is a copy.
  const cv::Mat view(static_cast<int>(msg.height), static_cast<int>(msg.width), CV_8UC(enc.channels),
                     const_cast<uint8_t*>(msg.data.data()), msg.step);
  cv::Mat grey;
  if (enc.to_grey < 0) {
    grey = view.clone();
  } else {
    cv::cvtColor(view, grey, enc.to_grey);
  }
  return grey;
}

}  // namespace crvios::bag
