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
// The rules that make the stream, its counts and messages are Sequence's
// (sequence.hpp); this reader reads the folder's files into it.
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
#include "crvios/host/dataset/sequence.hpp"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace crvios::dataset {

/// Only the calibration of a EuRoC folder (root or mav0): the sensor.yaml
/// files of cam0 (and cam1 when cameras == 2) and imu0; no data files are
/// needed. Throws InputError.
Calibration read_euroc_calibration(const std::string& root, int cameras = 2);

class EurocDataset : public Sequence {
 public:
  /// root = the folder that contains mav0/ (mav0 itself is accepted too).
  /// Reads the calibration and all CSV indexes, checks that every listed PNG
  /// exists and that its PNG header has the calibrated size. Throws
  /// InputError.
  static EurocDataset open(const std::string& root, const OpenOptions& options = {});

  /// The mav0 folder.
  const std::string& mav0_path() const { return mav0_; }

 private:
  EurocDataset(Sequence sequence, std::string mav0) : Sequence(std::move(sequence)), mav0_(std::move(mav0)) {}
  std::string mav0_;
};

/// The sensor.yaml calibration of a EuRoC folder (root, mav0, or the folder
/// of cam0/, cam1/, imu0/), with where each camera's came from; the IMU's
/// is imu0/sensor.yaml. Throws InputError.
Calibration read_calibration_folder(const std::string& dir, int cameras, std::vector<std::string>* camera_sources);

/// Reads the calibration of `options` (Kalibr files, options.calibration_dir,
/// else the sensor.yaml files of `own_dir`, "" for a format that has none)
/// into parts: calibration, calibration_sources, camera_time_shift_ns,
/// rate_from_stamps, warnings. Throws InputError.
void read_sequence_calibration(const std::string& own_dir, SequenceParts& parts);

}  // namespace crvios::dataset
