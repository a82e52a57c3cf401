// Synthetic images with known motion for the tracker tests.
#pragma once

#include <crvios/core/camera/camera_model.hpp>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace crvios::test {

// Many overlapping grey rectangles (corner-rich at several sizes), slightly
// blurred so that bilinear resampling is accurate to a few hundredths of a
// pixel and KLT can reach sub-pixel precision.
inline cv::Mat make_texture(int width, int height, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat img(height, width, CV_8U, cv::Scalar(128));
  const int n = width * height / 350;
  for (int i = 0; i < n; ++i) {
    const int w = rng.uniform(3, 32), h = rng.uniform(3, 32);
    const int x = rng.uniform(-w, width), y = rng.uniform(-h, height);
    cv::rectangle(img, cv::Rect(x, y, w, h), cv::Scalar(rng.uniform(10, 246)), cv::FILLED);
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.2);
  return img;
}

// The view of `texture` whose content is shifted by `shift` pixels:
// view(u) = texture(u + origin - shift).
inline cv::Mat shifted_view(const cv::Mat& texture, cv::Size size, const Eigen::Vector2d& origin,
                            const Eigen::Vector2d& shift) {
  const cv::Matx23d M(1, 0, origin.x() - shift.x(), 0, 1, origin.y() - shift.y());
  cv::Mat out;
  cv::warpAffine(texture, out, M, size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT_101);
  return out;
}

inline crvios::core::CameraModel synthetic_pinhole() {
  return crvios::core::CameraModel(752, 480, 450.0, 450.0, 375.5, 239.5, crvios::core::DistortionModel::None,
                                     {});
}

}  // namespace crvios::test
