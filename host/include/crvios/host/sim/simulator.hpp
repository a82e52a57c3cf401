// `crvios sim`: a complete synthetic EuRoC ASL sequence (stereo PNGs at the
// camera rate, IMU at its rate, sensor.yaml files, ground truth with
// velocities and the true biases), from a real ground-truth file or a
// procedural preset, seen by a calibrated rig in a textured room.
//
// Same options and seed -> byte-identical files, whatever the thread count:
// every frame and every noise draw depends only on (seed, frame, camera).
#pragma once

#include "crvios/host/calibration.hpp"
#include "crvios/host/sim/calibration_error.hpp"
#include "crvios/host/sim/imu_simulator.hpp"
#include "crvios/host/sim/motion_stats.hpp"
#include "crvios/host/sim/presets.hpp"
#include "crvios/host/sim/renderer.hpp"
#include "crvios/host/sim/scene.hpp"
#include <crvios/core/spline/trajectory.hpp>

#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace crvios::sim {

struct SimOptions {
  std::string out_dir;
  std::string trajectory_path;  ///< real ground truth (ASL csv or TUM); empty: use preset
  Preset preset = Preset::Medium;
  double duration_s = 0;  ///< sequence length, rest included; <= 0: the whole file / 60 s
  uint64_t seed = 1;
  std::string calib_dir;  ///< a EuRoC folder (or its mav0) with sensor.yaml files; empty: built-in EuRoC rig
  ImageEffects effects;  ///< default: clean (the CLI's default is ImageEffects::realistic())
  /// The realistic sparse room texture; empty: the dense texture (clean).
  std::optional<RoomTextureOptions> sparse_texture;
  bool noise_free = false;  ///< no IMU noise, no bias walk, zero biases (unless given), no image noise
  bool mono = false;        ///< cam0 only
  bool write_images = true;
  int threads = 0;  ///< <= 0: all cores
  /// A EuRoC folder whose cam0 timestamps the frames are rendered at (to
  /// compare with a real clip at the same instants); the IMU and ground
  /// truth still cover the whole duration. Empty: frames at the camera rate.
  std::string frames_from;
  /// Errors of the written sensor.yaml files against the rendered rig
  /// (default none; the CLI's realistic default is CalibrationErrorOptions{}).
  CalibrationErrorOptions calibration_error = CalibrationErrorOptions::none();
  /// Camera clock late by this against the IMU: the image stamped t was
  /// exposed at IMU time t - time_offset_s (Kalibr timeshift_cam_imu = -it).
  double time_offset_s = 0;
  /// Rotor vibration and unmodelled IMU effects (realistic_*_vibration()).
  bool imu_vibration = false;
  std::optional<Eigen::Vector3d> bias_gyro, bias_accel;  ///< initial biases; default: file columns / random
  double stationary_s = 2.0;  ///< preset rest at the start (a real file has its own)
  int objects = 14;           ///< boxes placed in the room
  /// A stand under the rig when the sequence starts at rest (start_stand);
  /// empty: none (clean). The CLI's realistic default is StandGeometry{}.
  std::optional<StandGeometry> stand;
  core::FitOptions fit;
};

/// Everything a sequence is made of, decided before any file is written.
struct SimSetup {
  Calibration calibration;          ///< the rig as rendered (truth)
  Calibration written_calibration;  ///< what the sensor.yaml files say
  core::Trajectory trajectory;
  int64_t origin_ns = 0;  ///< wall time of trajectory time 0
  std::vector<int64_t> imu_times_ns, frame_times_ns;
  std::unique_ptr<Scene> scene;
  std::optional<Eigen::AlignedBox3d> stand;  ///< also the scene's last object, when placed
  ImuNoiseOptions imu_noise;
  MotionStats motion;
  std::optional<core::FitReport> fit;  ///< when made from a file
  std::string source;            ///< file path or "preset <name>"

  double time_of(int64_t t_ns) const { return static_cast<double>(t_ns - origin_ns) * 1e-9; }
};

/// Reads inputs, fits or generates the trajectory, builds room and objects
/// around it. Throws InputError on bad options or input files.
SimSetup prepare_simulation(const SimOptions& options);

/// A calibration from a folder of EuRoC sensor.yaml files (DIR/mav0/cam0/...
/// or DIR/cam0/...); cam1 is read unless mono. Throws InputError.
Calibration read_calibration_folder(const std::string& dir, bool mono);

/// The room for a path: at least 8 x 8 x 4 m (the EuRoC Vicon rooms), and
/// 1.5 m horizontal / 1.2 m vertical margin around the path's bounding box.
Eigen::AlignedBox3d room_around(const std::vector<Eigen::Vector3d>& path);

struct SimResult {
  size_t frames = 0, images = 0, imu_samples = 0;
  double render_seconds = 0;     ///< wall time of rendering + PNG writing
  double frames_per_second = 0;  ///< stereo (or mono) frames per wall second
  double cpu_seconds = 0;        ///< process CPU time during rendering
};

/// (frames done, frames total, seconds elapsed)
using ProgressFn = std::function<void(size_t, size_t, double)>;

/// Writes the sequence of a setup to options.out_dir.
SimResult write_simulation(const SimSetup& setup, const SimOptions& options, const ProgressFn& progress = {});

}  // namespace crvios::sim
