#include "crvios/host/sim/colored_noise.hpp"

#include <opencv2/core.hpp>

#include <cmath>

namespace crvios::sim {

std::vector<Eigen::Vector3d> colored_noise(size_t n, double rate_hz, const std::vector<SpectralBand>& bands, Rng& rng) {
  std::vector<Eigen::Vector3d> out(n, Eigen::Vector3d::Zero());
  if (n < 2 || bands.empty()) return out;
  const int N = cv::getOptimalDFTSize(static_cast<int>(n));
  const double df = rate_hz / N;
  for (int axis = 0; axis < 3; ++axis) {
    cv::Mat spectrum(1, N, CV_64FC2, cv::Scalar(0, 0));
    for (int k = 1; 2 * k < N; ++k) {
      const double f = k * df;
      double psd = 0;
      for (const SpectralBand& b : bands)
        if (f >= b.lo_hz && f < b.hi_hz) psd = b.psd[axis];
      const double a = rng.gaussian(), q = rng.gaussian();
      if (psd <= 0) continue;
      // x[t] = sum_k 2 Re(Z_k e^{i 2 pi k t / N}) = sum_k s (a cos - ... ):
      // variance s^2 = psd * df per bin.
      const double s = 0.5 * std::sqrt(psd * df);
      spectrum.at<cv::Vec2d>(0, k) = cv::Vec2d(s * a, -s * q);
      spectrum.at<cv::Vec2d>(0, N - k) = cv::Vec2d(s * a, s * q);
    }
    cv::Mat x;
    cv::dft(spectrum, x, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT);
    for (size_t t = 0; t < n; ++t) out[t][axis] = x.at<double>(0, static_cast<int>(t));
  }
  return out;
}

}  // namespace crvios::sim
