// A run profile: which estimator, which policies (in order), their
// parameters and configs, how resources are read, how the sequence is
// played, where plugins are looked for. Format reference:
// profiles/README.md and profiles/profile.schema.json.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "crvios/host/resources/settings.hpp"

namespace crvios::profile {

/// One plugin of the profile (the estimator or a policy).
struct PluginSection {
  std::string plugin;                    ///< plugin id, e.g. "msckf"
  std::map<std::string, double> params;  ///< parameter id -> value, set before start
  std::string config_json = "{}";        ///< the "config" object as JSON text, given to create
  std::string json_path;                 ///< where it is in the profile: "/estimator", "/policies/1"
};

enum class PlayerMode { Offline, Realtime };
/// What paces the real-time player: the wall clock, or a virtual clock on
/// which each processed frame occupies the estimator for the monitored CPU's
/// time for it (ResourceMonitor::emulated_frame_wall_ns). Auto: virtual when
/// resources.mode is virtual, else wall.
enum class PlayerClock { Auto, Wall, Virtual };
/// When the player gives a frame's pose before the estimator's back-end
/// work (crvios.pose_first/1; estimators without it always do the whole
/// frame first). Late: real time only, when waiting for the solve would
/// put the pose past the deadline. Always: every frame with back-end work,
/// in any mode (to measure the front-end's poses).
enum class PoseFirst { Off, Late, Always };
/// What a frame arriving at a full real-time queue does. LoseNewest: it is
/// lost. AskOldest (virtual clock): the policies decide the oldest waiting
/// frame at once; dropped, it leaves the queue and the new frame enters,
/// kept, the new frame is lost.
enum class QueueFull { LoseNewest, AskOldest };

struct PlayerSettings {
  PlayerMode mode = PlayerMode::Offline;
  double rate = 1.0;          ///< realtime: sensor time runs at rate x wall time
  std::size_t queue_size = 2; ///< realtime: frames waiting for the estimator before one is lost
  PlayerClock clock = PlayerClock::Auto;  ///< realtime only
  PoseFirst pose_first = PoseFirst::Off;
  QueueFull queue_full = QueueFull::LoseNewest;
  /// The pose deadline PoseFirst::Late holds, ms from the frame's arrival; 0: two frame periods.
  double pose_deadline_ms = 0.0;
};

/// What the player does when the estimator's state diverges (see
/// crvios/host/run/divergence.hpp for the criteria).
enum class DivergenceAction { Stop, Reset };

/// The "divergence" section: when the host calls an estimator's output
/// diverged. The defaults flag only what no vehicle this host is meant for
/// (a drone, a car, a hand-held rig) does: 50 m/s is above a racing drone's
/// cruise and a motorway car; a position sigma of 100 m means the filter no
/// longer knows where it is.
struct DivergenceSettings {
  bool enabled = true;
  DivergenceAction action = DivergenceAction::Stop;
  double max_speed_mps = 50.0;
  /// Allowed on top of max_speed_mps * dt between two consecutive poses, so
  /// that a filter's correction of a few decimetres at a high frame rate is
  /// not taken for a jump.
  double step_tolerance_m = 1.0;
  double max_position_sigma_m = 100.0;
  /// action reset: after this many resets the next divergence stops the run.
  int max_resets = 10;
};

/// Topics of a ROS 1 bag (crvios run --dataset file.bag) and of the ROS node;
/// EuRoC's names by default. An empty groundtruth topic: take the first of
/// EuRoC's two (/leica/position, /vicon/firefly_sbx/firefly_sbx) the bag has.
struct DatasetTopics {
  std::string cam0 = "/cam0/image_raw";
  std::string cam1 = "/cam1/image_raw";
  std::string imu = "/imu0";
  std::string groundtruth;
};

/// estimator.isolation: where the estimator plugin runs. Process: in a child
/// process (crvios-estimator-worker) that the host replaces when it crashes
/// or does not answer a call within timeout_s (crvios/host/run/isolated_estimator.hpp).
enum class Isolation { InProcess, Process };

struct IsolationSettings {
  Isolation mode = Isolation::InProcess;
  double timeout_s = 5.0;  ///< estimator.isolation_timeout_s
  /// estimator.warm_restart: a replacement instance (isolation restart,
  /// divergence reset) starts from the last good state when the estimator
  /// has crvios.warm_start/1 (PlayerConfig::warm_restart); false: cold.
  bool warm_restart = true;
};

struct DatasetSettings {
  int cameras = 2;  ///< 1 (mono, cam0) or 2 (stereo)
  DatasetTopics topics;
};

struct OutputSettings {
  bool progress = true;  ///< progress line on stderr (only when it is a terminal)
};

struct Profile {
  std::filesystem::path file;  ///< the profile file it was read from ("" when parsed from memory)
  std::string name;
  std::string description;
  PluginSection estimator;
  IsolationSettings isolation;  ///< of the estimator
  std::vector<PluginSection> policies;  ///< in composition order
  resources::ResourceSettings resources;
  PlayerSettings player;
  DivergenceSettings divergence;
  DatasetSettings dataset;
  std::vector<std::filesystem::path> plugin_dirs;  ///< absolute (resolved against the profile's folder)
  OutputSettings output;
  nlohmann::json source;  ///< the profile JSON as read, with --set overrides applied

  /// The profile with every default filled in, as written to a run folder
  /// (itself a valid profile: `crvios run <run>/profile.json` repeats the run).
  nlohmann::json resolved() const;
};

/// One problem found in a profile. str() is the full message:
/// "<file>: <json path>: <what>" (file:line:column for syntax errors).
struct Issue {
  std::string file;
  std::string json_path;  ///< "" for syntax errors
  std::string message;    ///< what was expected, what was found, and a hint
  std::string str() const;
};

/// The longest profile text accepted, in bytes. Real profiles are a few KB;
/// a text of 100 MB took seconds and gigabytes to parse before any error.
constexpr size_t kMaxProfileBytes = size_t{16} << 20;

/// The text of a profile file: all of it, or the first kMaxProfileBytes + 1
/// bytes of a longer file (which check_profile_text then refuses, without
/// reading the rest). Throws crvios::InputError for a folder or a file that
/// cannot be read.
std::string read_profile_file(const std::filesystem::path& file);

/// Reads, parses and validates a profile file. Collects every problem and
/// throws crvios::InputError listing all of them (one a line).
Profile load_profile(const std::filesystem::path& file);

/// Same, from JSON text (`file` names it in messages; relative plugin_dirs
/// are resolved against `base_dir`). Syntax errors give file:line:column.
Profile parse_profile_text(const std::string& text, const std::string& file,
                           const std::filesystem::path& base_dir);

/// Validates without throwing: every problem found; `out` is filled as far
/// as possible (valid only when the result is empty).
std::vector<Issue> check_profile_text(const std::string& text, const std::string& file,
                                      const std::filesystem::path& base_dir, Profile& out);

/// Applies a "--set" override "id=value" (estimator parameter) or
/// "<policy plugin id>:id=value" (parameter of that policy). Throws
/// crvios::InputError for a malformed override or an unknown policy.
void apply_override(Profile& profile, const std::string& assignment);

}  // namespace crvios::profile
