#include "crvios/host/realism/imu_bands.hpp"

#include "crvios/host/error.hpp"
#include "crvios/host/sim/ground_truth_input.hpp"
#include "crvios/host/sim/imu_simulator.hpp"

#include <opencv2/core.hpp>

#include <cmath>
#include <iterator>

namespace crvios::realism {

std::vector<Band> default_bands() { return {{0.0, 5.0}, {5.0, 25.0}, {25.0, 100.0 + 1e-9}}; }

std::vector<Band> fine_bands() {
  const double edges[] = {0.2, 1, 2, 5, 10, 15, 25, 40, 60, 80, 88, 95, 100 + 1e-9};
  std::vector<Band> b;
  for (size_t k = 0; k + 1 < std::size(edges); ++k) b.emplace_back(edges[k], edges[k + 1]);
  return b;
}

std::vector<double> band_powers(const std::vector<double>& x, double rate_hz, const std::vector<Band>& bands,
                                int segment) {
  std::vector<double> out(bands.size(), 0.0);
  const auto n = static_cast<size_t>(segment);
  if (x.size() < n) return out;
  std::vector<double> window(n);
  double w2 = 0;
  for (size_t k = 0; k < n; ++k) {
    window[k] = 0.5 - 0.5 * std::cos(2.0 * M_PI * static_cast<double>(k) / static_cast<double>(n));
    w2 += window[k] * window[k];
  }
  std::vector<double> psd(n / 2 + 1, 0.0);
  int segments = 0;
  cv::Mat in(1, segment, CV_64F), spectrum;
  for (size_t s = 0; s + n <= x.size(); s += n / 2, ++segments) {
    double mean = 0;
    for (size_t k = 0; k < n; ++k) mean += x[s + k];
    mean /= static_cast<double>(n);
    for (size_t k = 0; k < n; ++k) in.at<double>(0, static_cast<int>(k)) = (x[s + k] - mean) * window[k];
    cv::dft(in, spectrum, cv::DFT_COMPLEX_OUTPUT);
    for (size_t k = 0; k <= n / 2; ++k) {
      const cv::Vec2d c = spectrum.at<cv::Vec2d>(0, static_cast<int>(k));
      // One-sided: the bins other than DC and Nyquist carry their mirror.
      const double fold = (k == 0 || k == n / 2) ? 1.0 : 2.0;
      psd[k] += fold * (c[0] * c[0] + c[1] * c[1]) / (rate_hz * w2);
    }
  }
  const double df = rate_hz / static_cast<double>(n);
  for (size_t k = 0; k <= n / 2; ++k) {
    const double f = static_cast<double>(k) * df;
    for (size_t b = 0; b < bands.size(); ++b)
      if (f >= bands[b].first && f < bands[b].second) out[b] += psd[k] / segments * df;
  }
  return out;
}

ImuBandPowers imu_residual_bands(const std::vector<dataset::ImuSample>& imu, const ImuCalibration& calibration,
                                 const std::string& groundtruth_path, double margin_s, int segment) {
  const sim::GroundTruthInput gt = sim::read_ground_truth_input(groundtruth_path);
  const core::Trajectory trajectory = sim::fit_ground_truth(gt);
  const int64_t origin = gt.t_ns.front();
  const double lo = trajectory.t_begin() + margin_s, hi = trajectory.t_end() - margin_s;
  std::vector<std::vector<double>> residual(6);
  for (const dataset::ImuSample& s : imu) {
    const double t = static_cast<double>(s.t_ns - origin) * 1e-9;
    if (t < lo || t > hi) continue;
    Eigen::Vector3d gyro, accel;
    sim::ideal_imu(trajectory.state(t), calibration, gyro, accel);
    for (int a = 0; a < 3; ++a) {
      residual[static_cast<size_t>(a)].push_back(s.gyro_i[a] - gyro[a]);
      residual[static_cast<size_t>(3 + a)].push_back(s.accel_i[a] - accel[a]);
    }
  }
  ImuBandPowers out;
  out.bands = default_bands();
  out.samples = residual[0].size();
  // A short clip (a few seconds) gets shorter segments rather than none.
  while (segment > 128 && out.samples < static_cast<size_t>(3 * segment / 2)) segment /= 2;
  out.segment = segment;
  if (out.samples < static_cast<size_t>(3 * segment / 2))
    throw InputError(groundtruth_path + ": only " + std::to_string(out.samples) +
                     " IMU samples inside the ground truth; the band powers need " +
                     std::to_string(3 * segment / 2));
  out.gyro.assign(out.bands.size(), 0.0);
  out.accel.assign(out.bands.size(), 0.0);
  out.fine = fine_bands();
  out.gyro_psd.assign(out.fine.size(), Eigen::Vector3d::Zero());
  out.accel_psd.assign(out.fine.size(), Eigen::Vector3d::Zero());
  for (size_t a = 0; a < 6; ++a) {
    const std::vector<double> p = band_powers(residual[a], calibration.rate_hz, out.bands, segment);
    for (size_t b = 0; b < p.size(); ++b) (a < 3 ? out.gyro : out.accel)[b] += p[b];
    const std::vector<double> fine = band_powers(residual[a], calibration.rate_hz, out.fine, segment);
    for (size_t b = 0; b < fine.size(); ++b)
      (a < 3 ? out.gyro_psd : out.accel_psd)[b][static_cast<int>(a % 3)] =
          fine[b] / (out.fine[b].second - out.fine[b].first);
  }
  return out;
}

}  // namespace crvios::realism
