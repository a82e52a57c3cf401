#include "dataset/sensor_yaml.hpp"

#include "crvios/host/error.hpp"
#include "dataset/yaml_reader.hpp"

namespace crvios::dataset::detail {

namespace {

void expect_sensor_type(const YamlMap& r, const char* type) {
  if (!r.has("sensor_type")) return;
  const YAML::Node n = r.map()["sensor_type"];
  if (!n.IsScalar() || n.Scalar() != type)
    r.fail(n, "sensor_type", std::string("expected '") + type + "', found '" + (n.IsScalar() ? n.Scalar() : "?") + "'");
}

CameraCalibration camera_from(const YAML::Node& root, const std::string& path, const std::string& name) {
  try {
    const YamlMap r(path, root);
    expect_sensor_type(r, "camera");
    CameraCalibration cam;
    cam.name = name;
    cam.T_b_c = r.transform_rows_cols_data("T_BS");
    cam.rate_hz = r.positive("rate_hz", "the frame rate in Hz");
    r.read_pinhole(cam, "distortion_coefficients");
    return cam;
  } catch (const YAML::Exception& e) {
    throw InputError::at(path, e.mark.line + 1, "unexpected YAML structure: " + e.msg);
  }
}

ImuCalibration imu_from(const YAML::Node& root, const std::string& path) {
  try {
    const YamlMap r(path, root);
    expect_sensor_type(r, "imu");
    ImuCalibration imu;
    imu.T_b_i = r.transform_rows_cols_data("T_BS");
    imu.rate_hz = r.positive("rate_hz", "the sample rate in Hz");
    read_imu_noise(r, imu);
    if (r.has("gravity_magnitude")) imu.gravity_magnitude = r.positive("gravity_magnitude", "m/s^2");
    return imu;
  } catch (const YAML::Exception& e) {
    throw InputError::at(path, e.mark.line + 1, "unexpected YAML structure: " + e.msg);
  }
}

}  // namespace

CameraCalibration read_camera_yaml(const std::string& path, const std::string& name) {
  return camera_from(load_yaml_map(path), path, name);
}

ImuCalibration read_imu_yaml(const std::string& path) { return imu_from(load_yaml_map(path), path); }

CameraCalibration parse_camera_yaml(const std::string& text, const std::string& path, const std::string& name) {
  return camera_from(parse_yaml_map(text, path), path, name);
}

ImuCalibration parse_imu_yaml(const std::string& text, const std::string& path) {
  return imu_from(parse_yaml_map(text, path), path);
}

}  // namespace crvios::dataset::detail
