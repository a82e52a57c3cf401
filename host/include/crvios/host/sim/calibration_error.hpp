// Calibration as a user has it: the sensor.yaml files the simulator writes
// differ from the rig it rendered by errors of the size a good Kalibr
// calibration leaves (host/src/sim/README.md gives the sources), so an
// estimator cannot profit from a perfect calibration it would never have.
// The truth stays in the sequence's sim.json.
#pragma once

#include "crvios/host/calibration.hpp"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>

namespace crvios::sim {

/// 1-sigma of each error, per axis / per parameter; 0 switches a part off.
struct CalibrationErrorOptions {
  double focal_px = 0.3;          ///< fx, fy of each camera
  double principal_px = 0.5;      ///< cx, cy
  double distortion = 0.002;      ///< radial k1, k2 (tangential: a tenth of it)
  double rotation_deg = 0.1;      ///< cam0-IMU rotation, per axis
  double translation_mm = 1.5;    ///< cam0-IMU translation, per axis
  double baseline_mm = 0.3;       ///< cam0-cam1 translation, per axis
  double stereo_rotation_deg = 0.03;  ///< cam0-cam1 rotation, per axis

  static CalibrationErrorOptions none();
};

/// The calibration the files claim: truth with the errors drawn from seed.
/// cam1 keeps the perturbed cam0-cam1 transform (so the stereo error is
/// baseline_mm / stereo_rotation_deg whatever the cam0-IMU error).
Calibration perturb_calibration(const Calibration& truth, const CalibrationErrorOptions& options, uint64_t seed);

/// The differences written vs true, for sim.json.
nlohmann::json calibration_error_json(const Calibration& truth, const Calibration& written);

}  // namespace crvios::sim
