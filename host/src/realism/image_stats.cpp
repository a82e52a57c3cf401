#include "crvios/host/realism/image_stats.hpp"

#include <opencv2/features2d.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>

namespace crvios::realism {

namespace {

std::vector<cv::Point2f> good_corners(const cv::Mat& image, const StatOptions& o) {
  std::vector<cv::Point2f> pts;
  cv::goodFeaturesToTrack(image, pts, o.klt_max_corners, 0.01, 10);
  return pts;
}

/// Tracks `from` from a to b, forward-backward checked; ok[k] cleared on loss.
void track(const cv::Mat& a, const cv::Mat& b, const std::vector<cv::Point2f>& from, std::vector<cv::Point2f>& to,
           std::vector<uchar>& ok, const StatOptions& o) {
  if (from.empty()) return;
  std::vector<uchar> fwd, bwd;
  std::vector<float> err;
  std::vector<cv::Point2f> back = from;
  to = from;
  const cv::Size win(21, 21);
  const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  cv::calcOpticalFlowPyrLK(a, b, from, to, fwd, err, win, 3, term, cv::OPTFLOW_USE_INITIAL_FLOW);
  cv::calcOpticalFlowPyrLK(b, a, to, back, bwd, err, win, 3, term, cv::OPTFLOW_USE_INITIAL_FLOW);
  for (size_t k = 0; k < from.size(); ++k) {
    const cv::Point2f d = back[k] - from[k];
    const bool inside = to[k].x >= 0 && to[k].y >= 0 && to[k].x < b.cols && to[k].y < b.rows;
    if (!fwd[k] || !bwd[k] || !inside || std::hypot(d.x, d.y) > o.klt_fb_max_px) ok[k] = 0;
  }
}

}  // namespace

std::vector<cv::Point2f> fast_corners(const cv::Mat& image, const StatOptions& o) {
  std::vector<cv::KeyPoint> kps;
  cv::FAST(image, kps, o.fast_threshold, true);
  std::vector<cv::Point2f> pts;
  pts.reserve(kps.size());
  for (const auto& k : kps) pts.push_back(k.pt);
  return pts;
}

double grid_coverage(const std::vector<cv::Point2f>& points, cv::Size size, const StatOptions& o) {
  std::vector<char> hit(static_cast<size_t>(o.grid_rows * o.grid_cols), 0);
  for (const auto& p : points) {
    const int c = std::clamp(static_cast<int>(p.x * o.grid_cols / size.width), 0, o.grid_cols - 1);
    const int r = std::clamp(static_cast<int>(p.y * o.grid_rows / size.height), 0, o.grid_rows - 1);
    hit[static_cast<size_t>(r * o.grid_cols + c)] = 1;
  }
  return static_cast<double>(std::count(hit.begin(), hit.end(), 1)) / static_cast<double>(hit.size());
}

void intensity_mean_std(const cv::Mat& image, double& mean, double& std_dev) {
  cv::Scalar m, s;
  cv::meanStdDev(image, m, s);
  mean = m[0];
  std_dev = s[0];
}

double noise_sigma(const cv::Mat& image) {
  const cv::Mat kernel = (cv::Mat_<float>(3, 3) << 1, -2, 1, -2, 4, -2, 1, -2, 1);
  cv::Mat response;
  cv::filter2D(image, response, CV_32F, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  const cv::Mat inner = cv::abs(response(cv::Rect(1, 1, image.cols - 2, image.rows - 2)));
  std::vector<float> v;
  v.reserve(inner.total());
  for (int r = 0; r < inner.rows; ++r) {
    const float* p = inner.ptr<float>(r);
    v.insert(v.end(), p, p + inner.cols);
  }
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return 1.4826 * static_cast<double>(*mid) / 6.0;
}

double laplacian_variance(const cv::Mat& image) {
  cv::Mat lap;
  cv::Laplacian(image, lap, CV_64F, 1);
  cv::Scalar m, s;
  cv::meanStdDev(lap, m, s);
  return s[0] * s[0];
}

double gradient_energy(const cv::Mat& image) {
  cv::Mat gx, gy;
  cv::Sobel(image, gx, CV_32F, 1, 0, 3);
  cv::Sobel(image, gy, CV_32F, 0, 1, 3);
  // The 3x3 Sobel gains 8 on a unit ramp: /64 per component.
  return (cv::mean(gx.mul(gx))[0] + cv::mean(gy.mul(gy))[0]) / 64.0;
}

std::vector<double> klt_survival(const std::vector<cv::Mat>& frames, const std::vector<int>& horizons, int stride,
                                 const StatOptions& o) {
  const int longest = horizons.empty() ? 0 : *std::max_element(horizons.begin(), horizons.end());
  std::vector<double> sum(horizons.size(), 0.0);
  int starts = 0;
  for (size_t s = 0; s + static_cast<size_t>(longest) < frames.size(); s += static_cast<size_t>(std::max(1, stride))) {
    std::vector<cv::Point2f> pts = good_corners(frames[s], o);
    if (pts.empty()) continue;
    std::vector<uchar> ok(pts.size(), 1);
    ++starts;
    for (int step = 1; step <= longest; ++step) {
      std::vector<cv::Point2f> next;
      track(frames[s + static_cast<size_t>(step) - 1], frames[s + static_cast<size_t>(step)], pts, next, ok, o);
      pts = next;
      const double alive = static_cast<double>(std::count(ok.begin(), ok.end(), 1)) / static_cast<double>(ok.size());
      for (size_t h = 0; h < horizons.size(); ++h)
        if (horizons[h] == step) sum[h] += alive;
    }
  }
  for (double& v : sum) v = starts > 0 ? v / starts : std::nan("");
  return sum;
}

int row_band(float y, int rows) {
  return std::clamp(static_cast<int>(y * static_cast<float>(kRowBands) / static_cast<float>(rows)), 0, kRowBands - 1);
}

BandCounts stereo_match_bands(const cv::Mat& left, const cv::Mat& right, const StatOptions& o,
                              const StereoGeometry* geometry) {
  BandCounts bands;
  const std::vector<cv::Point2f> pts = good_corners(left, o);
  if (pts.empty()) return bands;
  std::vector<cv::Point2f> to;
  std::vector<uchar> ok(pts.size(), 1);
  track(left, right, pts, to, ok, o);
  std::vector<cv::Point2f> n0, n1;
  if (geometry) {
    cv::undistortPoints(pts, n0, geometry->K0, geometry->D0);
    cv::undistortPoints(to, n1, geometry->K1, geometry->D1);
  }
  for (size_t k = 0; k < pts.size(); ++k) {
    const int band = row_band(pts[k].y, left.rows);
    bands.counts[band] += 1;
    if (!ok[k]) continue;
    bool match = false;
    if (geometry) {
      const cv::Vec3d line = geometry->E * cv::Vec3d(n0[k].x, n0[k].y, 1.0);
      const double d = std::abs(line[0] * n1[k].x + line[1] * n1[k].y + line[2]) / std::hypot(line[0], line[1]);
      match = d * geometry->K1(0, 0) <= 2.0;
    } else {
      match = std::abs(to[k].y - pts[k].y) <= 3.0f;
    }
    if (match) bands.matched[band] += 1;
  }
  return bands;
}

double stereo_match_rate(const cv::Mat& left, const cv::Mat& right, const StatOptions& o,
                         const StereoGeometry* geometry) {
  const BandCounts b = stereo_match_bands(left, right, o, geometry);
  double n = 0, m = 0;
  for (int k = 0; k < kRowBands; ++k) n += b.counts[k], m += b.matched[k];
  return n > 0 ? m / n : std::nan("");
}

}  // namespace crvios::realism
