#include "dataset/sensor_yaml.hpp"

#include "crvios/host/error.hpp"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace crvios::dataset::detail {

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError::at(path, 0, "cannot open file for reading");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// yaml-cpp speaks YAML 1.2 and refuses OpenCV's "%YAML:1.0" directive. The
// line is blanked rather than removed so that yaml-cpp's line numbers stay
// those of the file.
YAML::Node load(std::string text, const std::string& path) {
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // UTF-8 byte order mark
  if (text.rfind("%YAML", 0) == 0) {
    const size_t eol = text.find('\n');
    text.replace(0, eol == std::string::npos ? text.size() : eol, "");
  }
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw InputError::at(path, 0, "expected a YAML mapping of sensor keys");
    return root;
  } catch (const YAML::Exception& e) {
    throw InputError::at(path, e.mark.line + 1, "YAML syntax error: " + e.msg);
  }
}

class Reader {
 public:
  Reader(std::string path, YAML::Node root) : path_(std::move(path)), root_(std::move(root)) {}

  bool has(const char* key) const { return static_cast<bool>(root_[key]); }

  YAML::Node node(const char* key, const char* expected) const {
    const YAML::Node n = root_[key];
    if (!n) throw InputError::at(path_, 0, std::string("missing key '") + key + "' (expected " + expected + ")");
    return n;
  }

  [[noreturn]] void fail(const YAML::Node& n, const char* key, const std::string& message) const {
    throw InputError::at(path_, n.Mark().line + 1, std::string("key '") + key + "': " + message);
  }

  double scalar_number(const YAML::Node& n, const char* key, const char* expected) const {
    if (!n.IsScalar()) fail(n, key, std::string("expected ") + expected);
    const std::string& s = n.Scalar();
    double value = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(value))
      fail(n, key, std::string("expected ") + expected + ", found '" + s + "'");
    return value;
  }

  double number(const char* key, const char* expected) const {
    return scalar_number(node(key, expected), key, expected);
  }

  double positive(const char* key, const char* expected) const {
    const YAML::Node n = node(key, expected);
    const double v = scalar_number(n, key, expected);
    if (!(v > 0)) fail(n, key, std::string("expected ") + expected + " > 0, found " + n.Scalar());
    return v;
  }

  double non_negative(const char* key, const char* expected) const {
    const YAML::Node n = node(key, expected);
    const double v = scalar_number(n, key, expected);
    if (v < 0) fail(n, key, std::string("expected ") + expected + " >= 0, found " + n.Scalar());
    return v;
  }

  std::string text(const char* key, const char* expected) const {
    const YAML::Node n = node(key, expected);
    if (!n.IsScalar()) fail(n, key, std::string("expected ") + expected);
    return n.Scalar();
  }

  // A sequence of numbers; n_allowed lists the accepted lengths.
  std::vector<double> numbers(const YAML::Node& n, const char* key, std::initializer_list<size_t> n_allowed,
                              const char* expected) const {
    if (!n.IsSequence()) fail(n, key, std::string("expected ") + expected);
    bool ok = false;
    for (size_t len : n_allowed) ok = ok || n.size() == len;
    if (!ok) fail(n, key, std::string("expected ") + expected + ", found " + std::to_string(n.size()) + " values");
    std::vector<double> out;
    for (const YAML::Node& item : n) out.push_back(scalar_number(item, key, expected));
    return out;
  }

  std::vector<double> numbers(const char* key, std::initializer_list<size_t> n_allowed, const char* expected) const {
    return numbers(node(key, expected), key, n_allowed, expected);
  }

  // T_BS: {cols: 4, rows: 4, data: [16 numbers, row-major]}, a rigid transform.
  Eigen::Isometry3d transform(const char* key) const {
    const char* expected = "{rows: 4, cols: 4, data: [16 numbers, row-major]}";
    const YAML::Node n = node(key, expected);
    if (!n.IsMap()) fail(n, key, std::string("expected ") + expected);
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
    if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
      fail(data, key, "last row must be [0, 0, 0, 1]");
    const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
    // Published extrinsics are rounded to ~1e-10; anything far from a
    // rotation is a wrong matrix, not rounding.
    if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0)
      fail(data, key, "the upper-left 3x3 block is not a rotation matrix");
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    // The same re-orthonormalization as Calibration::euroc(), so that the
    // published files and the built-in defaults give identical matrices.
    const Eigen::Quaterniond q(R);
    out.linear() = q.normalized().toRotationMatrix();
    out.translation() = T.block<3, 1>(0, 3);
    return out;
  }

  void expect_sensor_type(const char* type) const {
    if (!has("sensor_type")) return;
    const YAML::Node n = root_["sensor_type"];
    if (!n.IsScalar() || n.Scalar() != type)
      fail(n, "sensor_type", std::string("expected '") + type + "', found '" + (n.IsScalar() ? n.Scalar() : "?") + "'");
  }

  const std::string& path() const { return path_; }
  const YAML::Node& root() const { return root_; }

 private:
  std::string path_;
  YAML::Node root_;
};

}  // namespace

CameraCalibration read_camera_yaml(const std::string& path, const std::string& name) {
  return parse_camera_yaml(read_text(path), path, name);
}

ImuCalibration read_imu_yaml(const std::string& path) { return parse_imu_yaml(read_text(path), path); }

CameraCalibration parse_camera_yaml(const std::string& text, const std::string& path, const std::string& name) {
  try {
    const Reader r(path, load(text, path));
    r.expect_sensor_type("camera");
    CameraCalibration cam;
    cam.name = name;
    cam.T_b_c = r.transform("T_BS");
    cam.rate_hz = r.positive("rate_hz", "the frame rate in Hz");

    const YAML::Node res = r.node("resolution", "[width, height]");
    const std::vector<double> wh = r.numbers(res, "resolution", {2}, "[width, height] in pixels");
    for (double v : wh)
      if (!(v >= 1 && v <= 65535 && v == std::floor(v))) r.fail(res, "resolution", "expected positive integer pixels");
    cam.width = static_cast<int>(wh[0]);
    cam.height = static_cast<int>(wh[1]);

    const std::string model = r.text("camera_model", "pinhole");
    if (model != "pinhole")
      r.fail(r.node("camera_model", "pinhole"), "camera_model", "only 'pinhole' is supported, found '" + model + "'");
    const YAML::Node intr = r.node("intrinsics", "[fu, fv, cu, cv]");
    const std::vector<double> k = r.numbers(intr, "intrinsics", {4}, "[fu, fv, cu, cv]");
    if (!(k[0] > 0 && k[1] > 0)) r.fail(intr, "intrinsics", "focal lengths fu, fv must be > 0");
    cam.fx = k[0];
    cam.fy = k[1];
    cam.cx = k[2];
    cam.cy = k[3];

    const char* models = "radial-tangential, equidistant or none";
    const std::string dist = r.text("distortion_model", models);
    if (dist == "radial-tangential" || dist == "radtan") {
      cam.distortion = Distortion::Radtan;
      cam.distortion_coefficients = r.numbers("distortion_coefficients", {4, 5}, "[k1, k2, p1, p2] or [k1, k2, p1, p2, k3]");
    } else if (dist == "equidistant") {
      cam.distortion = Distortion::Equidistant;
      cam.distortion_coefficients = r.numbers("distortion_coefficients", {4}, "[k1, k2, k3, k4]");
    } else if (dist == "none") {
      cam.distortion = Distortion::None;
      if (r.has("distortion_coefficients"))
        cam.distortion_coefficients = r.numbers("distortion_coefficients", {0}, "[] for distortion_model none");
    } else {
      r.fail(r.node("distortion_model", models), "distortion_model",
             std::string("expected ") + models + ", found '" + dist + "'");
    }
    return cam;
  } catch (const YAML::Exception& e) {
    throw InputError::at(path, e.mark.line + 1, "unexpected YAML structure: " + e.msg);
  }
}

ImuCalibration parse_imu_yaml(const std::string& text, const std::string& path) {
  try {
    const Reader r(path, load(text, path));
    r.expect_sensor_type("imu");
    ImuCalibration imu;
    imu.T_b_i = r.transform("T_BS");
    imu.rate_hz = r.positive("rate_hz", "the sample rate in Hz");
    imu.gyro_noise_density = r.non_negative("gyroscope_noise_density", "rad/s/sqrt(Hz)");
    imu.gyro_random_walk = r.non_negative("gyroscope_random_walk", "rad/s^2/sqrt(Hz)");
    imu.accel_noise_density = r.non_negative("accelerometer_noise_density", "m/s^2/sqrt(Hz)");
    imu.accel_random_walk = r.non_negative("accelerometer_random_walk", "m/s^3/sqrt(Hz)");
    if (r.has("gravity_magnitude")) imu.gravity_magnitude = r.positive("gravity_magnitude", "m/s^2");
    return imu;
  } catch (const YAML::Exception& e) {
    throw InputError::at(path, e.mark.line + 1, "unexpected YAML structure: " + e.msg);
  }
}

}  // namespace crvios::dataset::detail
