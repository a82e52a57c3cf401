// `crvios run`: plays a profile on a EuRoC-format folder and writes the run
// folder (frames.csv, trajectory.tum, log.txt, profile.json, summary.json).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>

#include "crvios/host/profile/profile.hpp"
#include "crvios/host/run/play_window.hpp"
#include "crvios/host/run/player.hpp"

namespace crvios::run {

struct RunOptions {
  std::filesystem::path dataset;  ///< folder holding mav0/, or a ROS 1 bag (*.bag)
  std::filesystem::path out_dir;  ///< "" = default_run_dir(profile.name)
  /// Ground truth (EuRoC csv or TUM) when the dataset has none of its own.
  std::optional<std::filesystem::path> groundtruth;
  /// Kalibr's camchain-imucam.yaml instead of the cameras' sensor.yaml
  /// files, and optionally its imu.yaml (dataset::OpenOptions::kalibr_camchain).
  std::filesystem::path kalibr_camchain;
  std::filesystem::path kalibr_imu;
  /// A folder of EuRoC sensor.yaml files instead of the dataset's own (a
  /// bag has none; dataset::OpenOptions::calibration_dir).
  std::filesystem::path calibration_dir;
  /// Only part of the sequence (--start, --duration; play_window.hpp).
  PlayWindow play_window;
  bool progress = true;  ///< allow the progress line (still only on a terminal)
  double partial_summary_period_s = 2.0;  ///< wall seconds between partial summary.json writes
  /// Told everything the run log is told, after it (on the player's
  /// estimator thread); not owned, may be null.
  PlayerObserver* observer = nullptr;
};

struct RunResult {
  std::filesystem::path out_dir;
  nlohmann::json summary;
  PlayerStats stats;
};

/// "runs/<name>-<UTC yyyymmddThhmmssZ>" (relative to the working folder).
std::filesystem::path default_run_dir(const std::string& profile_name);

/// Runs the whole profile. Throws crvios::InputError for bad input (dataset,
/// profile parameters, unknown plugins: every problem listed) and
/// crvios::PluginError when a plugin fails to start.
RunResult run_profile(const profile::Profile& profile, const RunOptions& options);

}  // namespace crvios::run
