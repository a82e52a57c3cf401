#include "crvios/host/run/player.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <exception>
#include <sstream>
#include <thread>

#include "crvios/host/error.hpp"
#include "run/event_queue.hpp"

namespace crvios::run {

using detail::EventQueue;
using detail::QueueItem;

namespace {

int64_t clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

std::string number_text(double x) {
  std::ostringstream s;
  s.precision(10);
  s << x;
  return s.str();
}

template <class T>
std::string error_text(const T* instance) {
  if (instance == nullptr || instance->last_error == nullptr) return "";
  char buffer[1024] = {0};
  instance->last_error(instance, buffer, sizeof buffer);
  buffer[sizeof buffer - 1] = '\0';
  return buffer;
}

std::string status_text(int32_t status) {
  switch (status) {
    case CRVIOS_OK: return "ok";
    case CRVIOS_NOT_READY: return "not ready";
    case CRVIOS_ERR_INVALID_ARGUMENT: return "invalid argument";
    case CRVIOS_ERR_UNKNOWN_ID: return "unknown id";
    case CRVIOS_ERR_OUT_OF_RANGE: return "out of range";
    case CRVIOS_ERR_BAD_STATE: return "bad state";
    case CRVIOS_ERR_UNSUPPORTED: return "unsupported";
    case CRVIOS_ERR_OUT_OF_ORDER: return "out of order";
    case CRVIOS_ERR_BAD_CONFIG: return "bad config";
    case CRVIOS_ERR_BUFFER_TOO_SMALL: return "buffer too small";
    case CRVIOS_ERR_INTERNAL: return "internal error";
    default: return "status " + std::to_string(status);
  }
}

const std::vector<std::string>& canonical_ids() {
  static const std::vector<std::string> ids = {
      "frontend.max_features", "frontend.grid_rows",   "frontend.grid_cols",       "frontend.image_scale",
      "backend.max_iterations", "backend.window_size", "backend.keyframe_window", "backend.imu_window"};
  return ids;
}

constexpr uint32_t kChangeCapacity = 32;
constexpr uint32_t kDiagnosticCapacity = 32;

/// Buffers for one policy answer, owned by the host as policy.h requires.
struct DecisionBuffers {
  std::vector<crvios_param_change> changes = std::vector<crvios_param_change>(kChangeCapacity);
  std::vector<crvios_diagnostic> diagnostics = std::vector<crvios_diagnostic>(kDiagnosticCapacity);
  crvios_decision decision{};

  crvios_decision* reset() {
    decision = crvios_decision{};
    decision.struct_size = sizeof(crvios_decision);
    decision.changes = changes.data();
    decision.change_capacity = kChangeCapacity;
    decision.diagnostics = diagnostics.data();
    decision.diagnostic_capacity = kDiagnosticCapacity;
    return &decision;
  }
  uint32_t change_count() const { return std::min(decision.change_count, kChangeCapacity); }
  uint32_t diagnostic_count() const { return std::min(decision.diagnostic_count, kDiagnosticCapacity); }
  std::string reason() const {
    return std::string(decision.reason, strnlen(decision.reason, sizeof decision.reason));
  }
};

}  // namespace

int64_t thread_cpu_ns() { return clock_ns(CLOCK_THREAD_CPUTIME_ID); }
int64_t process_cpu_ns() { return clock_ns(CLOCK_PROCESS_CPUTIME_ID); }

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

Player::Player(const crvios_estimator* estimator, std::string estimator_id, std::vector<PolicyRef> policies,
               resources::ResourceMonitor* monitor, PlayerConfig config, PlayerObserver* observer)
    : estimator_(estimator),
      estimator_id_(std::move(estimator_id)),
      policies_(std::move(policies)),
      monitor_(monitor),
      config_(config),
      observer_(observer) {
  if (estimator_ == nullptr) throw PluginError("player: no estimator");
  stage_times_ = plugin_host::StageTimes(estimator_);
  if (config_.queue_size == 0) config_.queue_size = 1;
  const uint32_t n = estimator_->param_count(estimator_);
  for (uint32_t i = 0; i < n; ++i) {
    crvios_param_info info{};
    info.struct_size = sizeof info;
    if (estimator_->param_info(estimator_, i, &info) != CRVIOS_OK) continue;
    info.id[sizeof info.id - 1] = '\0';
    double value = info.default_value;
    if (estimator_->param_get(estimator_, info.id, &value) != CRVIOS_OK) value = info.default_value;
    params_.push_back(info);
    values_.push_back(value);
  }
  std::vector<bool> logged(params_.size(), false);
  for (const auto& id : canonical_ids())
    for (size_t i = 0; i < params_.size(); ++i)
      if (id == params_[i].id && !logged[i]) {
        logged[i] = true;
        logged_index_.push_back(i);
      }
  for (size_t i = 0; i < params_.size(); ++i)
    if (!logged[i] && params_[i].mutability == CRVIOS_PARAM_ONLINE) logged_index_.push_back(i);
  for (size_t i : logged_index_) logged_ids_.emplace_back(params_[i].id);
}

std::vector<std::pair<std::string, double>> Player::final_params() const {
  std::vector<std::pair<std::string, double>> out;
  for (size_t i = 0; i < params_.size(); ++i) out.emplace_back(params_[i].id, values_[i]);
  return out;
}

/// One run: the estimator-thread loop and the helpers it shares with start.
class PlayerLoop {
 public:
  explicit PlayerLoop(Player& player) : p_(player), buffers_(player.policies_.size()) {}

  void message(const std::string& text) {
    if (p_.observer_ != nullptr) p_.observer_->on_message(text);
  }

  /// Applies one requested change; true when the value changed.
  bool apply_change(const std::string& who, const crvios_param_change& change, std::string* applied) {
    char id[CRVIOS_ID_SIZE];
    std::copy(change.id, change.id + CRVIOS_ID_SIZE, id);
    id[CRVIOS_ID_SIZE - 1] = '\0';
    size_t index = p_.params_.size();
    for (size_t i = 0; i < p_.params_.size(); ++i)
      if (std::string(p_.params_[i].id) == id) index = i;
    if (index < p_.params_.size() && p_.values_[index] == change.value) return false;
    const int32_t rc = p_.estimator_->param_set(p_.estimator_, id, change.value);
    if (rc != CRVIOS_OK) {
      ++stats_.param_changes_refused;
      const std::string why = error_text(p_.estimator_);
      message(who + " asked " + id + "=" + number_text(change.value) + ": refused by " + p_.estimator_id_ + " (" +
              status_text(rc) + (why.empty() ? "" : ": " + why) + ")");
      return false;
    }
    if (index < p_.params_.size()) {
      double value = change.value;
      if (p_.estimator_->param_get(p_.estimator_, id, &value) == CRVIOS_OK) p_.values_[index] = value;
    }
    ++stats_.param_changes_applied;
    if (applied != nullptr) *applied += (applied->empty() ? "" : ";") + std::string(id) + "=" + number_text(change.value);
    return true;
  }

  void start() {
    crvios_cpu_spec cpu{};
    cpu.struct_size = sizeof cpu;
    if (p_.monitor_ != nullptr) {
      cpu = p_.monitor_->cpu_spec();
    } else {
      cpu.cores = std::max(1u, std::thread::hardware_concurrency());
    }
    for (size_t k = 0; k < p_.policies_.size(); ++k) {
      const PolicyRef& policy = p_.policies_[k];
      crvios_policy_context context{};
      context.struct_size = sizeof context;
      context.estimator_param_count = static_cast<uint32_t>(p_.params_.size());
      context.cpu = cpu;
      context.estimator_id = p_.estimator_id_.c_str();
      context.estimator_params = p_.params_.data();
      context.estimator_values = p_.values_.data();
      context.frame_rate_hz = p_.config_.frame_rate_hz;
      crvios_decision* initial = buffers_[k].reset();
      const int32_t rc = policy.raw->start(policy.raw, &context, initial);
      if (rc < 0 && rc != CRVIOS_ERR_BUFFER_TOO_SMALL)
        throw PluginError("policy " + policy.id + " refused to start (" + status_text(rc) + "): " +
                          error_text(policy.raw));
      for (uint32_t c = 0; c < buffers_[k].change_count(); ++c)
        apply_change("policy " + policy.id + " (start)", buffers_[k].changes[c], nullptr);
    }
    const int32_t rc = p_.estimator_->start(p_.estimator_);
    if (rc < 0)
      throw PluginError("estimator " + p_.estimator_id_ + " refused to start (" + status_text(rc) + "): " +
                        error_text(p_.estimator_));
    if (p_.observer_ != nullptr) p_.observer_->on_start(p_.logged_ids_);
    if (p_.observer_ != nullptr) p_.observer_->on_stages(p_.stage_times_.names());
    if (!p_.stage_times_.problem().empty())
      message(p_.estimator_id_ + ": " CRVIOS_EXT_STAGE_TIMES " not used: " + p_.stage_times_.problem());
  }

  /// The estimator thread.
  void consume(EventQueue& queue) {
    try {
      if (p_.monitor_ != nullptr) stats_.pinned = p_.monitor_->pin_current_thread();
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
        } else {
          frame(item.event);
        }
      }
      stats_.estimator_cpu_seconds = static_cast<double>(thread_cpu_ns() - cpu_start) * 1e-9;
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
    const int64_t arrival =
        virtual_origin_ns_ + std::llround(static_cast<double>(t_ns - virtual_origin_ns_) / p_.config_.rate);
    while (!virtual_starts_.empty() && virtual_starts_.front() <= arrival) virtual_starts_.pop_front();
    if (virtual_starts_.size() >= p_.config_.queue_size) {
      item.kind = QueueItem::Kind::Lost;
      item.waiting = virtual_starts_.size();
      virtual_now_ns_ = std::max(virtual_now_ns_, arrival);
      lost(item);
      return;
    }
    const int64_t start = std::max(arrival, virtual_free_ns_);
    virtual_starts_.push_back(start);
    stats_.max_lag_seconds = std::max(stats_.max_lag_seconds, static_cast<double>(start - arrival) * 1e-9);
    virtual_now_ns_ = std::max(virtual_now_ns_, start);
    virtual_busy_ns_ = 0;
    frame(item.event);
    virtual_free_ns_ = start + virtual_busy_ns_;
    stats_.virtual_seconds = static_cast<double>(virtual_free_ns_ - virtual_origin_ns_) * 1e-9;
  }

  bool virtual_realtime() const {
    return p_.config_.mode == profile::PlayerMode::Realtime && p_.config_.virtual_clock;
  }

  /// The time the monitor is polled at: the frame's sequence time, or on the
  /// virtual clock the time the estimator handles it.
  int64_t monitor_time(int64_t t_ns) const { return virtual_realtime() ? virtual_now_ns_ : t_ns; }

  void imu(const crvios_imu_sample& sample) {
    ++stats_.imu_samples;
    const int32_t rc = p_.estimator_->add_imu(p_.estimator_, &sample);
    if (rc < 0) {
      if (stats_.imu_refused++ < 5)
        message("estimator refused IMU sample at t_ns=" + std::to_string(sample.t_ns) + " (" + status_text(rc) +
                "): " + error_text(p_.estimator_));
    }
    for (const auto& policy : p_.policies_) {
      const int32_t prc = policy.raw->add_imu(policy.raw, &sample);
      if (prc < 0) policy_error(policy, "add_imu", prc);
    }
  }

  void policy_error(const PolicyRef& policy, const char* call, int32_t rc) {
    if (stats_.policy_errors++ < 20)
      message("policy " + policy.id + " " + call + " failed (" + status_text(rc) + "): " + error_text(policy.raw));
  }

  void after_frame(FrameRecord& record, int64_t t_ns, int64_t cpu_ns) {
    if (p_.monitor_ != nullptr) {
      if (auto sample = p_.monitor_->poll(monitor_time(t_ns), cpu_ns)) {
        has_resource_ = true;
        resource_ = *sample;
        for (const auto& policy : p_.policies_) {
          const int32_t rc = policy.raw->add_resource(policy.raw, &resource_);
          if (rc < 0) policy_error(policy, "add_resource", rc);
        }
      }
      record.stress_active = p_.monitor_->stress_active();
    }
    record.has_resource = has_resource_;
    record.resource = resource_;
    record.param_values.clear();
    for (size_t i : p_.logged_index_) record.param_values.push_back(p_.values_[i]);
    ++stats_.frames_total;
    if (p_.observer_ != nullptr) p_.observer_->on_frame(record);
  }

  void lost(const QueueItem& item) {
    FrameRecord record;
    record.t_ns = item.event.t_ns;
    record.frame_index = item.event.frame_index;
    record.outcome = FrameOutcome::Lost;
    record.reason = "queue full (" + std::to_string(item.waiting) + " frames waiting)";
    record.status = status_;
    record.kappa_f = kappa_f_;
    record.kappa_p = kappa_p_;
    ++stats_.frames_lost_lag;
    note_frame_time(item.event.t_ns);
    after_frame(record, item.event.t_ns, 0);
  }

  void note_frame_time(int64_t t_ns) {
    if (stats_.frames_total == 0) stats_.first_frame_t_ns = t_ns;
    stats_.last_frame_t_ns = t_ns;
  }

  void frame(SensorEvent& event) {
    FrameRecord record;
    record.t_ns = event.t_ns;
    record.frame_index = event.frame_index;
    record.status = status_;
    record.kappa_f = kappa_f_;
    record.kappa_p = kappa_p_;
    note_frame_time(event.t_ns);

    crvios_frame_context context{};
    context.struct_size = sizeof context;
    context.estimator_status = status_;
    context.t_ns = event.t_ns;
    context.frame_index = event.frame_index;
    context.frames_since_drop = kappa_f_;
    context.frames_since_param_change = kappa_p_;
    context.estimator_param_count = static_cast<uint32_t>(p_.params_.size());
    context.estimator_values = p_.values_.data();
    context.last_frame_cpu_ns = last_frame_cpu_ns_;

    // Ask every policy before applying anything, so that each decides on the
    // same frame context.
    std::string dropped_by;
    std::vector<bool> answered(p_.policies_.size(), false);
    for (size_t k = 0; k < p_.policies_.size(); ++k) {
      const PolicyRef& policy = p_.policies_[k];
      crvios_decision* decision = buffers_[k].reset();
      const int32_t rc = policy.raw->decide(policy.raw, &context, decision);
      if (rc < 0 && rc != CRVIOS_ERR_BUFFER_TOO_SMALL) {
        policy_error(policy, "decide", rc);
        continue;
      }
      if (rc == CRVIOS_ERR_BUFFER_TOO_SMALL) message("policy " + policy.id + " wanted more than the host's buffers");
      answered[k] = true;
      for (uint32_t d = 0; d < buffers_[k].diagnostic_count(); ++d) {
        crvios_diagnostic& diag = buffers_[k].diagnostics[d];
        diag.key[CRVIOS_ID_SIZE - 1] = '\0';
        record.diagnostics += (record.diagnostics.empty() ? "" : ";") + policy.id + "." + diag.key + "=" +
                              number_text(diag.value);
      }
      if (buffers_[k].decision.drop != 0 && dropped_by.empty()) {
        const std::string why = buffers_[k].reason();
        dropped_by = policy.id + (why.empty() ? "" : ": " + why);
      }
    }
    bool drop = !dropped_by.empty();
    if (drop && status_ == CRVIOS_TRACKING_INITIALIZING) {
      drop = false;
      ++stats_.drops_refused_initializing;
      record.reason = "drop refused while initializing (" + dropped_by + ")";
    }
    std::string change_reasons;  // why the applied changes were asked for, for the run log
    for (size_t k = 0; k < p_.policies_.size(); ++k) {
      if (!answered[k]) continue;
      bool changed = false;
      for (uint32_t c = 0; c < buffers_[k].change_count(); ++c)
        if (apply_change("policy " + p_.policies_[k].id, buffers_[k].changes[c], &record.changes)) {
          ++record.changes_applied;
          changed = true;
        }
      if (changed)
        change_reasons += (change_reasons.empty() ? "" : "; ") + p_.policies_[k].id + ": " + buffers_[k].reason();
    }
    if (!drop && !change_reasons.empty())
      record.reason += (record.reason.empty() ? "" : "; ") + change_reasons;

    int64_t cpu_ns = 0;
    // Images are decoded only now that the frame is to be processed, so that
    // a drop saves the decode as well (it costs as much as the estimator).
    std::string load_error;
    const bool load_failed =
        !drop && event.images_deferred && (source_ == nullptr || !source_->load_images(event, load_error));
    if (drop) {
      record.outcome = FrameOutcome::Dropped;
      record.reason = dropped_by;
      ++stats_.frames_dropped_policy;
    } else if (load_failed) {
      record.outcome = FrameOutcome::Failed;
      record.reason = "images not loaded: " + load_error;
      ++stats_.frames_failed;
    } else {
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
      const int32_t rc = p_.estimator_->add_frame(p_.estimator_, &frame);
      cpu_ns = thread_cpu_ns() - cpu0;
      if (p_.config_.mode == profile::PlayerMode::Realtime) {
        const int64_t board_ns = p_.monitor_ != nullptr ? p_.monitor_->emulated_frame_wall_ns(cpu_ns) : cpu_ns;
        if (virtual_realtime()) {
          virtual_busy_ns_ = board_ns;
        } else if (board_ns > cpu_ns) {
          // An emulated slower board (resources mode virtual) takes longer
          // for this frame than this machine did: wait out the difference, so
          // that the queue fills and frames are lost as they would be there.
          std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(board_ns));
        }
      }
      record.frame_cpu_ns = cpu_ns;
      last_frame_cpu_ns_ = cpu_ns;
      if (rc < 0) {
        record.outcome = FrameOutcome::Failed;
        record.reason = "estimator refused the frame (" + status_text(rc) + "): " + error_text(p_.estimator_);
        ++stats_.frames_failed;
      } else {
        record.outcome = FrameOutcome::Processed;
        ++stats_.frames_processed;
      }
      crvios_frame_stats frame_stats{};
      frame_stats.struct_size = sizeof frame_stats;
      if (rc >= 0 && p_.estimator_->get_frame_stats(p_.estimator_, &frame_stats) == CRVIOS_OK) {
        record.has_stats = true;
        record.stats = frame_stats;
      }
      if (rc >= 0) p_.stage_times_.frame_times(event.t_ns, record.stage_ns);
      crvios_state state{};
      state.struct_size = sizeof state;
      const int32_t src = p_.estimator_->get_state(p_.estimator_, &state);
      if (src == CRVIOS_OK) {
        status_ = state.status;
        if (rc >= 0 && (state.flags & CRVIOS_STATE_POSE_VALID) != 0 && p_.observer_ != nullptr)
          p_.observer_->on_pose(state);
      } else if (src == CRVIOS_NOT_READY) {
        status_ = CRVIOS_TRACKING_INITIALIZING;
      }
    }
    record.status = status_;

    crvios_frame_outcome outcome{};
    outcome.struct_size = sizeof outcome;
    outcome.processed = drop || load_failed ? 0u : 1u;
    outcome.t_ns = event.t_ns;
    outcome.frame_index = event.frame_index;
    outcome.changes_applied = record.changes_applied;
    for (const auto& policy : p_.policies_) {
      const int32_t rc = policy.raw->frame_done(policy.raw, &outcome);
      if (rc < 0) policy_error(policy, "frame_done", rc);
    }
    if (drop)
      kappa_f_ = 0;
    else if (record.outcome == FrameOutcome::Processed)
      ++kappa_f_;
    kappa_p_ = record.changes_applied > 0 ? 0 : kappa_p_ + 1;
    after_frame(record, event.t_ns, cpu_ns);
  }

  Player& p_;
  SensorSource* source_ = nullptr;  ///< for deferred images (load_images), set by Player::run
  std::vector<DecisionBuffers> buffers_;
  PlayerStats stats_;
  uint32_t status_ = CRVIOS_TRACKING_INITIALIZING;
  uint32_t kappa_f_ = 0;
  uint32_t kappa_p_ = 0;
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
  std::exception_ptr failure_;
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
        queue.push_frame_or_lose(std::move(item), config_.queue_size);
      } else if (!queue.push_frame_waiting(std::move(item), config_.queue_size)) {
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
