// The realistic IMU's extra spectrum (see imu_simulator.hpp): per band and
// axis, the one-sided PSD by which the residual of the real V1_01_easy IMU
// (imu0 of V1_01_micro, 145 s, against groundtruth/V1_01_easy.tum) exceeds
// that of a `crvios sim --clean` replay of the same ground truth (white
// noise + bias walk at the datasheet densities, through the same spline
// fit), as `crvios sim-compare` measured them (report.json, imu.*_psd).
// The lines near 90 Hz are the rotors (aliased), 10-25 Hz the frame's
// modes; below 2 Hz the vicon-derived motion and unmodelled IMU errors
// (scale, misalignment, g-sensitivity) that no white noise reproduces.
#include "crvios/host/sim/imu_simulator.hpp"

namespace crvios::sim {

namespace {

std::vector<SpectralBand> bands(std::initializer_list<std::pair<std::pair<double, double>, Eigen::Vector3d>> rows) {
  std::vector<SpectralBand> out;
  for (const auto& [range, psd] : rows) out.push_back({range.first, range.second, psd});
  return out;
}

}  // namespace

std::vector<SpectralBand> realistic_gyro_vibration() {
  // (rad/s)^2 / Hz
  return bands({
      {{0.2, 1}, {3.52e-07, 1.53e-06, 1.17e-06}},
      {{1, 2}, {0, 1.66e-09, 0}},
      {{2, 5}, {0, 0, 0}},
      {{5, 10}, {2.54e-08, 4.24e-07, 5.27e-07}},
      {{10, 15}, {1.94e-06, 1.4e-05, 1.3e-05}},
      {{15, 25}, {5.37e-06, 2.55e-05, 1.79e-05}},
      {{25, 40}, {1.22e-05, 1.72e-06, 3.89e-06}},
      {{40, 60}, {3.23e-07, 1.71e-06, 6.52e-07}},
      {{60, 80}, {4.2e-07, 5.75e-06, 1.47e-06}},
      {{80, 88}, {2.7e-06, 3.6e-05, 9.93e-06}},
      {{88, 95}, {5.37e-06, 9.89e-05, 2.83e-05}},
      {{95, 100.001}, {2.59e-06, 8.78e-05, 1.01e-05}},
  });
}

std::vector<SpectralBand> realistic_accel_vibration() {
  // (m/s^2)^2 / Hz
  return bands({
      {{0.2, 1}, {0.000899, 0.00069, 0.000836}},
      {{1, 2}, {0.000124, 5.14e-05, 7.69e-05}},
      {{2, 5}, {0, 0, 0}},
      {{5, 10}, {2.33e-05, 0, 0}},
      {{10, 15}, {0.0013, 0.000124, 0.000257}},
      {{15, 25}, {0.0041, 0.0011, 0.00095}},
      {{25, 40}, {0.00264, 0.00425, 0.00134}},
      {{40, 60}, {0.00335, 0.000686, 0.00158}},
      {{60, 80}, {0.00675, 0.00196, 0.00272}},
      {{80, 88}, {0.0216, 0.00584, 0.00947}},
      {{88, 95}, {0.0515, 0.00653, 0.0362}},
      {{95, 100.001}, {0.0656, 0.00461, 0.052}},
  });
}

}  // namespace crvios::sim
