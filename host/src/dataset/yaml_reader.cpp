#include "dataset/yaml_reader.hpp"

#include "crvios/host/error.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace crvios::dataset::detail {

YAML::Node load_yaml_map(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError::at(path, 0, "cannot open file for reading");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse_yaml_map(buffer.str(), path);
}

YAML::Node parse_yaml_map(std::string text, const std::string& path) {
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);
  // Blanked rather than removed, so that yaml-cpp's line numbers stay those
  // of the file.
  if (text.rfind("%YAML", 0) == 0) {
    const size_t eol = text.find('\n');
    text.replace(0, eol == std::string::npos ? text.size() : eol, "");
  }
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw InputError::at(path, 0, "expected a YAML mapping of calibration keys");
    return root;
  } catch (const YAML::Exception& e) {
    throw InputError::at(path, e.mark.line + 1, "YAML syntax error: " + e.msg);
  }
}

YamlMap::YamlMap(std::string path, YAML::Node map, std::string prefix, long key_line)
    : path_(std::move(path)), map_(std::move(map)), prefix_(std::move(prefix)), key_line_(key_line) {}

YAML::Node YamlMap::node(const char* key, const std::string& expected) const {
  const YAML::Node n = map_[key];
  if (!n) {
    // A missing key of a nested mapping is named at its parent key's line;
    // one of the top level has no line worth naming.
    throw InputError::at(path_, key_line_, "missing key '" + key_path(key) + "' (expected " + expected + ")");
  }
  return n;
}

YamlMap YamlMap::child(const char* key, const std::string& expected) const {
  const YAML::Node n = node(key, expected);
  if (!n.IsMap()) fail(n, key, "expected " + expected);
  long line = line_of(n);
  for (const auto& item : map_)
    if (item.first.IsScalar() && item.first.Scalar() == key) line = item.first.Mark().line + 1;
  return YamlMap(path_, n, key_path(key) + ".", line);
}

void YamlMap::fail(const YAML::Node& n, const char* key, const std::string& message) const {
  throw InputError::at(path_, line_of(n), "key '" + key_path(key) + "': " + message);
}

double YamlMap::scalar_number(const YAML::Node& n, const char* key, const std::string& expected) const {
  if (!n.IsScalar()) fail(n, key, "expected " + expected);
  const std::string& s = n.Scalar();
  double value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(value))
    fail(n, key, "expected " + expected + ", found '" + s + "'");
  return value;
}

double YamlMap::number(const char* key, const std::string& expected) const {
  return scalar_number(node(key, expected), key, expected);
}

double YamlMap::positive(const char* key, const std::string& expected) const {
  const YAML::Node n = node(key, expected);
  const double v = scalar_number(n, key, expected);
  if (!(v > 0)) fail(n, key, "expected " + expected + " > 0, found " + n.Scalar());
  return v;
}

double YamlMap::non_negative(const char* key, const std::string& expected) const {
  const YAML::Node n = node(key, expected);
  const double v = scalar_number(n, key, expected);
  if (v < 0) fail(n, key, "expected " + expected + " >= 0, found " + n.Scalar());
  return v;
}

std::string YamlMap::text(const char* key, const std::string& expected) const {
  const YAML::Node n = node(key, expected);
  if (!n.IsScalar()) fail(n, key, "expected " + expected);
  return n.Scalar();
}

std::vector<double> YamlMap::numbers(const YAML::Node& n, const char* key, std::initializer_list<size_t> n_allowed,
                                     const std::string& expected) const {
  if (!n.IsSequence()) fail(n, key, "expected " + expected);
  bool ok = false;
  for (size_t len : n_allowed) ok = ok || n.size() == len;
  if (!ok) fail(n, key, "expected " + expected + ", found " + std::to_string(n.size()) + " values");
  std::vector<double> out;
  for (const YAML::Node& item : n) out.push_back(scalar_number(item, key, expected));
  return out;
}

std::vector<double> YamlMap::numbers(const char* key, std::initializer_list<size_t> n_allowed,
                                     const std::string& expected) const {
  return numbers(node(key, expected), key, n_allowed, expected);
}

Eigen::Isometry3d YamlMap::rigid(const Eigen::Matrix4d& T, const YAML::Node& n, const char* key) const {
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) fail(n, key, "last row must be [0, 0, 0, 1]");
  const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
  // Published extrinsics are rounded to ~1e-10; anything far from a
  // rotation is a wrong matrix, not rounding.
  const double orthogonality = (R * R.transpose() - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-4 || R.determinant() < 0)
    fail(n, key,
         "the upper-left 3x3 block is not a rotation matrix (|R R^T - I| = " + std::to_string(orthogonality) +
             ", det " + std::to_string(R.determinant()) + ")");
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  // The same re-orthonormalization as Calibration::euroc(), so that the
  // published files and the built-in defaults give identical matrices.
  const Eigen::Quaterniond q(R);
  out.linear() = q.normalized().toRotationMatrix();
  out.translation() = T.block<3, 1>(0, 3);
  return out;
}

Eigen::Isometry3d YamlMap::transform_rows_cols_data(const char* key) const {
  const std::string expected = "{rows: 4, cols: 4, data: [16 numbers, row-major]}";
  const YAML::Node n = node(key, expected);
  if (!n.IsMap()) fail(n, key, "expected " + expected);
  for (const char* dim : {"rows", "cols"}) {
    const YAML::Node d = n[dim];
    if (d && scalar_number(d, key, "rows: 4, cols: 4") != 4.0)
      fail(d, key, std::string(dim) + " must be 4, found " + d.Scalar());
  }
  const YAML::Node data = n["data"];
  if (!data) fail(n, key, "missing 'data' (expected 16 numbers, row-major)");
  const std::vector<double> m = numbers(data, key, {16}, "16 numbers, row-major 4x4");
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = m[static_cast<size_t>(4 * r + c)];
  return rigid(T, data, key);
}

Eigen::Isometry3d YamlMap::transform_rows(const char* key) const {
  const std::string expected = "a 4x4 matrix: 4 rows of 4 numbers";
  const YAML::Node n = node(key, expected);
  if (!n.IsSequence() || n.size() != 4)
    fail(n, key, "expected " + expected + (n.IsSequence() ? ", found " + std::to_string(n.size()) + " rows" : ""));
  Eigen::Matrix4d T;
  for (size_t r = 0; r < 4; ++r) {
    const std::vector<double> row = numbers(n[r], key, {4}, "4 numbers in row " + std::to_string(r + 1) + " of 4");
    for (size_t c = 0; c < 4; ++c) T(static_cast<int>(r), static_cast<int>(c)) = row[c];
  }
  return rigid(T, n, key);
}

void YamlMap::read_pinhole(CameraCalibration& cam, const char* coefficients_key) const {
  const YAML::Node res = node("resolution", "[width, height]");
  const std::vector<double> wh = numbers(res, "resolution", {2}, "[width, height] in pixels");
  for (double v : wh)
    if (!(v >= 1 && v <= 65535 && v == std::floor(v))) fail(res, "resolution", "expected positive integer pixels");
  cam.width = static_cast<int>(wh[0]);
  cam.height = static_cast<int>(wh[1]);

  const std::string model = text("camera_model", "pinhole");
  if (model != "pinhole")
    fail(node("camera_model", "pinhole"), "camera_model",
         "only 'pinhole' is supported, found '" + model + "'");
  const YAML::Node intr = node("intrinsics", "[fu, fv, cu, cv]");
  const std::vector<double> k = numbers(intr, "intrinsics", {4}, "[fu, fv, cu, cv]");
  if (!(k[0] > 0 && k[1] > 0)) fail(intr, "intrinsics", "focal lengths fu, fv must be > 0");
  cam.fx = k[0];
  cam.fy = k[1];
  cam.cx = k[2];
  cam.cy = k[3];

  const std::string models = "radial-tangential (radtan), equidistant or none";
  const std::string dist = text("distortion_model", models);
  if (dist == "radial-tangential" || dist == "radtan") {
    cam.distortion = Distortion::Radtan;
    cam.distortion_coefficients = numbers(coefficients_key, {4, 5}, "[k1, k2, p1, p2] or [k1, k2, p1, p2, k3]");
  } else if (dist == "equidistant") {
    cam.distortion = Distortion::Equidistant;
    cam.distortion_coefficients = numbers(coefficients_key, {4}, "[k1, k2, k3, k4]");
  } else if (dist == "none") {
    cam.distortion = Distortion::None;
    cam.distortion_coefficients.clear();
    if (has(coefficients_key)) numbers(coefficients_key, {0}, "[] for distortion_model none");
  } else {
    fail(node("distortion_model", models), "distortion_model", "expected " + models + ", found '" + dist + "'");
  }
}

void read_imu_noise(const YamlMap& r, ImuCalibration& imu) {
  imu.gyro_noise_density = r.non_negative("gyroscope_noise_density", "rad/s/sqrt(Hz)");
  imu.gyro_random_walk = r.non_negative("gyroscope_random_walk", "rad/s^2/sqrt(Hz)");
  imu.accel_noise_density = r.non_negative("accelerometer_noise_density", "m/s^2/sqrt(Hz)");
  imu.accel_random_walk = r.non_negative("accelerometer_random_walk", "m/s^3/sqrt(Hz)");
}

}  // namespace crvios::dataset::detail
