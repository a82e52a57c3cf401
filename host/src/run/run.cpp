#include "crvios/host/run/run.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <system_error>

#include "crvios/host/dataset/sequence.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/eval/ate.hpp"
#include "crvios/host/eval/trajectory.hpp"
#include "crvios/host/resources/monitor.hpp"
#include "crvios/host/resources/procfs.hpp"
#include "crvios/host/run/player_setup.hpp"
#include "crvios/host/run/profile_plugins.hpp"
#include "crvios/host/run/progress.hpp"
#include "crvios/host/run/run_log.hpp"
#include "run/euroc_source.hpp"

#include <crvios/core/stats/percentile.hpp>
#include <crvios/core/time/cpu_clock.hpp>

namespace crvios::run {

namespace fs = std::filesystem;
using nlohmann::json;
using core::process_cpu_ns;

fs::path default_run_dir(const std::string& profile_name) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  return fs::path("runs") / (profile_name + "-" + stamp);
}

namespace {

json divergence_json(const DivergenceEvent& e) {
  json out{{"t_ns", e.t_ns}, {"frame_index", e.frame_index}, {"criterion", e.criterion}, {"reason", e.reason}};
  if (!e.restart.empty()) out["restart"] = e.restart;
  return out;
}

/// Real time: the output poses' latencies (ms) and the longest gap between poses.
json latency_json(const PlayerStats& s) {
  std::vector<double> ms;
  ms.reserve(s.pose_latencies_ns.size());
  for (int64_t ns : s.pose_latencies_ns) ms.push_back(static_cast<double>(ns) * 1e-6);
  json out{{"poses", ms.size()}, {"max_pose_gap_s", s.max_pose_gap_seconds}};
  if (ms.empty()) return out;
  out["p50_ms"] = core::percentile(ms, 0.50);
  out["p95_ms"] = core::percentile(ms, 0.95);
  out["p99_ms"] = core::percentile(ms, 0.99);
  out["max_ms"] = *std::max_element(ms.begin(), ms.end());
  return out;
}

json restart_json(const EstimatorRestart& r) {
  return json{{"t_ns", r.t_ns},
              {"frame_index", r.frame_index},
              {"reason", r.reason},
              {"detail", r.detail},
              {"recovery_seconds", r.recovery_seconds >= 0 ? json(r.recovery_seconds) : json(nullptr)},
              {"frames_lost", r.frames_lost},
              {"start", r.start}};
}

/// Counts, progress and the periodic partial summary, around the run log.
class RunObserver : public PlayerObserver {
 public:
  RunObserver(RunLog& log, Progress& progress, const fs::path& summary_path, json summary_base, double period_s,
              PlayerObserver* also)
      : also_(also),
        log_(log),
        progress_(progress),
        summary_path_(summary_path),
        base_(std::move(summary_base)),
        period_(period_s),
        last_write_(std::chrono::steady_clock::now()) {}

  void on_start(const std::vector<std::string>& ids) override {
    log_.on_start(ids);
    // There is a summary from the start: a disk that fills before the first
    // periodic write still leaves one saying the run did not complete.
    write_file_atomically(summary_path_, partial().dump(2) + "\n");
    if (also_ != nullptr) also_->on_start(ids);
  }
  void on_stages(const std::vector<std::string>& names) override {
    if (also_ != nullptr) also_->on_stages(names);
  }
  void on_pose(const crvios_state& s) override {
    log_.on_pose(s);
    if (also_ != nullptr) also_->on_pose(s);
  }
  void on_message(const std::string& m) override {
    log_.on_message(m);
    if (also_ != nullptr) also_->on_message(m);
  }
  void on_divergence(const DivergenceEvent& event, const std::string& action) override {
    if (!diverged_) {
      diverged_ = true;
      first_divergence_ = event;
    }
    if (action == "reset") ++resets_;
    if (also_ != nullptr) also_->on_divergence(event, action);
  }
  void on_estimator_restart(const EstimatorRestart& restart) override {
    ++restarts_;
    // The run log's lines are flushed as written; the summary is brought
    // up to date before a fresh worker is made (which may fail in turn).
    write_file_atomically(summary_path_, partial().dump(2) + "\n");
    if (also_ != nullptr) also_->on_estimator_restart(restart);
  }
  void on_frame(const FrameRecord& r) override {
    log_.on_frame(r);
    if (also_ != nullptr) also_->on_frame(r);
    ++frames_;
    switch (r.outcome) {
      case FrameOutcome::Processed: ++processed_; break;
      case FrameOutcome::Dropped: ++dropped_; break;
      case FrameOutcome::Lost: ++lost_; break;
      case FrameOutcome::Failed: ++failed_; break;
    }
    progress_.update(frames_);
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_write_).count() >= period_) {
      last_write_ = now;
      last_t_ns_ = r.t_ns;
      write_file_atomically(summary_path_, partial().dump(2) + "\n");
    }
    last_t_ns_ = r.t_ns;
  }

  /// The summary as far as the run got (frames counted by this observer).
  json partial() const {
    json out = base_;
    out["complete"] = false;
    out["status"] = "running";
    out["frames_total"] = frames_;
    out["frames_processed"] = processed_;
    out["frames_dropped_policy"] = dropped_;
    out["frames_lost_lag"] = lost_;
    out["frames_failed"] = failed_;
    out["last_t_ns"] = last_t_ns_;
    out["diverged"] = diverged_;
    if (diverged_) out["divergence"] = divergence_json(first_divergence_);
    out["estimator_resets"] = resets_;
    out["estimator_restarts"] = restarts_;
    return out;
  }

 private:
  PlayerObserver* also_;
  RunLog& log_;
  Progress& progress_;
  fs::path summary_path_;
  json base_;
  double period_;
  std::chrono::steady_clock::time_point last_write_;
  size_t frames_ = 0, processed_ = 0, dropped_ = 0, lost_ = 0, failed_ = 0, resets_ = 0, restarts_ = 0;
  int64_t last_t_ns_ = 0;
  bool diverged_ = false;
  DivergenceEvent first_divergence_;
};

json ate_json(const fs::path& gt_path, const fs::path& est_path) {
  json out;
  out["groundtruth"] = gt_path.string();
  try {
    // Repeated stamps are kept, as `crvios eval` does: --groundtruth takes
    // other tools' files, and an estimator may emit a pose twice.
    eval::ReadOptions read_options;
    read_options.allow_equal_times = true;
    const eval::Trajectory gt = eval::read_trajectory(gt_path.string(), read_options);
    const eval::Trajectory est = eval::read_trajectory(est_path.string(), read_options);
    const eval::AteResult ate = eval::compute_ate(gt, est, eval::Alignment::PosYaw);
    out["ate_alignment"] = "posyaw";
    out["ate_trans_rmse_m"] = ate.trans_rmse_m;
    out["ate_rot_rmse_deg"] = ate.rot_rmse_deg;
    out["ate_trans_max_m"] = ate.trans_max_m;
    out["ate_matched_poses"] = ate.matched;
  } catch (const std::exception& e) {
    // No estimate (empty trajectory), no overlap with the ground truth ...:
    // the run still is a run; say why there is no accuracy.
    out["ate_error"] = e.what();
  }
  return out;
}

json play_window_json(const PlayWindow& window, const PlayRange& range, int64_t first_frame_ns) {
  json out{{"start_s", window.start_s.value_or(0.0)},
           {"first_played_frame_offset_s", 1e-9 * static_cast<double>(range.begin_ns - first_frame_ns)},
           {"begin_t_ns", range.begin_ns},
           {"end_t_ns", range.end_ns},
           {"frames", range.frames},
           {"duration_clipped", range.clipped}};
  out["duration_s"] = window.duration_s ? json(*window.duration_s) : json(nullptr);
  return out;
}

/// Ground truth a sequence holds in memory (a bag's topic), as a file for the ATE.
fs::path write_groundtruth(const std::vector<dataset::GroundTruthPose>& poses, const fs::path& path) {
  eval::Trajectory trajectory;
  for (const dataset::GroundTruthPose& pose : poses) trajectory.push_back({pose.t_ns, pose.p_w_i, pose.q_w_i});
  eval::write_tum(path.string(), trajectory);
  return path;
}

}  // namespace

RunResult run_profile(const profile::Profile& profile, const RunOptions& options) {
  dataset::OpenOptions open_options;
  open_options.cameras = profile.dataset.cameras;
  open_options.kalibr_camchain = options.kalibr_camchain.string();
  open_options.kalibr_imu = options.kalibr_imu.string();
  open_options.calibration_dir = options.calibration_dir.string();
  open_options.topics = {profile.dataset.topics.cam0, profile.dataset.topics.cam1, profile.dataset.topics.imu,
                         profile.dataset.topics.groundtruth};
  const std::unique_ptr<dataset::Sequence> sequence = dataset::open_sequence(options.dataset.string(), open_options);
  dataset::Sequence& data = *sequence;
  const crvios_calibration calibration = data.calibration().to_abi();
  std::optional<PlayRange> range;
  if (options.play_window.set())
    range = resolve_play_window(data.frame_times_ns(), options.play_window, options.dataset.string());

  plugin_host::PluginRegistry registry = make_registry(profile);
  ProfilePlugins plugins = create_profile_plugins_or_throw(profile, registry, calibration);
  std::unique_ptr<resources::ResourceMonitor> monitor = resources::ResourceMonitor::create(profile.resources);

  RunResult result;
  result.out_dir = options.out_dir.empty() ? default_run_dir(profile.name) : options.out_dir;
  std::error_code ec;
  fs::create_directories(result.out_dir, ec);
  if (ec) throw InputError(result.out_dir.string() + ": cannot create the run folder (" + ec.message() + ")");
  write_file_atomically(result.out_dir / "profile.json", profile.resolved().dump(2) + "\n");

  json summary;
  summary["profile"] = profile.name;
  summary["profile_file"] = profile.file.string();
  summary["estimator"] = profile.estimator.plugin;
  summary["policies"] = json::array();
  for (const auto& p : profile.policies) summary["policies"].push_back(p.plugin);
  summary["dataset"] = options.dataset.string();
  if (range) summary["play_window"] = play_window_json(options.play_window, *range, data.frame_times_ns().front());
  if (options.kalibr_camchain.empty()) {
    summary["calibration"] = {{"source", "sensor.yaml"}};
    if (!options.calibration_dir.empty()) summary["calibration"]["folder"] = options.calibration_dir.string();
  } else {
    summary["calibration"] = {{"source", "kalibr"}, {"camchain", options.kalibr_camchain.string()}};
    if (!options.kalibr_imu.empty()) summary["calibration"]["imu"] = options.kalibr_imu.string();
  }
  summary["player_mode"] = profile.player.mode == profile::PlayerMode::Realtime ? "realtime" : "offline";
  summary["player_rate"] = profile.player.rate;
  summary["queue_size"] = profile.player.queue_size;
  summary["estimator_isolation"] = profile.isolation.mode == profile::Isolation::Process ? "process" : "in_process";
  const bool virtual_clock = plays_virtual_clock(profile);
  if (profile.player.mode == profile::PlayerMode::Realtime) summary["player_clock"] = virtual_clock ? "virtual" : "wall";
  {
    // Which CPU measured the thread CPU times: they compare only on the same one.
    const resources::CpuInfo cpu = resources::read_cpuinfo();
    json host_cpu{{"model_name", cpu.model_name}, {"processors", cpu.processors}};
    if (cpu.family) host_cpu["family"] = *cpu.family;
    if (cpu.model) host_cpu["model"] = *cpu.model;
    if (cpu.max_cpu_mhz) host_cpu["cpu_mhz"] = *cpu.max_cpu_mhz;
    if (const auto scale = monitor->virtual_scale()) host_cpu["virtual_scale"] = *scale;
    if (const auto ref = monitor->virtual_reference_ghz()) host_cpu["virtual_reference_ghz"] = *ref;
    summary["host_cpu"] = host_cpu;
  }

  RunLog log(result.out_dir);
  for (const auto& w : data.warnings()) log.on_message("dataset: " + w);
  const size_t warnings_before = data.warnings().size();
  Progress progress(range ? range->frames : data.frame_count(), options.progress && profile.output.progress);
  RunObserver observer(log, progress, result.out_dir / "summary.json", summary, options.partial_summary_period_s,
                       options.observer);

  Player player(plugins.estimator, plugins.policies, monitor.get(),
                make_player_config(profile, data.camera_rate_hz(), registry, calibration), &observer);

  const int64_t cpu_start = process_cpu_ns();
  detail::EurocSource source(data, range);
  try {
    result.stats = player.run(source);
  } catch (const OutputError& e) {
    // The files hold every line written before (LineFile cuts a partial one
    // off). Say so where it can still be said; a summary that cannot be
    // written leaves the previous partial one in place.
    progress.finish();
    json stopped = observer.partial();
    stopped["status"] = "stopped_output_error";
    stopped["error"] = e.what();
    try {
      write_file_atomically(result.out_dir / "summary.json", stopped.dump(2) + "\n");
    } catch (const OutputError&) {
    }
    try {
      log.on_message(std::string("run stopped: ") + e.what());
    } catch (const OutputError&) {
    }
    throw OutputError(std::string(e.what()) + "; the run stopped after " + std::to_string(stopped["frames_total"].get<size_t>()) +
                      " frames; the outputs in " + result.out_dir.string() + " hold everything written before");
  }
  // With an isolated estimator its worker processes' CPU time is part of the run's.
  const double cpu_seconds =
      static_cast<double>(process_cpu_ns() - cpu_start) * 1e-9 + result.stats.worker_cpu_seconds;
  progress.finish();
  for (size_t i = warnings_before; i < data.warnings().size(); ++i) log.on_message("dataset: " + data.warnings()[i]);

  const PlayerStats& s = result.stats;
  const dataset::SkipCounts& skips = data.skips();
  const double sequence_seconds = static_cast<double>(s.last_t_ns - s.first_t_ns) * 1e-9;
  summary["complete"] = !s.stopped_diverged;
  summary["status"] = s.stopped_diverged ? "stopped_diverged" : "completed";
  summary["diverged"] = !s.divergences.empty();
  if (!s.divergences.empty()) {
    summary["divergence"] = divergence_json(s.divergences.front());
    summary["divergence"]["action"] = profile.divergence.action == profile::DivergenceAction::Reset ? "reset" : "stop";
  }
  summary["divergences"] = json::array();
  // Bounded: an estimator reset on every frame must not bloat the summary.
  for (size_t i = 0; i < s.divergences.size() && i < 100; ++i)
    summary["divergences"].push_back(divergence_json(s.divergences[i]));
  summary["divergence_count"] = s.divergences.size();
  summary["estimator_resets"] = s.estimator_resets;
  summary["estimator_restarts"] = s.estimator_restarts.size();
  // Restarts and divergence resets together, by how the new instance started.
  summary["warm_starts"] = s.warm_starts;
  summary["cold_starts"] = s.cold_starts;
  summary["warm_restart"] = profile.isolation.warm_restart;
  summary["estimator_restart_events"] = json::array();
  for (size_t i = 0; i < s.estimator_restarts.size() && i < 100; ++i)
    summary["estimator_restart_events"].push_back(restart_json(s.estimator_restarts[i]));
  summary["frames_total"] = s.frames_total;
  summary["frames_processed"] = s.frames_processed;
  summary["frames_dropped_policy"] = s.frames_dropped_policy;
  summary["frames_lost_lag"] = s.frames_lost_lag;
  summary["frames_failed"] = s.frames_failed;
  // Each frame is counted once: a frame whose images cannot be decoded
  // reached the player (decoding is deferred to it) and is one of
  // frames_failed; frames_skipped_dataset are the frames that never reached
  // it (unpaired, or outside the IMU's time span).
  summary["frames_skipped_dataset"] = skips.unpaired_frames + skips.frames_outside_imu;
  summary["frames_outside_imu"] = skips.frames_outside_imu;
  summary["frames_images_unreadable"] = skips.unreadable_images + skips.missing_images;
  summary["images_colour_converted"] = skips.colour_images;
  summary["imu_samples_implausible"] = skips.imu_implausible;
  summary["imu_samples_saturated"] = skips.imu_saturated;
  summary["imu_gaps"] = skips.imu_gaps;
  summary["drops_refused_initializing"] = s.drops_refused_initializing;
  summary["imu_samples"] = s.imu_samples;
  summary["imu_refused"] = s.imu_refused;
  summary["param_changes_applied"] = s.param_changes_applied;
  summary["param_changes_refused"] = s.param_changes_refused;
  summary["policy_errors"] = s.policy_errors;
  summary["poses_written"] = log.poses_written();
  summary["log_messages"] = log.messages();
  summary["first_t_ns"] = s.first_t_ns;
  summary["last_t_ns"] = s.last_t_ns;
  summary["sequence_seconds"] = sequence_seconds;
  summary["frame_span_seconds"] = static_cast<double>(s.last_frame_t_ns - s.first_frame_t_ns) * 1e-9;
  summary["wall_seconds"] = s.wall_seconds;
  if (virtual_clock) {
    summary["virtual_seconds"] = s.virtual_seconds;
    summary["max_lag_seconds"] = s.max_lag_seconds;
  }
  if (profile.player.mode == profile::PlayerMode::Realtime) summary["pose_latency"] = latency_json(s);
  summary["cpu_seconds"] = cpu_seconds;
  summary["cpu_usage_percent"] = sequence_seconds > 0 ? cpu_seconds / sequence_seconds * 100.0 : 0.0;
  summary["estimator_cpu_seconds"] = s.estimator_cpu_seconds + s.worker_cpu_seconds;
  if (profile.isolation.mode == profile::Isolation::Process) summary["estimator_worker_cpu_seconds"] = s.worker_cpu_seconds;
  summary["estimator_thread_pinned"] = s.pinned;
  summary["parameters_final"] = json::object();
  for (const auto& [id, value] : player.final_params()) summary["parameters_final"][id] = value;

  std::optional<fs::path> gt = options.groundtruth;
  if (!gt) {
    if (auto p = data.groundtruth_path()) gt = fs::path(*p);
    if (!data.groundtruth().empty()) gt = write_groundtruth(data.groundtruth(), result.out_dir / "groundtruth.tum");
  }
  if (gt) {
    summary.update(ate_json(*gt, result.out_dir / "trajectory.tum"));
  } else {
    summary["groundtruth"] = nullptr;
  }
  write_file_atomically(result.out_dir / "summary.json", summary.dump(2) + "\n");
  result.summary = summary;
  return result;
}

}  // namespace crvios::run
