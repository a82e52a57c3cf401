#include "crvios/host/dataset/euroc_writer.hpp"

#include "crvios/host/dataset/kalibr.hpp"
#include "crvios/host/error.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace crvios::dataset {

namespace fs = std::filesystem;

namespace {

// The shortest text that reads back as the same double (e.g. "0.1", not
// "0.10000000000000001"): exact round trip, and files a person can read.
// A non-finite value would only be refused by the reader later, far from
// the code that made it; refuse it here.
struct NonFinite {};

std::string shortest(double v) {
  if (!std::isfinite(v)) throw NonFinite{};
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, ec == std::errc() ? end : buf);
}

void append_number(std::string& row, double v) {
  row += ',';
  row += shortest(v);
}

template <class F>
void refusing_non_finite(const std::string& path, const std::string& what, F&& f) {
  try {
    f();
  } catch (const NonFinite&) {
    throw std::invalid_argument(path + ": refusing to write a non-finite value in " + what);
  }
}

std::string number_list(const std::vector<double>& values) {
  std::string out = "[";
  for (size_t k = 0; k < values.size(); ++k) out += (k ? ", " : "") + shortest(values[k]);
  return out + "]";
}

// Row r of a rigid transform, "a, b, c, d"; the last row exactly 0, 0, 0, 1.
std::string transform_row(const Eigen::Isometry3d& T, int r) {
  const Eigen::Matrix4d m = T.matrix();
  std::string out;
  for (int c = 0; c < 4; ++c) out += (c ? ", " : "") + shortest(r == 3 ? (c == 3 ? 1.0 : 0.0) : m(r, c));
  return out;
}

std::string transform_yaml(const Eigen::Isometry3d& T) {
  std::string out = "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 4; ++r) out += (r ? ",\n         " : "") + transform_row(T, r);
  return out + "]\n";
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw InputError::at(path, 0, "cannot write file");
}

const char* distortion_name(Distortion d) {
  switch (d) {
    case Distortion::Radtan:
      return "radial-tangential";
    case Distortion::Equidistant:
      return "equidistant";
    case Distortion::None:
      break;
  }
  return "none";
}

// A free-text comment as a YAML scalar that cannot break the file.
std::string yaml_text(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out + "\"";
}

std::string ns(int64_t t_ns) { return std::to_string(t_ns); }

// Kalibr's names, as its camchain files spell them.
const char* kalibr_distortion_name(Distortion d) { return d == Distortion::Radtan ? "radtan" : distortion_name(d); }

// Kalibr's matrix layout: one flow sequence per row.
std::string kalibr_rows(const Eigen::Isometry3d& T) {
  std::string out;
  for (int r = 0; r < 4; ++r) out += "  - [" + transform_row(T, r) + "]\n";
  return out;
}

}  // namespace

void write_kalibr_camchain(const std::string& path, const Calibration& calibration,
                           const std::vector<double>& timeshift_s) {
  std::ostringstream y;
  refusing_non_finite(path, "the camera chain", [&] {
    for (size_t k = 0; k < calibration.cameras.size(); ++k) {
      const CameraCalibration& cam = calibration.cameras[k];
      const Eigen::Isometry3d T_cam_imu = calibration.T_i_c(k).inverse();
      y << "cam" << k << ":\n  T_cam_imu:\n" << kalibr_rows(T_cam_imu);
      if (k > 0) y << "  T_cn_cnm1:\n" << kalibr_rows(T_cam_imu * calibration.T_i_c(k - 1));
      y << "  cam_overlaps: []\n"
        << "  camera_model: pinhole\n"
        << "  distortion_coeffs: " << number_list(cam.distortion_coefficients) << "\n"
        << "  distortion_model: " << kalibr_distortion_name(cam.distortion) << "\n"
        << "  intrinsics: " << number_list({cam.fx, cam.fy, cam.cx, cam.cy}) << "\n"
        << "  resolution: [" << cam.width << ", " << cam.height << "]\n"
        << "  rostopic: /cam" << k << "/image_raw\n"
        << "  timeshift_cam_imu: " << shortest(k < timeshift_s.size() ? timeshift_s[k] : 0.0) << "\n";
    }
  });
  write_text(path, y.str());
}

void write_kalibr_imu(const std::string& path, const ImuCalibration& imu) {
  std::ostringstream y;
  refusing_non_finite(path, "the IMU noise model", [&] {
    y << "#Accelerometers\n"
      << "accelerometer_noise_density: " << shortest(imu.accel_noise_density) << "  #Noise density (continuous-time)\n"
      << "accelerometer_random_walk: " << shortest(imu.accel_random_walk) << "  #Bias random walk\n\n"
      << "#Gyroscopes\n"
      << "gyroscope_noise_density: " << shortest(imu.gyro_noise_density) << "  #Noise density (continuous-time)\n"
      << "gyroscope_random_walk: " << shortest(imu.gyro_random_walk) << "  #Bias random walk\n\n"
      << "rostopic: /imu0  #the IMU ROS topic\n"
      << "update_rate: " << shortest(imu.rate_hz) << "  #Hz (for discretization of the values above)\n";
  });
  write_text(path, y.str());
}

std::string EurocLayout::cam_dir(int k) const { return (fs::path(mav0) / ("cam" + std::to_string(k))).string(); }
std::string EurocLayout::cam_data_dir(int k) const { return (fs::path(cam_dir(k)) / "data").string(); }
std::string EurocLayout::imu_dir() const { return (fs::path(mav0) / "imu0").string(); }
std::string EurocLayout::groundtruth_dir() const { return (fs::path(mav0) / "state_groundtruth_estimate0").string(); }

EurocLayout create_euroc_layout(const std::string& root, int cameras, bool groundtruth) {
  EurocLayout layout;
  layout.root = root;
  layout.mav0 = (fs::path(root) / "mav0").string();
  std::vector<std::string> dirs;
  for (int k = 0; k < cameras; ++k) dirs.push_back(layout.cam_data_dir(k));
  dirs.push_back(layout.imu_dir());
  if (groundtruth) dirs.push_back(layout.groundtruth_dir());
  for (const std::string& d : dirs) {
    std::error_code ec;
    fs::create_directories(d, ec);
    if (ec || !fs::is_directory(d)) throw InputError::at(d, 0, "cannot create folder: " + ec.message());
  }
  return layout;
}

void write_camera_yaml(const std::string& path, const CameraCalibration& cam, const std::string& comment) {
  std::ostringstream y;
  refusing_non_finite(path, "the calibration of " + cam.name, [&] {
    y << "%YAML:1.0\n"
      << "# General sensor definitions.\n"
      << "sensor_type: camera\n"
      << "comment: " << yaml_text(comment.empty() ? cam.name : comment) << "\n\n"
      << "# Sensor extrinsics wrt. the body-frame.\n"
      << transform_yaml(cam.T_b_c) << "\n"
      << "# Camera specific definitions.\n"
      << "rate_hz: " << shortest(cam.rate_hz) << "\n"
      << "resolution: [" << cam.width << ", " << cam.height << "]\n"
      << "camera_model: pinhole\n"
      << "intrinsics: " << number_list({cam.fx, cam.fy, cam.cx, cam.cy}) << " #fu, fv, cu, cv\n"
      << "distortion_model: " << distortion_name(cam.distortion) << "\n"
      << "distortion_coefficients: " << number_list(cam.distortion_coefficients) << "\n";
  });
  write_text(path, y.str());
}

void write_imu_yaml(const std::string& path, const ImuCalibration& imu, const std::string& comment) {
  std::ostringstream y;
  refusing_non_finite(path, "the IMU calibration", [&] {
    y << "%YAML:1.0\n"
      << "sensor_type: imu\n"
      << "comment: " << yaml_text(comment.empty() ? "imu0" : comment) << "\n\n"
      << "# Sensor extrinsics wrt. the body-frame.\n"
      << transform_yaml(imu.T_b_i) << "rate_hz: " << shortest(imu.rate_hz) << "\n\n"
      << "# inertial sensor noise model parameters (static)\n"
      << "gyroscope_noise_density: " << shortest(imu.gyro_noise_density) << "     # [ rad / s / sqrt(Hz) ]\n"
      << "gyroscope_random_walk: " << shortest(imu.gyro_random_walk) << "       # [ rad / s^2 / sqrt(Hz) ]\n"
      << "accelerometer_noise_density: " << shortest(imu.accel_noise_density) << "  # [ m / s^2 / sqrt(Hz) ]\n"
      << "accelerometer_random_walk: " << shortest(imu.accel_random_walk) << "    # [ m / s^3 / sqrt(Hz) ]\n";
    // Not a EuRoC key; written only when it carries information.
    if (imu.gravity_magnitude != ImuCalibration{}.gravity_magnitude)
      y << "gravity_magnitude: " << shortest(imu.gravity_magnitude) << "  # [ m / s^2 ]\n";
  });
  write_text(path, y.str());
}

void write_groundtruth_yaml(const std::string& path) {
  write_text(path,
             "%YAML:1.0\n"
             "# General sensor definitions.\n"
             "sensor_type: visual-inertial\n"
             "comment: ground truth pose, velocity and biases of the body (IMU) frame\n\n"
             "# Sensor extrinsics wrt. the body-frame.\n" +
                 transform_yaml(Eigen::Isometry3d::Identity()));
}

void write_calibration(const EurocLayout& layout, const Calibration& calibration, bool groundtruth) {
  write_text((fs::path(layout.mav0) / "body.yaml").string(), "%YAML:1.0\ncomment: crvios body frame (the IMU frame)\n");
  for (size_t k = 0; k < calibration.cameras.size(); ++k)
    write_camera_yaml((fs::path(layout.cam_dir(static_cast<int>(k))) / "sensor.yaml").string(), calibration.cameras[k]);
  write_imu_yaml((fs::path(layout.imu_dir()) / "sensor.yaml").string(), calibration.imu);
  if (groundtruth) write_groundtruth_yaml((fs::path(layout.groundtruth_dir()) / "sensor.yaml").string());
}

std::string euroc_image_filename(int64_t t_ns) { return ns(t_ns) + ".png"; }

// --- CSV files ---------------------------------------------------------------

CsvFile::CsvFile(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw InputError::at(path, 0, std::string("cannot open file for writing: ") + std::strerror(errno));
}

CsvFile::CsvFile(CsvFile&& o) noexcept : file_(o.file_), path_(std::move(o.path_)), rows_(o.rows_) {
  o.file_ = nullptr;
}

CsvFile& CsvFile::operator=(CsvFile&& o) noexcept {
  if (this != &o) {
    if (file_) std::fclose(file_);
    file_ = o.file_;
    path_ = std::move(o.path_);
    rows_ = o.rows_;
    o.file_ = nullptr;
  }
  return *this;
}

CsvFile::~CsvFile() {
  if (file_) std::fclose(file_);
}

void CsvFile::flush() {
  if (file_ && std::fflush(file_) != 0) throw InputError::at(path_, 0, "write failed");
}

void CsvFile::close() {
  if (!file_) return;
  const bool failed = std::ferror(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (failed || close_failed) throw InputError::at(path_, 0, "write failed");
}

void CsvFile::line(const char* text) {
  if (!file_) throw InputError::at(path_, 0, "file is closed");
  if (std::fputs(text, file_) < 0 || std::fputc('\n', file_) == EOF) throw InputError::at(path_, 0, "write failed");
}

CameraCsvWriter::CameraCsvWriter(const std::string& cam_dir)
    : CsvFile((fs::path(cam_dir) / "data.csv").string()), cam_dir_(cam_dir) {
  line("#timestamp [ns],filename");
}

void CameraCsvWriter::add(int64_t t_ns) {
  line((ns(t_ns) + "," + euroc_image_filename(t_ns)).c_str());
  ++rows_;
}

std::string CameraCsvWriter::image_path(int64_t t_ns) const {
  return (fs::path(cam_dir_) / "data" / euroc_image_filename(t_ns)).string();
}

void CameraCsvWriter::write_frame(int64_t t_ns, const cv::Mat& image) {
  const std::string png = image_path(t_ns);
  if (image.empty() || image.type() != CV_8UC1)
    throw InputError::at(png, 0, "expected a non-empty 8-bit single-channel image to write");
  bool ok = false;
  try {
    ok = cv::imwrite(png, image);
  } catch (const cv::Exception& e) {
    throw InputError::at(png, 0, std::string("cannot write image: ") + e.what());
  }
  if (!ok) throw InputError::at(png, 0, "cannot write image");
  add(t_ns);
}

ImuCsvWriter::ImuCsvWriter(const std::string& imu_dir) : CsvFile((fs::path(imu_dir) / "data.csv").string()) {
  line(
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]");
}

void ImuCsvWriter::add(const ImuSample& s) {
  std::string row = ns(s.t_ns);
  refusing_non_finite(path_, "IMU sample " + row, [&] {
    for (int k = 0; k < 3; ++k) append_number(row, s.gyro_i[k]);
    for (int k = 0; k < 3; ++k) append_number(row, s.accel_i[k]);
  });
  line(row.c_str());
  ++rows_;
}

GroundTruthCsvWriter::GroundTruthCsvWriter(const std::string& gt_dir)
    : CsvFile((fs::path(gt_dir) / "data.csv").string()) {
  line(
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
      "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
      "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]");
}

void GroundTruthCsvWriter::add(const GroundTruthSample& s) {
  const Eigen::Quaterniond& q = s.q_w_i;
  std::string row = ns(s.t_ns);
  const double values[16] = {
      s.p_w_i.x(),     s.p_w_i.y(),      s.p_w_i.z(),      q.w(),           q.x(),           q.y(),
      q.z(),           s.v_w_i.x(),      s.v_w_i.y(),      s.v_w_i.z(),     s.bias_gyro.x(), s.bias_gyro.y(),
      s.bias_gyro.z(), s.bias_accel.x(), s.bias_accel.y(), s.bias_accel.z()};
  refusing_non_finite(path_, "ground-truth sample " + row, [&] {
    for (double v : values) append_number(row, v);
  });
  line(row.c_str());
  ++rows_;
}

}  // namespace crvios::dataset
