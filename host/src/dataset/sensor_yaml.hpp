// The EuRoC (Kalibr-style) sensor.yaml files of cameras and the IMU.
#pragma once

#include "crvios/host/calibration.hpp"

#include <string>

namespace crvios::dataset::detail {

/// Reads a camera sensor.yaml. Throws InputError with file:line and the key.
CameraCalibration read_camera_yaml(const std::string& path, const std::string& name);

/// Reads an IMU sensor.yaml. Throws InputError with file:line and the key.
ImuCalibration read_imu_yaml(const std::string& path);

/// The same from the file's text (the fuzz harnesses); `path` names it in
/// messages.
CameraCalibration parse_camera_yaml(const std::string& text, const std::string& path, const std::string& name);
ImuCalibration parse_imu_yaml(const std::string& text, const std::string& path);

}  // namespace crvios::dataset::detail
