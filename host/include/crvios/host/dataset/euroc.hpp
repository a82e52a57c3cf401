// Reader of a EuRoC ASL dataset folder (the EuRoC MAV layout; crvios sim
// writes the same): mav0/cam0, mav0/cam1 (data.csv + data/*.png),
// mav0/imu0/data.csv, the sensor.yaml calibration files and the optional
// mav0/state_groundtruth_estimate0/data.csv. Kalibr's calibration files
// can replace the sensor.yaml files (OpenOptions::kalibr_camchain).
//
// sensor.yaml keys read: cameras T_BS (4x4 row-major `data`), rate_hz,
// resolution, camera_model (pinhole), intrinsics [fu, fv, cu, cv],
// distortion_model (radial-tangential | radtan | equidistant | none),
// distortion_coefficients; imu0 T_BS, rate_hz, gyroscope_/accelerometer_
// noise_density and random_walk, optional gravity_magnitude. The OpenCV
// "%YAML:1.0" first line is accepted; error lines are those of the file.
// Rotations in T_BS are re-orthonormalized as Calibration::euroc() does.
//
// The reader keeps only the CSV indexes in memory; images are decoded from
// disk when next() reaches their frame, so a sequence of any length streams
// in constant memory.
//
// Errors: input that makes the sequence meaningless (a missing folder or
// file, unsorted or duplicate timestamps, an unparsable or non-finite
// number, a wrong column count, an image whose size differs from the
// calibration) throws crvios::InputError naming the file, the line and what
// was expected. Damage that costs a frame but leaves the rest usable (a
// stereo frame whose partner is missing, a PNG listed but missing or
// unreadable) is a counted skip, each one logged in warnings() with
// file:line and the reason.
#pragma once

#include "crvios/host/calibration.hpp"

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace crvios::dataset {

/// One IMU sample, in the IMU frame i (EuRoC imu0: w_RS_S, a_RS_S).
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro_i = Eigen::Vector3d::Zero();   ///< rad/s
  Eigen::Vector3d accel_i = Eigen::Vector3d::Zero();  ///< m/s^2, specific force
};

/// One synchronized frame: one image per camera, all taken at t_ns.
struct Frame {
  int64_t t_ns = 0;                ///< cam0 timestamp
  size_t index = 0;                ///< position in the paired frame index (0 .. frame_count()-1)
  std::vector<cv::Mat> images;     ///< CV_8UC1, index = camera (0 = cam0)
  std::vector<std::string> paths;  ///< the PNG file of each image
};

/// One element of the time-ordered merged stream.
struct Event {
  enum class Kind { Imu, Frame };
  Kind kind = Kind::Imu;
  ImuSample imu;  ///< valid when kind == Imu
  Frame frame;    ///< valid when kind == Frame
};

struct OpenOptions {
  /// 2 = stereo (cam0 + cam1), 1 = mono (cam0 only; cam1 is not read).
  int cameras = 2;
  /// cam0 and cam1 timestamps closer than this form a stereo pair. EuRoC
  /// stamps both cameras identically; the tolerance admits writers that
  /// round differently. Must be below half the frame period.
  int64_t pair_tolerance_ns = 500;
  /// IMU samples more than this before the first frame are not streamed
  /// (they cannot inform any pose); < 0 keeps them all.
  double imu_lead_s = 1.0;
  /// IMU samples after the last frame are not streamed, except the first
  /// one at or after it (estimators that interpolate IMU at a frame time
  /// need one sample beyond it).
  bool trim_imu_after_last_frame = true;
  /// Kalibr's camchain-imucam.yaml (crvios/host/dataset/kalibr.hpp) instead
  /// of the cameras' sensor.yaml files. Its timeshift_cam_imu is applied:
  /// a frame's time is cam0's data.csv stamp + cam0's timeshift (t_imu =
  /// t_cam + shift), so frames, IMU and ground truth share the IMU clock and
  /// estimators get no further offset (crvios_calibration time_offset_ns 0).
  /// Stereo pairs are still formed on the data.csv stamps. The frame rate is
  /// the median frame interval of cam0/data.csv (Kalibr gives none).
  std::string kalibr_camchain;
  /// Kalibr's imu.yaml, with kalibr_camchain only: the IMU noise and rate,
  /// T_b_i identity. Without it they come from imu0/sensor.yaml (its T_BS
  /// kept as T_b_i, the cameras' T_b_c = T_b_i * inverse(T_cam_imu)); a
  /// dataset without that file is then an error.
  std::string kalibr_imu;
};

/// Counted skips; every one is also a line in warnings().
struct SkipCounts {
  size_t unpaired_frames = 0;    ///< a cam0 or cam1 entry without partner
  size_t unreadable_images = 0;  ///< PNG present but not decodable
  size_t missing_images = 0;     ///< PNG listed in data.csv but absent
  /// Frames before the first or after the last IMU sample: an estimator has
  /// no inertial data to propagate to them; not streamed.
  size_t frames_outside_imu = 0;
  /// IMU rows with a component no IMU measures (|w| > kMaxGyro or
  /// |a| > kMaxAccel): a corrupt row, not streamed.
  size_t imu_implausible = 0;
  /// IMU samples in runs that sit at an axis's largest magnitude (clipped at
  /// the sensor's range): streamed, warned about.
  size_t imu_saturated = 0;
  size_t imu_gaps = 0;  ///< intervals longer than 4 sample periods (warned about)
  /// PNGs in colour (or grey with alpha, or palette): decoded to grey.
  size_t colour_images = 0;
};

/// Beyond these an IMU row is not a measurement: MEMS gyros end at
/// 4000 deg/s (70 rad/s) and high-g accelerometers at a few hundred g.
inline constexpr double kMaxGyroRadPerS = 1000.0;
inline constexpr double kMaxAccelMPerS2 = 10000.0;

/// Only the calibration of a EuRoC folder (root or mav0): the sensor.yaml
/// files of cam0 (and cam1 when cameras == 2) and imu0; no data files are
/// needed. Throws InputError.
Calibration read_euroc_calibration(const std::string& root, int cameras = 2);

class EurocDataset {
 public:
  /// root = the folder that contains mav0/ (mav0 itself is accepted too).
  /// Reads the calibration and all CSV indexes, checks that every listed PNG
  /// exists and that its PNG header has the calibrated size. Throws
  /// InputError.
  static EurocDataset open(const std::string& root, const OpenOptions& options = {});

  EurocDataset(EurocDataset&&) noexcept;
  EurocDataset& operator=(EurocDataset&&) noexcept;
  ~EurocDataset();

  /// The mav0 folder.
  const std::string& mav0_path() const;

  /// Calibration from the sensor.yaml (or Kalibr) files: cameras.size() == options.cameras.
  const Calibration& calibration() const;

  /// mav0/state_groundtruth_estimate0/data.csv when that file exists.
  std::optional<std::string> groundtruth_path() const;

  /// Frames that will be streamed (paired, images present); frames found
  /// undecodable while streaming are skipped and counted on top.
  size_t frame_count() const;
  /// IMU samples that will be streamed (after trimming, see OpenOptions).
  size_t imu_count() const;
  /// IMU samples in imu0/data.csv.
  size_t imu_count_in_file() const;

  /// Time span of the streamed events (IMU and frames).
  int64_t start_ns() const;
  int64_t end_ns() const;
  double duration_s() const;

  /// cam0 rate_hz from its sensor.yaml (with Kalibr files: from cam0/data.csv).
  double camera_rate_hz() const;
  /// Frame timestamps of the stream, in order (no images loaded).
  const std::vector<int64_t>& frame_times_ns() const;

  /// Next event of the merged stream in time order; at equal time the IMU
  /// sample comes first. Loads a frame's PNGs when it is reached; a frame
  /// whose image cannot be decoded is skipped (counted, logged). Returns
  /// false at the end. Throws InputError on an image of the wrong size.
  bool next(Event& out);

  /// Like next(out), but with load_images false a frame event carries its
  /// index, time and paths and no decoded image (Frame::images empty), so a
  /// consumer that drops the frame never pays its PNG decode; load_images()
  /// decodes it later. A frame already found undecodable is skipped.
  bool next(Event& out, bool load_images);

  /// Decodes the images of `frame` (as given by next(out, false): index
  /// set). False when one cannot be decoded: counted and logged as next()
  /// does, the frame skipped from then on, and `error` (if given) says why.
  /// Throws InputError on an image of the wrong size. May run on another
  /// thread than next(): the two share only the skip bookkeeping, which is
  /// locked.
  bool load_images(Frame& frame, std::string* error = nullptr);

  /// Back to the start of the stream. Skips already counted are not counted
  /// again.
  void rewind();

  const SkipCounts& skips() const;
  /// Every counted skip, with file:line and the reason, plus notices such
  /// as frames outside the IMU time range.
  const std::vector<std::string>& warnings() const;

 private:
  struct Impl;
  explicit EurocDataset(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace crvios::dataset
