// Stationary Gaussian noise of a prescribed spectrum, for the IMU's rotor
// vibration and unmodelled effects: the real EuRoC residual (measured minus
// ground-truth-derived IMU) carries 100-1000x the datasheet white noise,
// concentrated in lines near 20 and 90 Hz and a broad floor.
#pragma once

#include "crvios/host/sim/rng.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace crvios::sim {

/// One-sided power spectral density, constant over [lo_hz, hi_hz), per axis.
struct SpectralBand {
  double lo_hz = 0, hi_hz = 0;
  Eigen::Vector3d psd = Eigen::Vector3d::Zero();  ///< units^2 / Hz, per axis
};

/// n samples at rate_hz of three independent zero-mean Gaussian processes
/// whose spectra are the bands (0 outside them), by frequency-domain
/// synthesis over the whole length: Gaussian in-phase and quadrature
/// amplitudes of variance psd * df per frequency bin. Deterministic in rng.
std::vector<Eigen::Vector3d> colored_noise(size_t n, double rate_hz, const std::vector<SpectralBand>& bands, Rng& rng);

}  // namespace crvios::sim
