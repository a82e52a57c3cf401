// The IMU's unmodelled content, in frequency bands: residual = measured IMU
// minus the IMU derived from the (spline-smoothed) ground truth, its power
// per band from a Welch periodogram. The same pipeline runs on the real
// EuRoC IMU against its Vicon ground truth and on a simulated IMU against
// the simulator's ground truth, so the two spectra are comparable.
#pragma once

#include "crvios/host/calibration.hpp"
#include "crvios/host/dataset/euroc.hpp"

#include <Eigen/Core>

#include <string>
#include <utility>
#include <vector>

namespace crvios::realism {

/// [lo, hi) Hz.
using Band = std::pair<double, double>;
/// 0-5, 5-25, 25-100 Hz: motion + bias drift, rotor harmonics' low end,
/// rotor vibration.
std::vector<Band> default_bands();
/// 0.2-1-2-5-10-15-25-40-60-80-88-95-100 Hz.
std::vector<Band> fine_bands();

/// Power (signal units^2) of x, sampled at rate_hz, in each band: a Welch
/// estimate (Hann window, `segment` samples, half overlap, each segment's
/// mean removed, so a constant bias carries no power). Sum over bands
/// covering (0, rate/2] = the variance of x.
std::vector<double> band_powers(const std::vector<double>& x, double rate_hz, const std::vector<Band>& bands,
                                int segment = 512);

struct ImuBandPowers {
  std::vector<Band> bands;
  std::vector<double> gyro, accel;  ///< summed over the three axes
  /// Finer bands (fine_bands()) and the mean PSD (units^2/Hz) in each, per
  /// axis: the shape the simulator's vibration model is calibrated to.
  std::vector<Band> fine;
  std::vector<Eigen::Vector3d> gyro_psd, accel_psd;
  size_t samples = 0;               ///< residual samples used
  int segment = 0;                  ///< Welch segment length used
};

/// Residual band powers of IMU samples against ground truth (ASL csv or
/// TUM, body frame = the IMU's body frame), over the part of the IMU that
/// lies inside the ground truth with `margin_s` cut at each end. The
/// segment is halved (down to 128) until two overlapping segments fit;
/// throws InputError when even those do not.
ImuBandPowers imu_residual_bands(const std::vector<dataset::ImuSample>& imu, const ImuCalibration& calibration,
                                 const std::string& groundtruth_path, double margin_s = 1.0, int segment = 512);

}  // namespace crvios::realism
