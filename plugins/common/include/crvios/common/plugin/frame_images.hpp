// The images of one ABI frame wrapped as cv::Mat without copying: they are
// borrowed for the duration of add_frame, so whatever keeps them must copy.
#pragma once

#include <crvios/types.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

namespace crvios::common::plugin {

struct FrameImages {
  int64_t t_ns = 0;
  cv::Mat cam0;
  cv::Mat cam1;  ///< empty unless the estimator uses camera 1
};

/// A GRAY8 ABI image (format and size checked by the SDK) as a CV_8UC1 view.
cv::Mat wrap_gray8(const crvios_image& image);

/// Finds camera 0 and, when `need_cam1`, camera 1 among the frame's images
/// (in any order; other cameras are ignored). Returns "" on success, else
/// what is missing.
std::string wrap_frame(const crvios_frame& frame, bool need_cam1, FrameImages& out);

}  // namespace crvios::common::plugin
