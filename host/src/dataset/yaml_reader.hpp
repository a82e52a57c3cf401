// Reading calibration YAML (EuRoC sensor.yaml, Kalibr camchain / imu files)
// so that every error names the file, the line and the key path, and says
// what was expected.
#pragma once

#include "crvios/host/calibration.hpp"

#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <string>
#include <vector>

namespace crvios::dataset::detail {

/// The file as a YAML mapping. The OpenCV "%YAML:1.0" directive (which
/// yaml-cpp refuses) and a UTF-8 byte order mark are accepted. Throws
/// InputError with the file and line.
YAML::Node load_yaml_map(const std::string& path);
/// The same from the file's text; `path` names it in messages.
YAML::Node parse_yaml_map(std::string text, const std::string& path);

/// A mapping of a YAML file. Keys are reported with the path of the
/// mapping: "cam1.intrinsics" for the key intrinsics of child("cam1").
class YamlMap {
 public:
  /// key_line: the line of the key whose value `map` is (0 for the top level).
  YamlMap(std::string path, YAML::Node map, std::string prefix = "", long key_line = 0);

  bool has(const char* key) const { return static_cast<bool>(map_[key]); }
  /// The key path a message names: prefix + key.
  std::string key_path(const char* key) const { return prefix_ + key; }

  /// The value of key; missing: InputError naming the key and `expected`.
  YAML::Node node(const char* key, const std::string& expected) const;
  /// The mapping under key, its keys reported as "key.<child>".
  YamlMap child(const char* key, const std::string& expected) const;

  [[noreturn]] void fail(const YAML::Node& n, const char* key, const std::string& message) const;

  double scalar_number(const YAML::Node& n, const char* key, const std::string& expected) const;
  double number(const char* key, const std::string& expected) const;
  double positive(const char* key, const std::string& expected) const;
  double non_negative(const char* key, const std::string& expected) const;
  std::string text(const char* key, const std::string& expected) const;

  /// A sequence of numbers whose length is one of n_allowed.
  std::vector<double> numbers(const YAML::Node& n, const char* key, std::initializer_list<size_t> n_allowed,
                              const std::string& expected) const;
  std::vector<double> numbers(const char* key, std::initializer_list<size_t> n_allowed,
                              const std::string& expected) const;

  /// EuRoC form: {rows: 4, cols: 4, data: [16 numbers, row-major]}.
  Eigen::Isometry3d transform_rows_cols_data(const char* key) const;
  /// Kalibr form: 4 rows of 4 numbers ([[..], [..], [..], [..]] or a block sequence).
  Eigen::Isometry3d transform_rows(const char* key) const;

  /// Pinhole intrinsics, resolution and distortion (sensor.yaml and Kalibr
  /// share the keys except the coefficients': distortion_coefficients vs
  /// distortion_coeffs).
  void read_pinhole(CameraCalibration& cam, const char* coefficients_key) const;

  const std::string& path() const { return path_; }
  const YAML::Node& map() const { return map_; }

 private:
  long line_of(const YAML::Node& n) const { return n ? n.Mark().line + 1 : 0; }
  Eigen::Isometry3d rigid(const Eigen::Matrix4d& T, const YAML::Node& n, const char* key) const;

  std::string path_;
  YAML::Node map_;
  std::string prefix_;
  long key_line_ = 0;
};

/// The noise densities and random walks (same keys in sensor.yaml and Kalibr's imu.yaml).
void read_imu_noise(const YamlMap& r, ImuCalibration& imu);

}  // namespace crvios::dataset::detail
