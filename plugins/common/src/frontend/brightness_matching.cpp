#include "brightness_matching.hpp"

#include <opencv2/imgproc.hpp>

namespace crvios::common {

namespace {

// Block size of the local means: an integer factor keeps cv::resize on its
// fast INTER_AREA path.
constexpr int kBlock = 32;

void block_means(const cv::Mat& img, int w, int h, cv::Mat& out) {
  cv::Mat m;
  cv::resize(img(cv::Rect(0, 0, w * kBlock, h * kBlock)), m, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  m.convertTo(m, CV_32F);
  // Widen the support to 5 blocks so that the disparity barely moves content
  // between the left and right block of the same place.
  cv::blur(m, out, cv::Size(5, 5), cv::Point(-1, -1), cv::BORDER_REPLICATE);
}

}  // namespace

void match_brightness(const cv::Mat& ref, const cv::Mat& src, cv::Mat& out, BrightnessWork& work) {
  const int w = src.cols / kBlock, h = src.rows / kBlock;
  if (w < 1 || h < 1 || ref.size() != src.size()) {
    src.copyTo(out);
    return;
  }
  block_means(ref, w, h, work.mean_ref);
  block_means(src, w, h, work.mean_src);
  cv::divide(work.mean_ref, cv::max(work.mean_src, 1.0), work.gain);
  // Keep the correction sane where a block is saturated or black.
  work.gain = cv::min(cv::max(work.gain, 0.5), 2.0);
  cv::resize(work.gain, work.gain_full, src.size(), 0, 0, cv::INTER_LINEAR);
  src.convertTo(work.src_f, CV_32F);
  cv::multiply(work.src_f, work.gain_full, work.src_f);
  work.src_f.convertTo(out, CV_8U);
}

}  // namespace crvios::common
