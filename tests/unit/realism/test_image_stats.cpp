// The realism statistics on images whose answer is known by construction.
#include <doctest/doctest.h>

#include "crvios/host/realism/image_stats.hpp"
#include "crvios/host/sim/rng.hpp"

#include <opencv2/imgproc.hpp>

using namespace crvios::realism;

namespace {

cv::Mat gaussian_noise_image(int rows, int cols, double mean, double sigma, uint64_t seed) {
  crvios::sim::Rng rng(seed);
  cv::Mat m(rows, cols, CV_8U);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m.at<uint8_t>(r, c) = cv::saturate_cast<uint8_t>(mean + sigma * rng.gaussian());
  return m;
}

/// Dark image with bright squares of `side` px whose corners are FAST
/// corners. Slightly blurred, as a lens would: on a binary image every
/// pixel near a corner has the same FAST score and non-max suppression,
/// which keeps strict maxima only, keeps none.
cv::Mat squares(int rows, int cols, const std::vector<cv::Point>& at, int side) {
  cv::Mat m(rows, cols, CV_8U, cv::Scalar(40));
  for (const auto& p : at) cv::rectangle(m, cv::Rect(p.x, p.y, side, side), cv::Scalar(220), cv::FILLED);
  cv::GaussianBlur(m, m, cv::Size(5, 5), 0.8);
  return m;
}

}  // namespace

TEST_CASE("intensity mean and std of a two-level image") {
  cv::Mat m(10, 10, CV_8U, cv::Scalar(100));
  m(cv::Rect(0, 0, 5, 10)).setTo(200);
  double mean = 0, sd = 0;
  intensity_mean_std(m, mean, sd);
  CHECK(mean == doctest::Approx(150));
  CHECK(sd == doctest::Approx(50));
}

TEST_CASE("noise_sigma recovers additive Gaussian noise, also on top of a ramp and edges") {
  for (double sigma : {2.0, 5.0}) {
    CAPTURE(sigma);
    cv::Mat flat = gaussian_noise_image(240, 320, 120, sigma, 7);
    CHECK(noise_sigma(flat) == doctest::Approx(sigma).epsilon(0.06));
    // A ramp and a few sharp edges: the mask cancels the ramp, the median
    // ignores the edges.
    cv::Mat textured(240, 320, CV_32F);
    for (int r = 0; r < 240; ++r)
      for (int c = 0; c < 320; ++c) textured.at<float>(r, c) = 60.0f + 0.3f * c + ((c / 40) % 2 ? 50.0f : 0.0f);
    cv::Mat noise(240, 320, CV_32F);
    crvios::sim::Rng rng(11);
    for (int r = 0; r < 240; ++r)
      for (int c = 0; c < 320; ++c) noise.at<float>(r, c) = static_cast<float>(sigma * rng.gaussian());
    cv::Mat with_noise;
    cv::Mat(textured + noise).convertTo(with_noise, CV_8U);
    CHECK(noise_sigma(with_noise) == doctest::Approx(sigma).epsilon(0.12));
  }
  CHECK(noise_sigma(cv::Mat(50, 50, CV_8U, cv::Scalar(77))) == 0.0);
}

TEST_CASE("Laplacian variance: zero on a ramp, grows with noise, drops with blur") {
  cv::Mat ramp(64, 64, CV_8U);
  for (int r = 0; r < 64; ++r)
    for (int c = 0; c < 64; ++c) ramp.at<uint8_t>(r, c) = static_cast<uint8_t>(2 * c);
  // The 3x3 Laplacian of a linear ramp is 0 away from the border.
  CHECK(laplacian_variance(ramp(cv::Rect(2, 2, 60, 60)).clone()) < 1.0);
  const cv::Mat noisy = gaussian_noise_image(128, 128, 128, 10, 3);
  cv::Mat blurred;
  cv::GaussianBlur(noisy, blurred, cv::Size(0, 0), 1.5);
  // White noise of variance s^2 through the kernel [0 1 0; 1 -4 1; 0 1 0]: 20 s^2.
  CHECK(laplacian_variance(noisy) == doctest::Approx(2000).epsilon(0.1));
  CHECK(laplacian_variance(blurred) < 0.1 * laplacian_variance(noisy));
}

TEST_CASE("gradient energy of a ramp is its slope squared") {
  // Slope 1 over 250 columns: the two reflected border columns (gradient
  // 0) weigh 2/250.
  cv::Mat ramp(64, 250, CV_8U);
  for (int r = 0; r < 64; ++r)
    for (int c = 0; c < 250; ++c) ramp.at<uint8_t>(r, c) = static_cast<uint8_t>(c);
  CHECK(gradient_energy(ramp) == doctest::Approx(248.0 / 250.0).epsilon(0.002));
}

TEST_CASE("FAST corners and grid coverage on squares at known places") {
  StatOptions o;
  o.grid_rows = 2;
  o.grid_cols = 2;
  // Two squares in the top-left quadrant, one in the bottom-right: 2 of
  // the 4 cells hold corners.
  const cv::Mat m = squares(200, 200, {{20, 20}, {60, 30}, {140, 140}}, 20);
  const auto pts = fast_corners(m, o);
  CHECK(pts.size() >= 12);  // 4 corners per square, at least
  CHECK(pts.size() <= 36);
  CHECK(grid_coverage(pts, m.size(), o) == doctest::Approx(0.5));
  CHECK(fast_corners(cv::Mat(100, 100, CV_8U, cv::Scalar(90)), o).empty());
  CHECK(grid_coverage({}, m.size(), o) == 0.0);
}

TEST_CASE("KLT survival: a static textured sequence keeps its tracks, noise alone does not") {
  const cv::Mat scene = squares(240, 320, {{30, 30}, {100, 40}, {200, 60}, {60, 150}, {180, 160}, {260, 120}}, 24);
  std::vector<cv::Mat> still(12, scene);
  StatOptions o;
  const auto s = klt_survival(still, {1, 5, 10}, 5, o);
  REQUIRE(s.size() == 3);
  CHECK(s[0] == doctest::Approx(1.0));
  CHECK(s[2] == doctest::Approx(1.0));
  // Fresh noise every frame: nothing is trackable.
  std::vector<cv::Mat> noise;
  for (uint64_t k = 0; k < 12; ++k) noise.push_back(gaussian_noise_image(240, 320, 128, 40, 100 + k));
  const auto n = klt_survival(noise, {1, 5, 10}, 5, o);
  CHECK(n[0] < 0.3);
  CHECK(n[2] < 0.05);
}

TEST_CASE("stereo match rate: a shifted copy matches, an unrelated image does not") {
  const cv::Mat left = squares(240, 320, {{60, 30}, {120, 40}, {200, 60}, {80, 150}, {180, 160}, {250, 120}}, 24);
  cv::Mat right;
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, -12, 0, 1, 0);  // disparity 12 px
  cv::warpAffine(left, right, shift, left.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(40));
  StatOptions o;
  CHECK(stereo_match_rate(left, right, o) > 0.9);
  const cv::Mat other = squares(240, 320, {{10, 200}, {290, 10}}, 24);
  CHECK(stereo_match_rate(left, other, o) < 0.2);
}

TEST_CASE("stereo match by row band: an occluded bottom quarter loses its matches, the rest keeps them") {
  // Squares in every quarter of the rows (240 rows: bands of 60).
  const cv::Mat left = squares(240, 320, {{60, 15}, {200, 20}, {90, 75}, {230, 80}, {50, 122}, {190, 125}, {80, 205}, {220, 208}}, 24);
  cv::Mat right;
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, -10, 0, 1, 0);
  cv::warpAffine(left, right, shift, left.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(40));
  right(cv::Rect(0, 195, 320, 45)).setTo(cv::Scalar(40));  // hidden: something plain near the lens
  StatOptions o;
  const BandCounts b = stereo_match_bands(left, right, o);
  for (int k = 0; k < kRowBands; ++k) REQUIRE(b.counts[k] > 0);
  for (int k = 0; k < 3; ++k) CHECK_MESSAGE(b.matched[k] / b.counts[k] > 0.9, "band " << k << ": " << b.matched[k] << " of " << b.counts[k]);
  CHECK(b.matched[3] / b.counts[3] < 0.2);
  double n = 0, m = 0;
  for (int k = 0; k < kRowBands; ++k) n += b.counts[k], m += b.matched[k];
  CHECK(stereo_match_rate(left, right, o) == doctest::Approx(m / n));
  CHECK(row_band(0.0f, 240) == 0);
  CHECK(row_band(59.9f, 240) == 0);
  CHECK(row_band(60.0f, 240) == 1);
  CHECK(row_band(239.9f, 240) == 3);
}
