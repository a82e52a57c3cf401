#include "crvios/host/run/player.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <exception>
#include <optional>
#include <thread>
#include <utility>

#include "crvios/host/error.hpp"
#include "crvios/host/plugin_host/policy_chain.hpp"
#include "crvios/host/run/isolated_estimator.hpp"
#include "run/event_queue.hpp"

#include <crvios/core/time/cpu_clock.hpp>

namespace crvios::run {

using detail::EventQueue;
using detail::QueueItem;
using core::thread_cpu_ns;
using plugin_host::ChainDecision;
using plugin_host::FrameFate;
using plugin_host::status_name;

const char* to_string(FrameOutcome outcome) {
  switch (outcome) {
    case FrameOutcome::Processed: return "processed";
    case FrameOutcome::Dropped: return "dropped";
    case FrameOutcome::Lost: return "lost";
    case FrameOutcome::Failed: return "failed";
  }
  return "unknown";
}

std::string tracking_status_name(uint32_t status) {
  switch (status) {
    case CRVIOS_TRACKING_INITIALIZING: return "initializing";
    case CRVIOS_TRACKING_OK: return "ok";
    case CRVIOS_TRACKING_DEGRADED: return "degraded";
    case CRVIOS_TRACKING_LOST: return "lost";
    default: return "unknown(" + std::to_string(status) + ")";
  }
}

namespace {

/// Virtual clock: frames the reader may queue beyond queue_size, so that the
/// estimator thread can see which frames arrive while it is busy (their
/// images are decoded only when processed).
constexpr size_t kVirtualLookahead = 32;

plugin_host::EstimatorInstance& present(plugin_host::EstimatorInstance& estimator) {
  if (!estimator) throw PluginError("player: no estimator");
  return estimator;
}

std::vector<plugin_host::InstancePolicy> links_of(std::vector<plugin_host::PolicyInstance>& policies) {
  std::vector<plugin_host::InstancePolicy> links;
  for (auto& p : policies) links.emplace_back(p);
  return links;
}

/// The estimator's crvios.calibration_estimate/1, when it has one with a get.
const crvios_calibration_estimate_ext* calibration_extension(const crvios_estimator* estimator) {
  if (estimator == nullptr || estimator->get_extension == nullptr) return nullptr;
  const auto* ext = static_cast<const crvios_calibration_estimate_ext*>(
      estimator->get_extension(estimator, CRVIOS_EXT_CALIBRATION_ESTIMATE));
  if (ext == nullptr) return nullptr;
  const size_t needed = offsetof(crvios_calibration_estimate_ext, get) + sizeof ext->get;
  return ext->struct_size >= needed && ext->get != nullptr ? ext : nullptr;
}

std::vector<plugin_host::ChainPolicy*> pointers(std::vector<plugin_host::InstancePolicy>& links) {
  std::vector<plugin_host::ChainPolicy*> out;
  for (auto& l : links) out.push_back(&l);
  return out;
}

/// The warm-start state (warm_start.h) of an output state: its pose,
/// velocity and biases, and its 15x15 covariance when it has one.
crvios_warm_state warm_state_of(const crvios_state& state) {
  crvios_warm_state out{};
  out.struct_size = sizeof out;
  out.t_ns = state.t_ns;
  std::copy(state.p_w_i, state.p_w_i + 3, out.p_w_i);
  const double n = std::sqrt(state.q_w_i[0] * state.q_w_i[0] + state.q_w_i[1] * state.q_w_i[1] +
                             state.q_w_i[2] * state.q_w_i[2] + state.q_w_i[3] * state.q_w_i[3]);
  for (int k = 0; k < 4; ++k) out.q_w_i[k] = state.q_w_i[k] / n;
  const bool v = (state.flags & CRVIOS_STATE_VELOCITY_VALID) != 0;
  const bool b = (state.flags & CRVIOS_STATE_BIASES_VALID) != 0;
  for (int k = 0; k < 3; ++k) {
    out.v_w_i[k] = v ? state.v_w_i[k] : 0.0;
    out.bias_gyro[k] = b ? state.bias_gyro[k] : 0.0;
    out.bias_accel[k] = b ? state.bias_accel[k] : 0.0;
  }
  if ((state.flags & CRVIOS_STATE_NAV_COVARIANCE_VALID) != 0) {
    std::copy(state.covariance_nav, state.covariance_nav + 225, out.covariance);
    // Symmetric to the bit, as warm_start.h asks of it.
    for (int r = 0; r < 15; ++r)
      for (int c = r + 1; c < 15; ++c)
        out.covariance[15 * r + c] = out.covariance[15 * c + r] =
            0.5 * (out.covariance[15 * r + c] + out.covariance[15 * c + r]);
    out.flags |= CRVIOS_WARM_START_COVARIANCE_VALID;
  }
  return out;
}

}  // namespace

Player::Player(plugin_host::EstimatorInstance& estimator, std::vector<plugin_host::PolicyInstance>& policies,
               resources::ResourceMonitor* monitor, PlayerConfig config, PlayerObserver* observer)
    : estimator_(present(estimator)),
      target_(estimator_),
      links_(links_of(policies)),
      chain_(target_, pointers(links_),
             [this](plugin_host::ChainEvent, const std::string& text) {
               if (observer_ != nullptr) observer_->on_message(text);
             }),
      monitor_(monitor),
      config_(config),
      observer_(observer) {
  stage_times_ = plugin_host::StageTimes(estimator_.raw());
  calibration_ext_ = calibration_extension(estimator_.raw());
  if (config_.queue_size == 0) config_.queue_size = 1;
  if (config_.divergence.enabled && config_.divergence.action == profile::DivergenceAction::Reset &&
      !config_.make_estimator)
    throw PluginError("player: divergence action reset needs a way to make a fresh estimator");
  if (worker_link_of(estimator_) != nullptr && !config_.make_estimator)
    throw PluginError("player: an isolated estimator needs a way to make a fresh one to replace a failed worker");
  const std::vector<crvios_param_info>& params = chain_.params();
  std::vector<bool> logged(params.size(), false);
  static const char* const kCanonical[] = CRVIOS_CANONICAL_PARAM_IDS;
  for (const char* id : kCanonical)
    for (size_t i = 0; i < params.size(); ++i)
      if (std::strcmp(id, params[i].id) == 0 && !logged[i]) {
        logged[i] = true;
        logged_index_.push_back(i);
      }
  for (size_t i = 0; i < params.size(); ++i)
    if (!logged[i] && params[i].mutability == CRVIOS_PARAM_ONLINE) logged_index_.push_back(i);
  for (size_t i : logged_index_) logged_ids_.emplace_back(params[i].id);
}

std::vector<std::pair<std::string, double>> Player::final_params() const {
  std::vector<std::pair<std::string, double>> out;
  for (size_t i = 0; i < chain_.params().size(); ++i)
    out.emplace_back(chain_.params()[i].id, chain_.values()[i]);
  return out;
}

/// One run: the estimator-thread loop and the helpers it shares with start.
class PlayerLoop {
 public:
  explicit PlayerLoop(Player& player) : p_(player), detector_(player.config_.divergence) {}

  void message(const std::string& text) {
    if (p_.observer_ != nullptr) p_.observer_->on_message(text);
  }

  /// "(<status name>): <the estimator's error text>"
  std::string estimator_failure(int32_t status) const {
    return "(" + status_name(status) + "): " + p_.estimator_.last_error();
  }

  void start() {
    crvios_cpu_spec cpu{};
    cpu.struct_size = sizeof cpu;
    if (p_.monitor_ != nullptr) {
      cpu = p_.monitor_->cpu_spec();
    } else {
      cpu.cores = std::max(1u, std::thread::hardware_concurrency());
    }
    link_ = worker_link_of(p_.estimator_);
    p_.chain_.start(cpu, p_.config_.frame_rate_hz);
    p_.pose_first_ext_ = split_before_start(p_.estimator_);
    const int32_t rc = p_.estimator_.start();
    if (rc < 0)
      throw PluginError("estimator " + p_.estimator_.plugin_id() + " refused to start " + estimator_failure(rc));
    if (p_.observer_ != nullptr) p_.observer_->on_start(p_.logged_ids_);
    if (p_.observer_ != nullptr) p_.observer_->on_stages(p_.stage_times_.names());
    if (!p_.stage_times_.problem().empty())
      message(p_.estimator_.plugin_id() + ": " CRVIOS_EXT_STAGE_TIMES " not used: " + p_.stage_times_.problem());
  }

  /// The estimator thread.
  void consume(EventQueue& queue) {
    queue_ = &queue;
    try {
      if (p_.monitor_ != nullptr) stats_.pinned = p_.monitor_->pin_current_thread();
      // Restarted workers inherit it from this thread; the first one was made before.
      if (stats_.pinned && link_ != nullptr) link_->adopt_affinity();
      const int64_t cpu_start = thread_cpu_ns();
      for (;;) {
        QueueItem item = queue.pop();
        if (item.kind == QueueItem::Kind::End) break;
        if (item.kind == QueueItem::Kind::Lost) {
          lost(item);
        } else if (item.event.kind == SensorEvent::Kind::Imu) {
          imu(item.event.imu);
        } else if (virtual_realtime()) {
          virtual_arrival(item);
        } else if (p_.config_.mode == profile::PlayerMode::Realtime) {
          arrival_ = Arrival{true, item.arrival_ns, 0, static_cast<int64_t>(item.depth),
                             static_cast<uint32_t>(queue.frames_queued())};
          frame(item.event);
        } else {
          arrival_ = Arrival{};
          frame(item.event);
        }
        if (link_ != nullptr) worker_imu_refusals();
        if (link_ != nullptr && link_->failure()) restart_worker(item);
        if (stats_.stopped_diverged) {
          // Let the reader stop too; what is queued is not played.
          queue.abort();
          break;
        }
      }
      stats_.estimator_cpu_seconds = static_cast<double>(thread_cpu_ns() - cpu_start) * 1e-9;
      stats_.worker_cpu_seconds =
          static_cast<double>(worker_cpu_ns_done_ + (link_ != nullptr ? link_->worker_cpu_ns() : 0)) * 1e-9;
      const plugin_host::ChainStats& chain = p_.chain_.stats();
      stats_.param_changes_applied = chain.param_changes_applied;
      stats_.param_changes_refused = chain.param_changes_refused;
      stats_.policy_errors = chain.policy_errors;
      stats_.drops_refused_initializing = chain.drops_refused_initializing;
    } catch (...) {
      failure_ = std::current_exception();
      queue.abort();
    }
  }

  /// Virtual clock: frame `item` arrives at its sequence time / rate. The
  /// frames accepted before it that have not started by then are the ones
  /// waiting (FIFO, so their start times are known: each starts when the
  /// estimator is free of the previous one). With queue_size of them waiting
  /// the frame is lost, as push_frame_or_lose would lose it; else it starts
  /// when the estimator is free and keeps it busy for the monitored CPU's
  /// time for it.
  void virtual_arrival(QueueItem& item) {
    const int64_t t_ns = item.event.t_ns;
    if (!virtual_started_) {
      virtual_started_ = true;
      virtual_origin_ns_ = t_ns;
      virtual_free_ns_ = t_ns;
    }
    const int64_t arrival = virtual_arrival_of(t_ns);
    while (!virtual_starts_.empty() && virtual_starts_.front() <= arrival) virtual_starts_.pop_front();
    if (virtual_starts_.size() >= p_.config_.queue_size) {
      item.kind = QueueItem::Kind::Lost;
      item.waiting = virtual_starts_.size();
      virtual_now_ns_ = std::max(virtual_now_ns_, arrival);
      lost(item);
      return;
    }
    const int64_t start = std::max(arrival, virtual_free_ns_);
    const int64_t depth = static_cast<int64_t>(virtual_starts_.size());
    virtual_starts_.push_back(start);
    arrival_ = Arrival{true, arrival, start, depth, frames_behind(start)};
    stats_.max_lag_seconds = std::max(stats_.max_lag_seconds, static_cast<double>(start - arrival) * 1e-9);
    virtual_now_ns_ = std::max(virtual_now_ns_, start);
    virtual_busy_ns_ = 0;
    frame(item.event);
    if (last_outcome_ == FrameOutcome::Dropped && p_.config_.queue_full == profile::QueueFull::AskOldest)
      virtual_starts_.pop_back();  // it left the queue when a newer frame needed the place
    virtual_free_ns_ = start + virtual_busy_ns_;
    stats_.virtual_seconds = static_cast<double>(virtual_free_ns_ - virtual_origin_ns_) * 1e-9;
  }

  /// Virtual clock: the frames waiting behind the one the estimator takes at
  /// `start`: those arriving by then that the queue accepts. Each frame
  /// arriving before `start` finds the accepted frames that have not
  /// started (all that arrived after this one, none of which starts before
  /// it) and is lost when queue_size of them wait, as virtual_arrival will
  /// find. The frames are read from the reader's queue, which the count
  /// waits for, so it does not depend on how far the reader thread is ahead;
  /// past kVirtualLookahead frames it is a lower bound.
  uint32_t frames_behind(int64_t start) {
    const std::vector<int64_t> times = queue_->frame_times_until(
        [&](int64_t t) { return virtual_arrival_of(t) > start; }, p_.config_.queue_size + kVirtualLookahead);
    size_t accepted = 0;
    for (int64_t t : times) {
      const int64_t at = virtual_arrival_of(t);
      const size_t earlier = static_cast<size_t>(
          std::count_if(virtual_starts_.begin(), virtual_starts_.end(), [&](int64_t s) { return s > at; }));
      if (earlier + accepted < p_.config_.queue_size) ++accepted;
    }
    return static_cast<uint32_t>(accepted);
  }

  /// When a frame of sequence time t_ns arrives on the virtual clock.
  int64_t virtual_arrival_of(int64_t t_ns) const {
    return virtual_origin_ns_ + std::llround(static_cast<double>(t_ns - virtual_origin_ns_) / p_.config_.rate);
  }

  bool virtual_realtime() const {
    return p_.config_.mode == profile::PlayerMode::Realtime && p_.config_.virtual_clock;
  }

  /// The time the monitor is polled at: the frame's sequence time, or on the
  /// virtual clock the time the estimator handles it.
  int64_t monitor_time(int64_t t_ns) const { return virtual_realtime() ? virtual_now_ns_ : t_ns; }

  void imu(const crvios_imu_sample& sample) {
    ++stats_.imu_samples;
    if (last_good_) {
      imu_since_good_.push_back(sample);
      // A state this old is no start any more (kWarmStateMaxAge_s): forget it.
      if (sample.t_ns - last_good_->t_ns > static_cast<int64_t>(kWarmStateMaxAge_s * 1e9)) {
        last_good_.reset();
        imu_since_good_.clear();
      }
    }
    const int32_t rc = p_.estimator_.add_imu(sample);
    if (rc < 0) imu_refused(sample.t_ns, 1, estimator_failure(rc));
    p_.chain_.add_imu(sample);
  }

  void imu_refused(int64_t t_ns, size_t count, const std::string& why) {
    if (stats_.imu_refused < 5) message("estimator refused IMU sample at t_ns=" + std::to_string(t_ns) + " " + why);
    stats_.imu_refused += count;
  }

  /// An isolated estimator answers add_imu at once; its worker's refusals
  /// come with a later reply.
  void worker_imu_refusals() {
    for (const ImuRefusal& r : link_->take_imu_refusals())
      imu_refused(r.t_ns, r.count, "(" + status_name(r.status) + "): " + r.error);
  }

  void after_frame(FrameRecord& record, int64_t t_ns, int64_t cpu_ns) {
    if (p_.monitor_ != nullptr) {
      if (auto sample = p_.monitor_->poll(monitor_time(t_ns), cpu_ns)) {
        has_resource_ = true;
        resource_ = *sample;
        p_.chain_.add_resource(resource_);
      }
      record.stress_active = p_.monitor_->stress_active();
    }
    record.has_resource = has_resource_;
    record.resource = resource_;
    record.param_values.clear();
    for (size_t i : p_.logged_index_) record.param_values.push_back(p_.chain_.values()[i]);
    ++stats_.frames_total;
    if (p_.observer_ != nullptr) p_.observer_->on_frame(record);
  }

  void lost(const QueueItem& item) {
    FrameRecord record;
    record.t_ns = item.event.t_ns;
    record.frame_index = item.event.frame_index;
    record.outcome = FrameOutcome::Lost;
    record.reason = "queue full (" + std::to_string(item.waiting) + " frames waiting)";
    record.queue_depth = static_cast<int64_t>(item.waiting);
    record.status = status_;
    record.kappa_f = p_.chain_.kappa_f();
    record.kappa_p = p_.chain_.kappa_p();
    ++stats_.frames_lost_lag;
    if (recovering_) ++stats_.estimator_restarts[*recovering_].frames_lost;
    note_frame_time(item.event.t_ns);
    after_frame(record, item.event.t_ns, 0);
  }

  void note_frame_time(int64_t t_ns) {
    if (stats_.frames_total == 0) stats_.first_frame_t_ns = t_ns;
    stats_.last_frame_t_ns = t_ns;
  }

  void frame(SensorEvent& event) {
    last_frame_index_ = event.frame_index;
    FrameRecord record;
    record.t_ns = event.t_ns;
    record.frame_index = event.frame_index;
    note_frame_time(event.t_ns);

    plugin_host::ChainFrame chain_frame{event.t_ns, event.frame_index, status_, last_frame_cpu_ns_};
    chain_frame.frame_period_ns =
        p_.config_.frame_rate_hz > 0 ? std::llround(1e9 / (p_.config_.frame_rate_hz * p_.config_.rate)) : 0;
    if (arrival_.realtime) {
      chain_frame.frames_waiting = arrival_.waiting;
      chain_frame.queue_capacity = static_cast<uint32_t>(p_.config_.queue_size);
      chain_frame.last_pose_latency_ns = last_pose_latency_ns_;
      chain_frame.last_frame_busy_ns = last_frame_busy_ns_;
    }
    chain_frame.last_frame_pose_cpu_ns = last_pose_cpu_ns_;
    chain_frame.context_size = p_.config_.frame_context_size;
    record.queue_depth = arrival_.depth;
    const ChainDecision decision = p_.chain_.decide(chain_frame);
    record.kappa_f = decision.kappa_f;
    record.kappa_p = decision.kappa_p;
    record.diagnostics = decision.diagnostics;
    record.changes = decision.changes;
    record.changes_applied = decision.changes_applied;
    record.reason = decision.reason;

    FrameFate fate = FrameFate::Dropped;
    int64_t cpu_ns = 0;
    // Images are decoded only now that the frame is to be processed, so that
    // a drop saves the decode as well (it costs as much as the estimator).
    std::string load_error;
    if (decision.drop) {
      record.outcome = FrameOutcome::Dropped;
      ++stats_.frames_dropped_policy;
    } else if (event.images_deferred && (source_ == nullptr || !source_->load_images(event, load_error))) {
      fate = FrameFate::NotGiven;
      record.outcome = FrameOutcome::Failed;
      record.reason = "images not loaded: " + load_error;
      ++stats_.frames_failed;
    } else {
      pose_output_ = false;
      if (link_ != nullptr) link_->next_frame_index(event.frame_index);
      record.restart = std::exchange(restart_kind_, std::string());
      cpu_ns = process(event, record);
      fate = record.outcome == FrameOutcome::Processed ? FrameFate::Processed : FrameFate::Refused;
      if (arrival_.realtime) timed(event.t_ns, record);
    }
    record.status = status_;
    last_outcome_ = record.outcome;
    p_.chain_.finish(decision, fate);
    if (recovering_ && !(link_ != nullptr && link_->failure())) recovered(record);
    if (divergence_) diverged(record);
    after_frame(record, event.t_ns, cpu_ns);
  }

  /// Real time, after a frame went to the estimator: how long it kept the
  /// estimator busy and, when it gave a pose, that pose's latency, both on
  /// the player's clock.
  void timed(int64_t t_ns, FrameRecord& record) {
    // The wall time of add_frame alone, as the CPU time beside it is: a
    // policy reads the share of the core left from their ratio, which the
    // image decode before it would distort.
    last_frame_busy_ns_ = virtual_realtime() ? virtual_busy_ns_ : frame_wall_ns_;
    if (!pose_output_) return;
    const int64_t latency = virtual_realtime() ? arrival_.start_ns + pose_busy_ns_ - arrival_.arrival_ns
                                               : pose_wall_ns_ - arrival_.arrival_ns;
    record.pose_latency_ns = latency;
    last_pose_latency_ns_ = latency;
    stats_.pose_latencies_ns.push_back(latency);
    if (last_pose_t_ns_)
      stats_.max_pose_gap_seconds =
          std::max(stats_.max_pose_gap_seconds, static_cast<double>(t_ns - *last_pose_t_ns_) * 1e-9);
    last_pose_t_ns_ = t_ns;
  }

  /// The frame's state diverged: notes it in the record, the log and the
  /// stats, then resets the estimator or marks the run stopped.
  void diverged(FrameRecord& record) {
    const DivergenceEvent event = *divergence_;
    divergence_.reset();
    stats_.divergences.push_back(event);
    const bool reset = p_.config_.divergence.action == profile::DivergenceAction::Reset &&
                       stats_.estimator_resets < static_cast<size_t>(p_.config_.divergence.max_resets);
    std::string what = "diverged (" + event.criterion + ": " + event.reason + ")";
    if (reset) {
      what += "; estimator reset (" + std::to_string(stats_.estimator_resets + 1) + ")";
    } else if (p_.config_.divergence.action == profile::DivergenceAction::Reset) {
      what += "; run stopped (max_resets " + std::to_string(p_.config_.divergence.max_resets) + " reached)";
    } else {
      what += "; run stopped";
    }
    record.reason += (record.reason.empty() ? "" : "; ") + what;
    message("estimator " + p_.estimator_.plugin_id() + " at t_ns=" + std::to_string(event.t_ns) + " frame " +
            std::to_string(event.frame_index) + ": " + what);
    if (p_.observer_ != nullptr) p_.observer_->on_divergence(event, reset ? "reset" : "stop");
    if (reset) {
      replace_estimator();
      stats_.divergences.back().restart = restart_kind_;
      ++stats_.estimator_resets;
    } else {
      stats_.stopped_diverged = true;
    }
  }

  /// The isolated estimator's worker crashed or hung in the call for `item`:
  /// notes it, lets the observer flush every output, and replaces the
  /// instance as a divergence reset does. The frame of the failed call is
  /// already logged as failed.
  void restart_worker(const QueueItem& item) {
    const WorkerFailure failure = *link_->failure();
    EstimatorRestart restart;
    restart.t_ns = item.event.t_ns;
    const bool in_frame = item.event.kind == SensorEvent::Kind::Frame;
    restart.frame_index = in_frame ? item.event.frame_index : last_frame_index_;
    restart.reason = failure.reason;
    restart.detail = failure.detail;
    restart.frames_lost = in_frame ? 1 : 0;
    stats_.estimator_restarts.push_back(restart);
    recovering_ = stats_.estimator_restarts.size() - 1;
    restart_detected_ns_ = failure.detected_ns;
    message("estimator " + p_.estimator_.plugin_id() + " at t_ns=" + std::to_string(restart.t_ns) + " frame " +
            std::to_string(restart.frame_index) + ": " + failure.detail + "; restarting it (" +
            std::to_string(stats_.estimator_restarts.size()) + ")");
    if (p_.observer_ != nullptr) p_.observer_->on_estimator_restart(restart);
    replace_estimator();
    stats_.estimator_restarts.back().start = restart_kind_;
  }

  /// The first frame after a restart: processed by the new instance, or one more lost.
  void recovered(const FrameRecord& record) {
    EstimatorRestart& restart = stats_.estimator_restarts[*recovering_];
    if (record.outcome != FrameOutcome::Processed) {
      ++restart.frames_lost;
      return;
    }
    const int64_t now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::steady_clock::now().time_since_epoch())
                               .count();
    restart.recovery_seconds = static_cast<double>(now_ns - restart_detected_ns_) * 1e-9;
    recovering_.reset();
  }

  /// Replaces the estimator by a fresh instance with the parameter values
  /// in force now (the policies' changes included), started. The ABI has no
  /// reset call: destroy, create and start is the lifecycle every plugin has.
  void replace_estimator() {
    if (link_ != nullptr) worker_cpu_ns_done_ += link_->worker_cpu_ns();
    plugin_host::EstimatorInstance fresh = p_.config_.make_estimator();
    const std::vector<crvios_param_info>& params = p_.chain_.params();
    for (size_t i = 0; i < params.size(); ++i) {
      const double value = p_.chain_.values()[i];
      const std::optional<double> now = fresh.param(params[i].id);
      if (now && *now == value) continue;
      const int32_t rc = fresh.set_param(params[i].id, value);
      if (rc != CRVIOS_OK)
        message("reset: the fresh estimator refused " + std::string(params[i].id) + "=" + std::to_string(value) +
                " (" + status_name(rc) + "): " + fresh.last_error());
    }
    const crvios_pose_first_ext* split = split_before_start(fresh);
    const int32_t rc = fresh.start();
    if (rc < 0)
      throw PluginError("reset: the fresh estimator " + fresh.plugin_id() + " refused to start (" + status_name(rc) +
                        "): " + fresh.last_error());
    restart_kind_ = warm_start(fresh) ? "warm" : "cold";
    ++(restart_kind_ == "warm" ? stats_.warm_starts : stats_.cold_starts);
    p_.estimator_ = std::move(fresh);
    link_ = worker_link_of(p_.estimator_);
    p_.stage_times_ = plugin_host::StageTimes(p_.estimator_.raw());
    p_.calibration_ext_ = calibration_extension(p_.estimator_.raw());
    p_.pose_first_ext_ = split;
    status_ = CRVIOS_TRACKING_INITIALIZING;
    detector_.restart();
  }

  /// The estimator's crvios.pose_first/1, its split turned on, when the
  /// player is to use it (before start: the split is fixed then); else null.
  const crvios_pose_first_ext* split_before_start(plugin_host::EstimatorInstance& estimator) {
    if (p_.config_.pose_first == profile::PoseFirst::Off) return nullptr;
    const auto* ext = static_cast<const crvios_pose_first_ext*>(estimator.get_extension(CRVIOS_EXT_POSE_FIRST));
    if (ext == nullptr) return nullptr;
    if (ext->struct_size < offsetof(crvios_pose_first_ext, solve_pending) + sizeof ext->solve_pending ||
        ext->set_split == nullptr || ext->pending_frames == nullptr || ext->solve_pending == nullptr) {
      message(estimator.plugin_id() + ": " CRVIOS_EXT_POSE_FIRST " is incomplete; frames are done whole");
      return nullptr;
    }
    const int32_t rc = ext->set_split(estimator.raw(), 1);
    if (rc != CRVIOS_OK) {
      message(estimator.plugin_id() + " refused the split of " CRVIOS_EXT_POSE_FIRST " (" + status_name(rc) +
              "): " + estimator.last_error() + "; frames are done whole");
      return nullptr;
    }
    return ext;
  }

  /// Starts `fresh` (started, no data yet) from the last good state and
  /// gives it the IMU samples since; false (a cold start) when that is off,
  /// there is no such state, the estimator lacks crvios.warm_start/1 or
  /// refuses the state.
  bool warm_start(plugin_host::EstimatorInstance& fresh) {
    if (!p_.config_.warm_restart || !last_good_) return false;
    const auto* ext = static_cast<const crvios_warm_start_ext*>(fresh.get_extension(CRVIOS_EXT_WARM_START));
    if (ext == nullptr || ext->struct_size < sizeof *ext || ext->warm_start == nullptr) return false;
    const crvios_warm_state state = warm_state_of(*last_good_);
    const int32_t rc = ext->warm_start(fresh.raw(), &state);
    if (rc != CRVIOS_OK) {
      message("restart: " + fresh.plugin_id() + " refused the warm start at t_ns=" + std::to_string(state.t_ns) + " (" +
              status_name(rc) + "): " + fresh.last_error() + "; it starts cold");
      return false;
    }
    for (const crvios_imu_sample& sample : imu_since_good_) {
      const int32_t imu_rc = fresh.add_imu(sample);
      if (imu_rc < 0) imu_refused(sample.t_ns, 1, "(" + status_name(imu_rc) + "): " + fresh.last_error());
    }
    return true;
  }

  /// After a good state at t_ns: the samples a warm start from it needs are
  /// the last one at or before t_ns and those after.
  void good_state(const crvios_state& state) {
    last_good_ = state;
    while (imu_since_good_.size() >= 2 && imu_since_good_[1].t_ns <= state.t_ns) imu_since_good_.pop_front();
  }

  /// Gives the frame to the estimator; fills the record's outcome, CPU time,
  /// stats and status. Returns the frame's thread CPU time. An estimator
  /// split by crvios.pose_first/1 stops after its front-end; its pose goes
  /// out before or after the back-end work (PlayerConfig::pose_first), and
  /// the frame's CPU and busy time are both parts'.
  int64_t process(const SensorEvent& event, FrameRecord& record) {
    std::vector<crvios_image> images(event.images.size());
    for (size_t i = 0; i < event.images.size(); ++i) {
      const cv::Mat& m = event.images[i];
      crvios_image& image = images[i];
      image.struct_size = sizeof image;
      image.width = static_cast<uint32_t>(m.cols);
      image.height = static_cast<uint32_t>(m.rows);
      image.stride_bytes = static_cast<uint32_t>(m.step[0]);
      image.pixel_format = m.type() == CV_8UC1 ? CRVIOS_PIXEL_GRAY8 : 0u;
      image.camera_index = static_cast<uint32_t>(i);
      image.data = m.data;
    }
    crvios_frame frame{};
    frame.struct_size = sizeof frame;
    frame.image_count = static_cast<uint32_t>(images.size());
    frame.t_ns = event.t_ns;
    frame.images = images.data();
    const auto wall0 = std::chrono::steady_clock::now();
    const int64_t cpu0 = thread_cpu_ns();
    int32_t rc = p_.estimator_.add_frame(frame);
    // Isolated: the frame's CPU is the worker's in the call plus this
    // thread's in passing it (what it costs, as in-process).
    int64_t cpu_ns = thread_cpu_ns() - cpu0 + (link_ != nullptr ? link_->last_frame_cpu_ns() : 0);
    const crvios_pose_first_ext* split = p_.pose_first_ext_;
    const bool waiting = rc >= 0 && split != nullptr && split->pending_frames(p_.estimator_.raw()) > 0;
    pose_given_ = false;
    last_pose_cpu_ns_ = cpu_ns;
    if (waiting) {
      record.pose_first = 0;
      const int64_t front_board_ns = board_time(cpu_ns, wall0);
      if (give_pose_first(cpu_ns, front_board_ns, wall0)) {
        wait_for_board(wall0, cpu_ns);
        pose_busy_ns_ = front_board_ns;
        pose_wall_ns_ = steady_ns();
        output_state(rc, event);
        pose_given_ = true;
        record.pose_first = 1;
      }
      const int64_t s0 = thread_cpu_ns();
      const int32_t solved = split->solve_pending(p_.estimator_.raw());
      const int64_t solve_cpu_ns = thread_cpu_ns() - s0;
      learn_solve(solve_cpu_ns);
      cpu_ns += solve_cpu_ns;
      if (solved < 0) {
        rc = solved;
        record.reason = "estimator refused the frame's back-end work " + estimator_failure(solved);
      }
    }
    int64_t board_ns = cpu_ns;
    if (p_.config_.mode == profile::PlayerMode::Realtime) {
      board_ns = p_.monitor_ != nullptr ? p_.monitor_->emulated_frame_wall_ns(cpu_ns) : cpu_ns;
      if (virtual_realtime()) {
        virtual_busy_ns_ = board_ns;
      } else {
        wait_for_board(wall0, cpu_ns);
      }
    }
    record.frame_cpu_ns = cpu_ns;
    last_frame_cpu_ns_ = cpu_ns;
    frame_wall_ns_ = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - wall0)
                         .count();
    if (rc < 0) {
      record.outcome = FrameOutcome::Failed;
      if (record.reason.empty()) record.reason = "estimator refused the frame " + estimator_failure(rc);
      ++stats_.frames_failed;
    } else {
      record.outcome = FrameOutcome::Processed;
      ++stats_.frames_processed;
    }
    crvios_frame_stats frame_stats;
    if (rc >= 0 && p_.estimator_.get_frame_stats(frame_stats) == CRVIOS_OK) {
      record.has_stats = true;
      record.stats = frame_stats;
    }
    if (rc >= 0) p_.stage_times_.frame_times(event.t_ns, record.stage_ns);
    if (rc >= 0 && p_.calibration_ext_ != nullptr) {
      record.calibration.struct_size = sizeof record.calibration;
      record.has_calibration = p_.calibration_ext_->get(p_.estimator_.raw(), &record.calibration) == CRVIOS_OK &&
                               record.calibration.camera_count <= CRVIOS_MAX_CAMERAS;
    }
    if (!pose_given_) {
      pose_busy_ns_ = board_ns;
      pose_wall_ns_ = steady_ns();
      output_state(rc, event);
    }
    return cpu_ns;
  }

  static int64_t steady_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }

  /// Wall-clock play on an emulated slower board (resources mode virtual):
  /// it takes longer for `cpu_ns` than this machine did, so wait out the
  /// difference, and the queue fills and frames are lost as they would be there.
  void wait_for_board(std::chrono::steady_clock::time_point wall0, int64_t cpu_ns) const {
    if (p_.config_.mode != profile::PlayerMode::Realtime || virtual_realtime() || p_.monitor_ == nullptr) return;
    const int64_t board_ns = p_.monitor_->emulated_frame_wall_ns(cpu_ns);
    if (board_ns > cpu_ns) std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(board_ns));
  }

  /// How long `cpu_ns` of estimator work takes on the player's clock: the
  /// emulated board's time, and on the wall clock at least the time it took.
  int64_t board_time(int64_t cpu_ns, std::chrono::steady_clock::time_point wall0) const {
    const int64_t board_ns = p_.monitor_ != nullptr ? p_.monitor_->emulated_frame_wall_ns(cpu_ns) : cpu_ns;
    if (virtual_realtime()) return board_ns;
    const int64_t wall_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - wall0).count();
    return std::max(board_ns, wall_ns);
  }

  /// Whether the front-end's pose goes out before the back-end work.
  bool give_pose_first(int64_t front_cpu_ns, int64_t front_board_ns, std::chrono::steady_clock::time_point wall0) const {
    if (p_.config_.pose_first == profile::PoseFirst::Always) return true;
    if (p_.config_.pose_first != profile::PoseFirst::Late || !arrival_.realtime || solve_high_ns_ < 0) return false;
    const int64_t waited_ns =
        virtual_realtime() ? arrival_.start_ns - arrival_.arrival_ns
                           : std::chrono::duration_cast<std::chrono::nanoseconds>(wall0.time_since_epoch()).count() -
                                 arrival_.arrival_ns;
    const double period_ns = p_.config_.frame_rate_hz > 0 ? 1e9 / (p_.config_.frame_rate_hz * p_.config_.rate) : 5e7;
    const double deadline_ns =
        p_.config_.pose_deadline_ns > 0 ? static_cast<double>(p_.config_.pose_deadline_ns) : 2.0 * period_ns;
    const double scale = front_cpu_ns > 0 ? static_cast<double>(front_board_ns) / static_cast<double>(front_cpu_ns) : 1.0;
    return static_cast<double>(waited_ns + front_board_ns) + solve_high_ns_ * scale > deadline_ns;
  }

  /// The expected CPU of the next back-end work: a maximum that decays
  /// towards the mean, as the deadline policy's cost model keeps it.
  void learn_solve(int64_t solve_cpu_ns) {
    const double cpu = static_cast<double>(solve_cpu_ns);
    solve_mean_ns_ = solve_mean_ns_ < 0 ? cpu : solve_mean_ns_ + 0.2 * (cpu - solve_mean_ns_);
    solve_high_ns_ =
        solve_high_ns_ < 0 ? cpu : std::max(cpu, solve_mean_ns_ + (solve_high_ns_ - solve_mean_ns_) * 0.95);
  }

  /// The estimator's state after the frame (or after its front-end): the
  /// tracking status, the divergence check and the pose output.
  void output_state(int32_t rc, const SensorEvent& event) {
    crvios_state state;
    const int32_t src = p_.estimator_.get_state(state);
    if (src == CRVIOS_OK) {
      status_ = state.status;
      // A diverged pose is not written to the trajectory: it is no estimate.
      if (rc >= 0) divergence_ = detector_.check(state, event.t_ns, event.frame_index);
      if (rc >= 0 && !divergence_ && (state.flags & CRVIOS_STATE_POSE_VALID) != 0) {
        pose_output_ = true;
        if (state.status == CRVIOS_TRACKING_OK || state.status == CRVIOS_TRACKING_DEGRADED) good_state(state);
        if (p_.observer_ != nullptr) p_.observer_->on_pose(state);
      }
      // An estimator that (re)initializes starts a world frame of its own:
      // no step is measured from a pose before it, nor from one during it.
      if (state.status == CRVIOS_TRACKING_INITIALIZING) detector_.restart();
    } else if (src == CRVIOS_NOT_READY) {
      status_ = CRVIOS_TRACKING_INITIALIZING;
      detector_.restart();
    }
  }

  Player& p_;
  SensorSource* source_ = nullptr;  ///< for deferred images (load_images), set by Player::run
  PlayerStats stats_;
  uint32_t status_ = CRVIOS_TRACKING_INITIALIZING;
  int64_t last_frame_cpu_ns_ = -1;
  bool has_resource_ = false;
  crvios_resource_sample resource_{};
  // The virtual clock (PlayerConfig::virtual_clock), ns on the sequence's time base.
  bool virtual_started_ = false;
  int64_t virtual_origin_ns_ = 0;     ///< the first frame's time
  int64_t virtual_free_ns_ = 0;       ///< when the estimator is done with its latest frame
  int64_t virtual_now_ns_ = 0;        ///< the time of the event being handled
  int64_t virtual_busy_ns_ = 0;       ///< the frame being handled keeps the estimator busy this long
  std::deque<int64_t> virtual_starts_;  ///< start times of accepted frames, pruned at each arrival
  DivergenceDetector detector_;
  std::optional<DivergenceEvent> divergence_;  ///< met by the frame being handled
  const WorkerLink* link_ = nullptr;  ///< of an isolated estimator, else null
  std::optional<size_t> recovering_;  ///< the restart whose first processed frame is awaited
  int64_t restart_detected_ns_ = 0;
  int64_t worker_cpu_ns_done_ = 0;  ///< of the workers replaced so far
  uint64_t last_frame_index_ = 0;
  std::exception_ptr failure_;
  EventQueue* queue_ = nullptr;
  /// How the frame in hand reached the estimator.
  struct Arrival {
    bool realtime = false;
    int64_t arrival_ns = 0;  ///< on the player's clock (wall: steady clock ns)
    int64_t start_ns = 0;    ///< virtual clock: when the estimator took it
    int64_t depth = -1;      ///< frames waiting at its arrival
    uint32_t waiting = 0;    ///< frames queued behind it as the estimator takes it
  };
  Arrival arrival_;
  bool pose_output_ = false;  ///< the frame in hand gave a pose
  int64_t last_pose_latency_ns_ = -1;
  int64_t last_frame_busy_ns_ = -1;
  int64_t frame_wall_ns_ = 0;  ///< wall time of the last add_frame (an emulated board's wait included)
  // crvios.pose_first/1: the frame in hand's pose output, and the back-end's cost.
  bool pose_given_ = false;       ///< its pose went out before the back-end work
  FrameOutcome last_outcome_ = FrameOutcome::Processed;  ///< of the last frame() call
  int64_t pose_busy_ns_ = 0;      ///< virtual clock: from its start to its pose's output
  int64_t pose_wall_ns_ = 0;      ///< wall clock: steady ns of its pose's output
  int64_t last_pose_cpu_ns_ = -1;  ///< CPU of the last processed frame up to where its pose could go out
  double solve_mean_ns_ = -1, solve_high_ns_ = -1;
  std::optional<int64_t> last_pose_t_ns_;
  /// The last state output with a pose while tracking (ok or degraded), not
  /// diverged: where a warm restart starts; the IMU samples from the last
  /// one at or before its time on.
  std::optional<crvios_state> last_good_;
  std::deque<crvios_imu_sample> imu_since_good_;
  std::string restart_kind_;  ///< of the replacement not given a frame yet: "warm", "cold"
};

PlayerStats Player::run(SensorSource& source) {
  PlayerLoop loop(*this);
  loop.source_ = &source;
  loop.start();

  EventQueue queue;
  const auto wall_start = std::chrono::steady_clock::now();
  std::thread estimator_thread([&] { loop.consume(queue); });
  std::exception_ptr reader_failure;
  int64_t first_t = 0, last_t = 0;
  bool have_first = false;
  try {
    SensorEvent event;
    while (!queue.aborted() && source.next(event)) {
      if (!have_first) {
        first_t = event.t_ns;
        have_first = true;
      }
      last_t = event.t_ns;
      if (config_.mode == profile::PlayerMode::Realtime && !config_.virtual_clock) {
        const double offset_s = static_cast<double>(event.t_ns - first_t) * 1e-9 / config_.rate;
        std::this_thread::sleep_until(wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                       std::chrono::duration<double>(offset_s)));
      }
      QueueItem item;
      item.kind = QueueItem::Kind::Event;
      item.event = std::move(event);
      event = SensorEvent{};
      if (item.event.kind == SensorEvent::Kind::Imu) {
        queue.push(std::move(item));
      } else if (config_.mode == profile::PlayerMode::Realtime && !config_.virtual_clock) {
        item.arrival_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::steady_clock::now().time_since_epoch())
                              .count();
        queue.push_frame_or_lose(std::move(item), config_.queue_size);
      } else if (!queue.push_frame_waiting(std::move(item), config_.mode == profile::PlayerMode::Realtime
                                                                 ? config_.queue_size + kVirtualLookahead
                                                                 : config_.queue_size)) {
        break;
      }
    }
  } catch (...) {
    reader_failure = std::current_exception();
    queue.abort();
  }
  queue.push(QueueItem{});  // End
  estimator_thread.join();
  if (loop.failure_) std::rethrow_exception(loop.failure_);
  if (reader_failure) std::rethrow_exception(reader_failure);
  PlayerStats stats = loop.stats_;
  stats.first_t_ns = first_t;
  stats.last_t_ns = last_t;
  stats.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return stats;
}

}  // namespace crvios::run
