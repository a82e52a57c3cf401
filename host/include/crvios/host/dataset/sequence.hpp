// A stereo-inertial sequence as the player streams it, whatever file format
// it came from (an ASL folder: EurocDataset; a ROS 1 bag: crvios/ros/bag).
// A format reader reads its indexes (camera stamps, IMU samples, where each
// image lies) and hands them over as SequenceParts with an ImageStore; the
// rules that make the stream (stereo pairing, the checks of every image's
// size and depth that can be had before a run, implausible and saturated IMU
// samples, frames outside the IMU's span, trimming, gaps, deferred decoding)
// are applied here, once for every format, with the same counts and the same
// messages (each naming the format's source and position: file:line, or
// bag:topic:message).
#pragma once

#include "crvios/host/calibration.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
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
  std::vector<std::string> paths;  ///< where each image lies (a PNG file; bag:topic:message)
};

/// One element of the time-ordered merged stream.
struct Event {
  enum class Kind { Imu, Frame };
  Kind kind = Kind::Imu;
  ImuSample imu;  ///< valid when kind == Imu
  Frame frame;    ///< valid when kind == Frame
};

/// Topics of a ROS 1 bag; EuRoC's names by default (profile dataset.topics).
struct BagTopics {
  std::string cam0 = "/cam0/image_raw";
  std::string cam1 = "/cam1/image_raw";
  std::string imu = "/imu0";
  /// "" = the first of /leica/position and /vicon/firefly_sbx/firefly_sbx
  /// the bag holds (none: no ground truth).
  std::string groundtruth;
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
  /// a frame's time is cam0's stamp + cam0's timeshift (t_imu = t_cam +
  /// shift), so frames, IMU and ground truth share the IMU clock and
  /// estimators get no further offset (crvios_calibration time_offset_ns 0).
  /// Stereo pairs are still formed on the recorded stamps. The frame rate is
  /// the median frame interval of cam0's stamps (Kalibr gives none).
  std::string kalibr_camchain;
  /// Kalibr's imu.yaml, with kalibr_camchain only: the IMU noise and rate,
  /// T_b_i identity. Without it they come from imu0/sensor.yaml (its T_BS
  /// kept as T_b_i, the cameras' T_b_c = T_b_i * inverse(T_cam_imu)); a
  /// dataset without that file is then an error.
  std::string kalibr_imu;
  /// A EuRoC folder (holding mav0/, or mav0 itself, or the folder of
  /// cam0/, cam1/, imu0/) whose sensor.yaml files calibrate the sequence
  /// instead of its own; the way to calibrate a bag, which has none. With
  /// kalibr_camchain and no kalibr_imu it gives imu0/sensor.yaml.
  std::string calibration_dir;
  /// Bags only: which topics hold what.
  BagTopics topics;
};

/// Counted skips; every one is also a line in warnings().
struct SkipCounts {
  size_t unpaired_frames = 0;    ///< a cam0 or cam1 entry without partner
  size_t unreadable_images = 0;  ///< image present but not decodable
  size_t missing_images = 0;     ///< image listed but absent
  /// Frames before the first or after the last IMU sample: an estimator has
  /// no inertial data to propagate to them; not streamed.
  size_t frames_outside_imu = 0;
  /// IMU samples with a component no IMU measures (|w| > kMaxGyro or
  /// |a| > kMaxAccel): a corrupt sample, not streamed.
  size_t imu_implausible = 0;
  /// IMU samples in runs that sit at an axis's largest magnitude (clipped at
  /// the sensor's range): streamed, warned about.
  size_t imu_saturated = 0;
  size_t imu_gaps = 0;  ///< intervals longer than 4 sample periods (warned about)
  /// Images in colour (PNG colour, grey with alpha or palette; bag encodings
  /// rgb8, bgr8, rgba8, bgra8): decoded to grey.
  size_t colour_images = 0;
};

/// Beyond these an IMU sample is not a measurement: MEMS gyros end at
/// 4000 deg/s (70 rad/s) and high-g accelerometers at a few hundred g.
inline constexpr double kMaxGyroRadPerS = 1000.0;
inline constexpr double kMaxAccelMPerS2 = 10000.0;

/// A ground-truth body pose held in memory (a bag's ground truth topic).
struct GroundTruthPose {
  int64_t t_ns = 0;
  Eigen::Vector3d p_w_i = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();
};

/// What can be known of an image before decoding it.
struct ImageHeader {
  int width = 0;
  int height = 0;
  /// Empty for 8-bit; else what it is ("16-bit PNG", "encoding mono16"):
  /// an error, the estimators take 8-bit grey images.
  std::string not_8bit;
  /// Empty for grey; else what it is ("PNG colour type 2"): decoded to grey, counted.
  std::string colour;
};

/// Where a format keeps its images. handle = CameraIndexEntry::handle.
class ImageStore {
 public:
  virtual ~ImageStore() = default;
  /// Before the run, for every listed image: false = absent (a counted skip).
  virtual bool exists(size_t camera, size_t handle) = 0;
  /// Before the run: the header when the format has it cheaply; nullopt =
  /// checked only when decoded.
  virtual std::optional<ImageHeader> header(size_t camera, size_t handle) = 0;
  /// Decodes to CV_8UC1 (colour to grey: counted from header()). Empty,
  /// with `reason` ("cannot be decoded (...)") and `exists`, when it cannot
  /// be. Throws InputError for an image no frame of this sequence can
  /// be (a wrong depth found only now). May run on the player's estimator
  /// thread while the reader thread streams: a store that reads a shared
  /// file locks itself.
  virtual cv::Mat decode(size_t camera, size_t handle, std::string& reason, bool& exists) = 0;
};

/// One listed image of a camera, in stamp order.
struct CameraIndexEntry {
  int64_t t_ns = 0;
  long position = 0;   ///< line of data.csv, message number of the topic: for messages
  std::string image;   ///< what Frame::paths shows (the PNG file; bag:topic:message)
  size_t handle = 0;   ///< the ImageStore's key
};

/// A camera's index, strictly increasing in time (the format reader checks
/// order, it knows the positions), not empty.
struct CameraIndex {
  std::string source;  ///< "cam0/data.csv", "file.bag:/cam0/image_raw": messages say source:position
  std::vector<CameraIndexEntry> entries;
};

/// The IMU samples, strictly increasing in time, not empty.
struct ImuIndex {
  std::string source;
  std::vector<ImuSample> samples;
  std::vector<long> positions;  ///< per sample
};

/// What a format reader hands to Sequence.
struct SequenceParts {
  OpenOptions options;
  /// For messages: the folder or file the sequence is.
  std::string name;
  Calibration calibration;  ///< cameras.size() == options.cameras
  /// Where camera k's calibration was read, for messages.
  std::vector<std::string> calibration_sources;
  /// Added to the cameras' stamps (Kalibr's timeshift_cam_imu).
  int64_t camera_time_shift_ns = 0;
  /// Kalibr: the cameras' rate_hz is the median interval of their stamps.
  bool rate_from_stamps = false;
  std::vector<CameraIndex> cameras;  ///< options.cameras of them
  ImuIndex imu;
  std::optional<std::string> groundtruth_path;
  std::vector<GroundTruthPose> groundtruth;
  /// Notices found while reading (calibration choices ...), kept first.
  std::vector<std::string> warnings;
};

class Sequence {
 public:
  /// Applies the rules (see the top of this file). Throws InputError when
  /// no frame is usable, no IMU sample is plausible, no frame lies in the
  /// IMU's span, or an image has the wrong size or depth.
  Sequence(SequenceParts parts, std::unique_ptr<ImageStore> store);
  Sequence(Sequence&&) noexcept;
  Sequence& operator=(Sequence&&) noexcept;
  virtual ~Sequence();

  /// The folder or file.
  const std::string& name() const;

  /// Calibration: cameras.size() == options.cameras.
  const Calibration& calibration() const;

  /// The ground truth file when the sequence has one on disk
  /// (mav0/state_groundtruth_estimate0/data.csv).
  std::optional<std::string> groundtruth_path() const;
  /// Ground truth held in memory (a bag's topic); empty for ASL folders.
  const std::vector<GroundTruthPose>& groundtruth() const;

  /// Frames that will be streamed (paired, images present); frames found
  /// undecodable while streaming are skipped and counted on top.
  size_t frame_count() const;
  /// IMU samples that will be streamed (after trimming, see OpenOptions).
  size_t imu_count() const;
  /// IMU samples in the source.
  size_t imu_count_in_file() const;

  /// Time span of the streamed events (IMU and frames).
  int64_t start_ns() const;
  int64_t end_ns() const;
  double duration_s() const;

  /// cam0 rate_hz from its calibration (with Kalibr files: from its stamps).
  double camera_rate_hz() const;
  /// Frame timestamps of the stream, in order (no images loaded).
  const std::vector<int64_t>& frame_times_ns() const;

  /// Next event of the merged stream in time order; at equal time the IMU
  /// sample comes first. Decodes a frame's images when it is reached; a
  /// frame whose image cannot be decoded is skipped (counted, logged).
  /// Returns false at the end. Throws InputError on an image of the wrong size.
  bool next(Event& out);

  /// Like next(out), but with load_images false a frame event carries its
  /// index, time and paths and no decoded image (Frame::images empty), so a
  /// consumer that drops the frame never pays its decode; load_images()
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
  /// Every counted skip, with its source:position and the reason, plus
  /// notices such as frames outside the IMU time range.
  const std::vector<std::string>& warnings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Opens a bag (see register_bag_reader).
using BagReader = std::unique_ptr<Sequence> (*)(const std::string& bag, const OpenOptions& options);
/// Installed by the ROS bag library (crvios/ros/bag) where crvios is built
/// with ROS; without it open_sequence refuses bags with a message that says
/// how to get them.
void register_bag_reader(BagReader reader);

/// A path ending in ".bag": a ROS 1 bag; anything else: an ASL folder
/// (EurocDataset). Throws InputError.
std::unique_ptr<Sequence> open_sequence(const std::string& path, const OpenOptions& options = {});

}  // namespace crvios::dataset
