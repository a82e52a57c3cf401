// Writers of the EuRoC ASL layout, for programs that make datasets (crvios
// sim). What they write, EurocDataset reads back, and so do the usual tools
// that read EuRoC (Kalibr-style sensor.yaml with the %YAML:1.0 directive,
// "#timestamp [ns],..." CSV headers, PNG names "<t_ns>.png").
//
// Numbers are written as the shortest text that reads back as the same
// double (std::to_chars), so a double read back is the double written.
#pragma once

#include "crvios/host/calibration.hpp"
#include "crvios/host/dataset/euroc.hpp"

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <cstdio>
#include <string>

namespace crvios::dataset {

/// Paths of a EuRoC folder. root contains mav0/.
struct EurocLayout {
  std::string root;
  std::string mav0;  ///< root/mav0
  std::string cam_dir(int k) const;       ///< mav0/cam<k>
  std::string cam_data_dir(int k) const;  ///< mav0/cam<k>/data
  std::string imu_dir() const;            ///< mav0/imu0
  std::string groundtruth_dir() const;    ///< mav0/state_groundtruth_estimate0
};

/// Creates root/mav0/cam<k>/data for k < cameras, imu0/ and (when asked)
/// state_groundtruth_estimate0/. Existing folders are kept. Throws
/// InputError when a folder cannot be made.
EurocLayout create_euroc_layout(const std::string& root, int cameras = 2, bool groundtruth = true);

/// sensor.yaml of a camera (T_BS = cam.T_b_c, rate, resolution, pinhole
/// intrinsics, distortion model and coefficients).
void write_camera_yaml(const std::string& path, const CameraCalibration& cam, const std::string& comment = "");
/// sensor.yaml of the IMU (T_BS = imu.T_b_i, rate, noise densities, random
/// walks; gravity_magnitude only when it is not the default 9.81).
void write_imu_yaml(const std::string& path, const ImuCalibration& imu, const std::string& comment = "");
/// sensor.yaml of state_groundtruth_estimate0 (identity T_BS, as EuRoC).
void write_groundtruth_yaml(const std::string& path);
/// All sensor.yaml files of a calibration, plus mav0/body.yaml.
void write_calibration(const EurocLayout& layout, const Calibration& calibration, bool groundtruth = true);

/// "<t_ns>.png", the EuRoC image name.
std::string euroc_image_filename(int64_t t_ns);

/// Base of the CSV writers: a file opened for writing, closed by close() or
/// the destructor; rows are buffered and flushed by flush()/close().
class CsvFile {
 public:
  CsvFile() = default;
  explicit CsvFile(const std::string& path);
  CsvFile(CsvFile&&) noexcept;
  CsvFile& operator=(CsvFile&&) noexcept;
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  ~CsvFile();
  const std::string& path() const { return path_; }
  size_t rows() const { return rows_; }
  void flush();
  /// Throws InputError when a write failed.
  void close();

 protected:
  void line(const char* text);
  std::FILE* file_ = nullptr;
  std::string path_;
  size_t rows_ = 0;
};

/// mav0/cam<k>/data.csv: "#timestamp [ns],filename".
class CameraCsvWriter : public CsvFile {
 public:
  CameraCsvWriter() = default;
  /// cam_dir = mav0/cam<k>; writes cam_dir/data.csv.
  explicit CameraCsvWriter(const std::string& cam_dir);
  /// Adds the row of t_ns (file "<t_ns>.png").
  void add(int64_t t_ns);
  /// Writes image (CV_8UC1) as cam_dir/data/<t_ns>.png and adds its row.
  void write_frame(int64_t t_ns, const cv::Mat& image);
  /// cam_dir/data/<t_ns>.png
  std::string image_path(int64_t t_ns) const;

 private:
  std::string cam_dir_;
};

/// mav0/imu0/data.csv: ns, w xyz [rad/s], a xyz [m/s^2].
class ImuCsvWriter : public CsvFile {
 public:
  ImuCsvWriter() = default;
  /// imu_dir = mav0/imu0; writes imu_dir/data.csv.
  explicit ImuCsvWriter(const std::string& imu_dir);
  void add(const ImuSample& sample);
};

/// One row of state_groundtruth_estimate0/data.csv: body (IMU) pose in the
/// world frame, velocity, gyro and accel biases.
struct GroundTruthSample {
  int64_t t_ns = 0;
  Eigen::Vector3d p_w_i = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_w_i = Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_gyro = Eigen::Vector3d::Zero();   ///< rad/s
  Eigen::Vector3d bias_accel = Eigen::Vector3d::Zero();  ///< m/s^2
};

/// state_groundtruth_estimate0/data.csv in the EuRoC ASL columns: ns,
/// p xyz, q w x y z, v xyz, bw xyz, ba xyz.
class GroundTruthCsvWriter : public CsvFile {
 public:
  GroundTruthCsvWriter() = default;
  /// gt_dir = mav0/state_groundtruth_estimate0; writes gt_dir/data.csv.
  explicit GroundTruthCsvWriter(const std::string& gt_dir);
  void add(const GroundTruthSample& sample);
};

}  // namespace crvios::dataset
