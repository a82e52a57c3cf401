// Image statistics that say how hard a sequence is for a feature-based VIO
// front end, computed identically on real and simulated frames so that the
// simulator can be judged against real recordings (`crvios sim-compare`).
#pragma once

#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>

#include <cstddef>
#include <vector>

namespace crvios::realism {

struct StatOptions {
  int fast_threshold = 20;  ///< FAST-9 intensity threshold (grey levels), non-max suppressed
  int grid_rows = 8, grid_cols = 12;
  int klt_max_corners = 300;
  double klt_fb_max_px = 1.0;  ///< forward-backward error above which a track is lost
};

/// FAST corners of an 8-bit image.
std::vector<cv::Point2f> fast_corners(const cv::Mat& image, const StatOptions& o);
/// Fraction of the grid_rows x grid_cols cells that hold at least one point.
double grid_coverage(const std::vector<cv::Point2f>& points, cv::Size size, const StatOptions& o);
/// Mean and standard deviation of the grey levels.
void intensity_mean_std(const cv::Mat& image, double& mean, double& std_dev);
/// Additive noise sigma (grey levels), robust to texture: the median of the
/// absolute response to Immerkaer's mask [1 -2 1; -2 4 -2; 1 -2 1] (which
/// cancels planar intensity and gains 6 on white noise), times 1.4826 / 6.
double noise_sigma(const cv::Mat& image);
/// Variance of the 3x3 Laplacian (a focus / blur measure).
double laplacian_variance(const cv::Mat& image);
/// Mean squared 3x3 Sobel gradient magnitude / 64 (grey levels^2 per pixel^2).
double gradient_energy(const cv::Mat& image);

/// Fraction of corners detected in a frame still tracked (pyramidal KLT,
/// frame to frame, forward-backward checked) after h frames, for every h in
/// horizons, averaged over start frames every `stride` frames.
std::vector<double> klt_survival(const std::vector<cv::Mat>& frames, const std::vector<int>& horizons, int stride,
                                 const StatOptions& o);

/// Two calibrated radtan cameras: intrinsics and E = [t]x R of x1 = R x0 + t.
struct StereoGeometry {
  cv::Matx33d K0, K1, E;
  std::vector<double> D0, D1;
};

/// Fraction of left-image corners that KLT finds in the right image with a
/// forward-backward error below klt_fb_max_px and, with geometry, within
/// 2 px of the epipolar line (undistorted; EuRoC's images are not
/// rectified); without, on the row band |dy| <= 3 px.
double stereo_match_rate(const cv::Mat& left, const cv::Mat& right, const StatOptions& o,
                         const StereoGeometry* geometry = nullptr);

/// Image rows in kRowBands equal horizontal bands, top first: where in the
/// image the corners lie (the real rooms' floor carries most of them) and
/// where stereo matching fails.
constexpr int kRowBands = 4;
struct BandCounts {
  double counts[kRowBands] = {0, 0, 0, 0};
  double matched[kRowBands] = {0, 0, 0, 0};  ///< stereo: of counts, those matched
};
int row_band(float y, int rows);
/// The stereo match of stereo_match_rate, counted per row band of the left corner.
BandCounts stereo_match_bands(const cv::Mat& left, const cv::Mat& right, const StatOptions& o,
                              const StereoGeometry* geometry = nullptr);

}  // namespace crvios::realism
