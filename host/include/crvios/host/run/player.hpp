// The player: feeds a time-ordered sensor stream to one estimator and the
// ordered policies of a profile, composes the policies' decisions (policy.h,
// plugin_api/README.md; through the policy chain) and reports every frame
// to an observer.
//
// Threads: the estimator and the policies run on the player's own estimator
// thread (pinned through the ResourceMonitor); the calling thread reads the
// source and feeds a queue. Offline, the reader waits when the queue is full
// (nothing is lost). Real time, the reader replays sensor time at
// rate x wall time, and a frame that arrives while queue_size frames are
// already waiting is lost (frames_lost_lag); IMU samples are never lost.
// Observer callbacks run on the estimator thread, in stream order.
//
// Composition at each incoming frame: the policy chain's
// (crvios/host/plugin_host/policy_chain.hpp, the one place of those rules:
// decide in order, drop unless initializing, a dropped frame changes
// nothing, changes in policy order, frame_done, the counters kappa_f and
// kappa_p of Algorithm 1). The player adds the estimator around it: the
// frame goes to the estimator between the chain's decide and its finish.
#pragma once

#include <crvios/crvios.h>

#include <opencv2/core/mat.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "crvios/host/plugin_host/instances.hpp"
#include "crvios/host/plugin_host/policy_chain.hpp"
#include "crvios/host/plugin_host/stage_times.hpp"
#include "crvios/host/profile/profile.hpp"
#include "crvios/host/resources/monitor.hpp"
#include "crvios/host/run/divergence.hpp"

namespace crvios::run {

/// One element of the merged sensor stream.
struct SensorEvent {
  enum class Kind { Imu, Frame };
  Kind kind = Kind::Imu;
  crvios_imu_sample imu{};      ///< Kind::Imu
  int64_t t_ns = 0;             ///< time of the event (both kinds)
  uint64_t frame_index = 0;     ///< Kind::Frame: index in the sequence
  std::vector<cv::Mat> images;  ///< Kind::Frame: CV_8UC1, one per camera
  /// Kind::Frame: `images` not decoded yet. The player asks the source's
  /// load_images() only for a frame it gives to the estimator, so a frame a
  /// policy drops (or one lost to lag) costs no image decode.
  bool images_deferred = false;
};

/// A time-ordered stream of sensor events.
class SensorSource {
 public:
  virtual ~SensorSource() = default;
  /// Next event; false at the end.
  virtual bool next(SensorEvent& out) = 0;
  /// Frames the stream will deliver (for progress), 0 when unknown.
  virtual size_t frame_count() const { return 0; }
  /// Decodes the images of a frame event with images_deferred into
  /// event.images. Called on the estimator thread while next() may run on
  /// the reader thread. False, with `error` set, when they cannot be had
  /// (the frame is then logged as failed, not given to the estimator).
  virtual bool load_images(SensorEvent& /*event*/, std::string& error) {
    error = "the source defers images but cannot load them";
    return false;
  }
};

enum class FrameOutcome {
  Processed,  ///< given to the estimator, accepted
  Dropped,    ///< dropped by a policy
  Lost,       ///< real time: arrived while the queue was full
  Failed,     ///< given to the estimator, which returned an error, or its deferred images could not be loaded
};
const char* to_string(FrameOutcome outcome);
/// "initializing", "ok", "degraded", "lost", "unknown(<n>)".
std::string tracking_status_name(uint32_t status);

/// Everything the run log says about one incoming frame.
struct FrameRecord {
  int64_t t_ns = 0;
  uint64_t frame_index = 0;
  FrameOutcome outcome = FrameOutcome::Processed;
  /// Dropped: "<policy>: <its reason>"; Failed: the estimator's error;
  /// Lost: "queue full (<n> waiting)"; otherwise notes such as a refused drop.
  std::string reason;
  uint32_t status = CRVIOS_TRACKING_INITIALIZING;  ///< estimator status after the frame
  bool has_stats = false;                           ///< stats valid (processed frames)
  crvios_frame_stats stats{};
  int64_t frame_cpu_ns = -1;  ///< estimator thread CPU time in add_frame; -1 if not processed
  uint32_t kappa_f = 0;       ///< counters as given to decide
  uint32_t kappa_p = 0;
  std::vector<double> param_values;  ///< after this frame's changes, order of logged_params()
  std::string changes;               ///< applied this frame: "id=value;id=value"
  uint32_t changes_applied = 0;
  bool has_resource = false;  ///< a resource sample has been seen so far
  crvios_resource_sample resource{};  ///< the latest one
  bool stress_active = false;
  std::string diagnostics;  ///< the policies' diagnostics: "policy.key=value;..."
  /// Real time: frames waiting in the queue when this one arrived; -1 offline.
  int64_t queue_depth = -1;
  /// Real time, a frame whose pose was output: from its arrival to the
  /// output, on the player's clock (wall, or the virtual clock); else -1.
  int64_t pose_latency_ns = -1;
  /// Processed frames of an estimator with crvios.stage_times/1: thread CPU
  /// ns per stage, in the order PlayerObserver::on_stages named; else empty.
  std::vector<int64_t> stage_ns;
  /// Processed frames of an estimator with crvios.calibration_estimate/1
  /// that has an estimate: the calibration it holds after the frame.
  bool has_calibration = false;
  crvios_calibration_estimate calibration{};
  /// The first frame a replacement instance (a restart or a divergence
  /// reset) was given: "warm" when it started from the last good state
  /// (crvios.warm_start/1), "cold" when it initializes on its own; else "".
  std::string restart;
  /// A frame of an estimator split by crvios.pose_first/1: 1 when its pose
  /// was output before its back-end work, 0 after; -1 without a split.
  int pose_first = -1;
};

/// The isolated estimator's worker crashed or hung (isolated_estimator.hpp)
/// and was replaced.
struct EstimatorRestart {
  int64_t t_ns = 0;          ///< sequence time of the event in the failed call
  uint64_t frame_index = 0;  ///< the frame being handled (for an IMU sample: the last frame seen)
  std::string reason;        ///< WorkerFailure::reason: "SIGSEGV", "timeout", "exit 3" ...
  std::string detail;        ///< WorkerFailure::detail
  /// From the failure's detection to the first frame the new instance
  /// processed, s; < 0 when the run ended before that.
  double recovery_seconds = -1;
  /// Incoming frames from the failure (the frame of the failed call
  /// included) up to that first processed frame, not processed.
  size_t frames_lost = 0;
  /// How the new instance started: "warm" (from the last good state, in the
  /// same world frame) or "cold" (its own initializer, a new world frame).
  std::string start = "cold";
};

class PlayerObserver {
 public:
  virtual ~PlayerObserver() = default;
  /// Before the first event, after the policies started and the estimator started.
  virtual void on_start(const std::vector<std::string>& /*logged_params*/) {}
  /// Right after on_start: the estimator's stages (crvios.stage_times/1),
  /// empty when it reports none.
  virtual void on_stages(const std::vector<std::string>& /*stage_names*/) {}
  virtual void on_frame(const FrameRecord& /*record*/) {}
  /// After a processed frame whose state has a valid pose.
  virtual void on_pose(const crvios_state& /*state*/) {}
  /// Non-fatal events: refused parameter changes, policy errors ...
  virtual void on_message(const std::string& /*message*/) {}
  /// The state after a processed frame diverged (before that frame's
  /// on_frame); `action` is "reset" or "stop", what the player does now.
  virtual void on_divergence(const DivergenceEvent& /*event*/, const std::string& /*action*/) {}
  /// The isolated estimator's worker failed; called before the fresh
  /// instance is made (frames_lost and recovery_seconds are not known yet).
  virtual void on_estimator_restart(const EstimatorRestart& /*restart*/) {}
};

struct PlayerConfig {
  profile::PlayerMode mode = profile::PlayerMode::Offline;
  double rate = 1.0;
  size_t queue_size = 2;
  double frame_rate_hz = 20.0;  ///< nominal camera rate, given to policies
  /// Realtime only: pace by a virtual clock instead of the wall clock. Frames
  /// arrive at their sequence time / rate; each processed frame keeps the
  /// estimator busy for monitor->emulated_frame_wall_ns(its CPU time) (its
  /// CPU time without a monitor); a frame arriving while queue_size frames
  /// wait is lost, exactly as in wall-clock play, but the outcome depends
  /// only on the frames' CPU times, not on what else this machine runs, and
  /// the run takes as long as an offline one. The monitor is polled at
  /// virtual time.
  bool virtual_clock = false;
  /// When a processed frame's state diverges (divergence.hpp) and what then.
  /// Stop: the frame is logged, the run ends there. Reset: the estimator
  /// is replaced by make_estimator()'s fresh instance, given the current
  /// parameter values and started; it sees the stream from the next event.
  profile::DivergenceSettings divergence;
  /// A new estimator as the profile makes it (created, profile parameters
  /// set, not started). Needed for DivergenceAction::Reset and for an
  /// isolated estimator (a worker that crashes or hangs is replaced the same
  /// way: the parameter values in force, started, fed from the next event).
  std::function<plugin_host::EstimatorInstance()> make_estimator;
  /// A replacement instance (either kind above) with crvios.warm_start/1
  /// starts from the last good state -- the last pose output before the
  /// failure or the divergence -- and the IMU samples since, so that its
  /// trajectory continues in the same world frame (profile:
  /// estimator.warm_restart). false, an estimator without the extension, no
  /// good state yet, or one more than kWarmStateMaxAge_s old: a cold start.
  bool warm_restart = true;
  /// The struct_size policies get crvios_frame_context with: the full size,
  /// or CRVIOS_FRAME_CONTEXT_SIZE_V1 to play a policy as an older host would.
  uint32_t frame_context_size = sizeof(crvios_frame_context);
  /// With an estimator that has crvios.pose_first/1: when its front-end's
  /// pose is output before its back-end work (profile::PoseFirst). Late
  /// gives it first when the frame's wait, its front-end's time and the
  /// solve's expected time (a decaying maximum of the last solves' CPU,
  /// scaled as the front-end's was) pass pose_deadline_ns (0: two frame
  /// periods); the frame keeps the estimator busy for both parts either way.
  profile::PoseFirst pose_first = profile::PoseFirst::Off;
  int64_t pose_deadline_ns = 0;
  /// Virtual clock, AskOldest: a frame the policies drop holds no place in
  /// the queue. The chain's decision on a waiting frame is the same at the
  /// arrival of a newer one as when the estimator takes it (nothing reaches
  /// the chain in between), so this is the queue that asks the policies
  /// about its oldest frame when a new one finds it full. The wall-clock
  /// queue always loses the newest.
  profile::QueueFull queue_full = profile::QueueFull::LoseNewest;
};

/// The oldest last-good state a warm restart uses, sequence time before the
/// replacement: older, the IMU alone would carry it too far.
inline constexpr double kWarmStateMaxAge_s = 2.0;

struct PlayerStats {
  size_t frames_total = 0;
  size_t frames_processed = 0;
  size_t frames_dropped_policy = 0;
  size_t frames_lost_lag = 0;
  size_t frames_failed = 0;
  size_t drops_refused_initializing = 0;
  size_t imu_samples = 0;
  size_t imu_refused = 0;  ///< add_imu returned an error
  size_t param_changes_applied = 0;
  size_t param_changes_refused = 0;
  size_t policy_errors = 0;
  int64_t first_t_ns = 0;  ///< first / last event of the stream
  int64_t last_t_ns = 0;
  int64_t first_frame_t_ns = 0;
  int64_t last_frame_t_ns = 0;
  double wall_seconds = 0;
  /// Virtual clock: the largest delay from a frame's arrival to the start of
  /// its processing, and when the estimator finished its last frame.
  double max_lag_seconds = 0;
  double virtual_seconds = 0;
  /// Real time: every output pose's latency (FrameRecord::pose_latency_ns),
  /// in stream order.
  std::vector<int64_t> pose_latencies_ns;
  /// The longest sequence time between two consecutive output poses, s.
  double max_pose_gap_seconds = 0;
  double estimator_cpu_seconds = 0;  ///< estimator thread CPU time (IMU, frames, policies, observer)
  bool pinned = false;               ///< the estimator thread was pinned
  /// Every divergence met, in stream order; the first one marks the run diverged.
  std::vector<DivergenceEvent> divergences;
  size_t estimator_resets = 0;
  /// Isolated estimator: every worker failure, each followed by a fresh instance.
  std::vector<EstimatorRestart> estimator_restarts;
  double worker_cpu_seconds = 0;  ///< isolated estimator: CPU time of its worker processes
  /// Replacement instances (restarts and divergence resets) by how they started.
  size_t warm_starts = 0;
  size_t cold_starts = 0;
  /// The run stopped at divergences.back(), before the end of the stream.
  bool stopped_diverged = false;
};

class Player {
 public:
  /// The estimator must be created and its profile parameters set, not
  /// started; the policies created, not started. `monitor` may be null (no
  /// resource samples; cpu spec = this machine's core count). Nothing is
  /// owned; the instances' plugin ids name them in logs and contexts.
  Player(plugin_host::EstimatorInstance& estimator, std::vector<plugin_host::PolicyInstance>& policies,
         resources::ResourceMonitor* monitor, PlayerConfig config, PlayerObserver* observer = nullptr);
  Player(const Player&) = delete;
  Player& operator=(const Player&) = delete;

  /// Starts the policies (their initial changes applied), starts the
  /// estimator, and plays the source to its end or to a divergence that
  /// stops the run. Throws crvios::PluginError when the estimator or a
  /// policy refuses to start (a reset's fresh estimator too); rethrows what
  /// the source or the observer throws.
  PlayerStats run(SensorSource& source);

  /// Ids of the parameters logged per frame: the canonical ids the estimator
  /// declares (CRVIOS_CANONICAL_PARAM_IDS order), then its other online parameters.
  const std::vector<std::string>& logged_params() const { return logged_ids_; }
  /// Every estimator parameter with its value at the end (after run).
  std::vector<std::pair<std::string, double>> final_params() const;

 private:
  friend class PlayerLoop;  // the run itself (player.cpp)
  plugin_host::EstimatorInstance& estimator_;
  plugin_host::EstimatorTarget target_;
  std::vector<plugin_host::InstancePolicy> links_;
  plugin_host::PolicyChain chain_;
  resources::ResourceMonitor* monitor_;
  PlayerConfig config_;
  PlayerObserver* observer_;
  std::vector<std::string> logged_ids_;
  std::vector<size_t> logged_index_;
  plugin_host::StageTimes stage_times_;
  const crvios_calibration_estimate_ext* calibration_ext_ = nullptr;
  const crvios_pose_first_ext* pose_first_ext_ = nullptr;  ///< split on, when the player uses it
};

}  // namespace crvios::run
