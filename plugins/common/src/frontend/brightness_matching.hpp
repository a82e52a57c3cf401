// Photometric matching of the right image to the left (private to the
// library). KLT assumes brightness constancy; the EuRoC cameras differ in
// exposure and vignetting by 10-15 grey levels, enough to make KLT lose most
// weak corners on repetitive texture (fabric, carpet) between the cameras.
#pragma once

#include <opencv2/core.hpp>

namespace crvios::common {

struct BrightnessWork {
  cv::Mat mean_ref, mean_src, gain, gain_full, src_f;
};

// out = src * g, g a smooth gain map (ratio of local means over ~80 px,
// much larger than the stereo disparity) that gives src the local mean
// brightness of ref. ref and src: CV_8UC1 of the same size.
void match_brightness(const cv::Mat& ref, const cv::Mat& src, cv::Mat& out, BrightnessWork& work);

}  // namespace crvios::common
