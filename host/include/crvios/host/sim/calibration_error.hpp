// Calibration as a user has it: the sensor.yaml files the simulator writes
// differ from the rig it rendered by errors of the size a good Kalibr
// calibration leaves (host/src/sim/README.md gives the sources), so an
// estimator cannot profit from a perfect calibration it would never have.
// The truth stays in the sequence's sim.json.
#pragma once

#include "crvios/host/calibration.hpp"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <vector>

namespace crvios::sim {

/// 1-sigma of each error, per axis / per parameter; 0 switches a part off.
struct CalibrationErrorOptions {
  double focal_px = 0.3;          ///< fx, fy of each camera
  double principal_px = 0.5;      ///< cx, cy
  /// RMS over the image of the pixel displacement the distortion error makes
  /// (the expected value; the coefficient errors follow the calibration's
  /// posterior shape, see distortion_error()).
  double distortion_px = 0.1;
  double rotation_deg = 0.1;      ///< cam0-IMU rotation, per axis
  double translation_mm = 1.5;    ///< cam0-IMU translation, per axis
  double baseline_mm = 0.3;       ///< cam0-cam1 translation, per axis
  double stereo_rotation_deg = 0.03;  ///< cam0-cam1 rotation, per axis
  /// Write each camera frame turned by the rotation its intrinsics' error
  /// amounts to, as a calibration that estimates the camera poses does
  /// (false: the rotation errors are drawn about the true frames, and a
  /// principal point error adds to them).
  bool absorb_ray_rotation = true;

  static CalibrationErrorOptions none();
};

/// The calibration the files claim: truth with the errors drawn from seed.
/// cam1 keeps the perturbed cam0-cam1 transform (so the stereo error is
/// baseline_mm / stereo_rotation_deg whatever the cam0-IMU error).
Calibration perturb_calibration(const Calibration& truth, const CalibrationErrorOptions& options, uint64_t seed);

/// A distortion-coefficient error drawn as a calibration leaves it: from
/// N(0, s^2 (J^T J / N)^-1), J the Jacobian of the pixel positions of N rays
/// (one per 16 px cell of the true image) with respect to the coefficients,
/// s = rms_px / sqrt(coefficients). So the displacement over the image is
/// rms_px RMS in expectation, and the coefficients err along the directions
/// the image constrains least (radtan k1 and k2 anti-correlated, about -0.96
/// for the EuRoC cameras) instead of independently: independent draws of
/// 0.002 on k1 and k2 moved the corners of the EuRoC image by 1-10 px, which
/// a calibration with 0.1-0.2 px residuals cannot leave. Empty for a camera
/// without distortion.
std::vector<double> distortion_error(const CameraCalibration& truth, double rms_px, uint64_t seed);

/// RMS and largest pixel displacement over the image (16 px cells) between
/// the true distortion of `truth` and `coefficients`, rays fixed.
struct DisplacementStats {
  double rms_px = 0, max_px = 0;
};
DisplacementStats distortion_displacement(const CameraCalibration& truth, const std::vector<double>& coefficients);

/// The differences written vs true, for sim.json.
nlohmann::json calibration_error_json(const Calibration& truth, const Calibration& written);

}  // namespace crvios::sim
