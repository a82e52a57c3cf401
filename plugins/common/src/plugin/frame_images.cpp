#include "crvios/common/plugin/frame_images.hpp"

namespace crvios::common::plugin {

cv::Mat wrap_gray8(const crvios_image& image) {
  // The ABI lends the buffer read-only; cv::Mat has no const view, and the
  // estimators only read it.
  return cv::Mat(static_cast<int>(image.height), static_cast<int>(image.width), CV_8UC1,
                 const_cast<uint8_t*>(image.data), image.stride_bytes);
}

std::string wrap_frame(const crvios_frame& frame, bool need_cam1, FrameImages& out) {
  const crvios_image* cam0 = nullptr;
  const crvios_image* cam1 = nullptr;
  for (uint32_t k = 0; k < frame.image_count; ++k) {
    if (frame.images[k].camera_index == 0) cam0 = &frame.images[k];
    if (frame.images[k].camera_index == 1) cam1 = &frame.images[k];
  }
  if (cam0 == nullptr || (need_cam1 && cam1 == nullptr))
    return std::string("a frame needs the images of camera 0") + (need_cam1 ? " and camera 1" : "");
  out.t_ns = frame.t_ns;
  out.cam0 = wrap_gray8(*cam0);
  out.cam1 = need_cam1 ? wrap_gray8(*cam1) : cv::Mat();
  return "";
}

}  // namespace crvios::common::plugin
