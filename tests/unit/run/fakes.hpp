// In-process fake estimator, policy, monitor and source for player tests.
#pragma once

#include <crvios/sdk/plugin.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include "crvios/host/plugin_host/instances.hpp"
#include "crvios/host/resources/monitor.hpp"
#include "crvios/host/run/player.hpp"

namespace fakes {

/// Stays INITIALIZING for `init_frames` processed frames, then OK; the pose
/// x is the number of processed frames. Config: {"init_frames": n,
/// "sleep_ms": per-frame sleep, "busy_us": per-frame busy loop, "fail_start": bool,
/// "warm": bool (has crvios.warm_start/1: x then continues from the given
/// state's), "jump_at": n (the n-th processed frame's x jumps by 1e6 m),
/// "back_busy_us": n (has crvios.pose_first/1: split, a frame's busy_us is
/// its front-end and n more its back-end work; x is half a metre short
/// while that work waits)}.
class Estimator : public crvios::sdk::Estimator {
 public:
  static Estimator*& last() {
    static Estimator* instance = nullptr;
    return instance;
  }
  explicit Estimator(const crvios_estimator_config& config) : crvios::sdk::Estimator(config) {
    const auto j = nlohmann::json::parse(config.config_json);
    init_frames = j.value("init_frames", 0);
    sleep_ms = j.value("sleep_ms", 0);
    busy_us = j.value("busy_us", 0);
    fail_start = j.value("fail_start", false);
    warm_capable = j.value("warm", false);
    jump_at = j.value("jump_at", -1);
    back_busy_us = j.value("back_busy_us", -1);
    declare_param({"frontend.max_features", "features", "", 10, 500, 150, true, true});
    declare_param({"backend.window_size", "window", "", 2, 30, 10, true, false});
    declare_param({"fake.gain", "gain", "", 0, 1, 0.5, false, true});
    declare_param({"fake.fixed", "fixed", "", 0, 1, 0, false, false});
    last() = this;
  }
  int32_t on_start() override {
    if (fail_start) return fail("fake refuses to start", CRVIOS_ERR_BAD_CONFIG);
    window_at_start = params().value("backend.window_size");
    features_at_start = params().value("frontend.max_features");
    return CRVIOS_OK;
  }
  int32_t on_imu(const crvios_imu_sample& s) override {
    imu_times.push_back(s.t_ns);
    return CRVIOS_OK;
  }
  bool has_warm_start() const override { return warm_capable; }
  int32_t on_warm_start(const crvios_warm_state& s) override {
    warm = s;
    return CRVIOS_OK;
  }
  static void busy_for(int us) {
    if (us <= 0) return;
    const auto end = std::chrono::steady_clock::now() + std::chrono::microseconds(us);
    volatile double x = 0;
    while (std::chrono::steady_clock::now() < end) x = x + 1.0;
  }
  bool has_pose_first() const override { return back_busy_us >= 0; }
  uint32_t on_pending_frames() const override { return pending ? 1u : 0u; }
  int32_t on_solve_pending() override {
    busy_for(back_busy_us);
    pending = false;
    ++solves;
    return CRVIOS_OK;
  }
  int32_t on_frame(const crvios_frame& f) override {
    if (sleep_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms));
    busy_for(busy_us);
    if (split()) {
      pending = true;
    } else {
      busy_for(back_busy_us);
    }
    frame_times.push_back(f.t_ns);
    features_seen.push_back(params().value("frontend.max_features"));
    last_t = f.t_ns;
    return CRVIOS_OK;
  }
  int32_t on_state(crvios_state& out) override {
    if (frame_times.empty()) return CRVIOS_NOT_READY;
    out.t_ns = last_t;
    out.status = frame_times.size() <= static_cast<size_t>(init_frames) ? CRVIOS_TRACKING_INITIALIZING
                                                                          : CRVIOS_TRACKING_OK;
    out.flags = out.status == CRVIOS_TRACKING_OK ? CRVIOS_STATE_POSE_VALID : 0u;
    out.p_w_i[0] = (warm ? warm->p_w_i[0] : 0.0) + static_cast<double>(frame_times.size()) +
                   (static_cast<int>(frame_times.size()) == jump_at ? 1e6 : 0.0) - (pending ? 0.5 : 0.0);
    out.q_w_i[3] = 1;
    return CRVIOS_OK;
  }
  int32_t on_frame_stats(crvios_frame_stats& out) override {
    out.t_ns = last_t;
    out.features_detected = 100;
    out.features_tracked = 80;
    out.features_stereo_matched = 60;
    out.features_used = 40;
    out.window_states = 5;
    out.iterations = 3;
    out.frontend_ns = 1000;
    out.backend_ns = 2000;
    return CRVIOS_OK;
  }

  int init_frames = 0, sleep_ms = 0, busy_us = 0, jump_at = -1, back_busy_us = -1;
  bool pending = false;
  int solves = 0;
  bool fail_start = false, warm_capable = false;
  std::optional<crvios_warm_state> warm;  ///< the warm start given
  double window_at_start = -1, features_at_start = -1;
  std::vector<int64_t> imu_times, frame_times;
  std::vector<double> features_seen;
  int64_t last_t = 0;
};

/// Scripted policy. Config: {"drop": [frame indices], "changes": {"<index>":
/// {"id": value}}, "initial": {"id": value}, "reason": text}.
class Policy : public crvios::sdk::Policy {
 public:
  static std::vector<Policy*>& all() {
    static std::vector<Policy*> instances;
    return instances;
  }
  explicit Policy(const crvios_policy_config& config) : crvios::sdk::Policy(config) {
    const auto j = nlohmann::json::parse(config.config_json);
    for (const auto& d : j.value("drop", nlohmann::json::array())) drop.insert(d.get<uint64_t>());
    if (j.contains("changes"))
      for (const auto& [k, v] : j["changes"].items())
        for (const auto& [id, value] : v.items()) changes[std::stoull(k)][id] = value.get<double>();
    if (j.contains("initial"))
      for (const auto& [id, value] : j["initial"].items()) initial[id] = value.get<double>();
    reason = j.value("reason", std::string("scripted"));
    all().push_back(this);
  }
  int32_t on_start(const crvios_policy_context& c, crvios_decision& d) override {
    context = c;
    for (uint32_t i = 0; i < c.estimator_param_count; ++i) {
      start_ids.emplace_back(c.estimator_params[i].id);
      start_values.push_back(c.estimator_values[i]);
    }
    for (const auto& [id, value] : initial) crvios::sdk::add_change(d, id, value);
    return CRVIOS_OK;
  }
  int32_t on_imu(const crvios_imu_sample& s) override {
    imu_times.push_back(s.t_ns);
    return CRVIOS_OK;
  }
  int32_t on_resource(const crvios_resource_sample& s) override {
    resources.push_back(s);
    return CRVIOS_OK;
  }
  int32_t on_decide(const crvios_frame_context& f, crvios_decision& d) override {
    contexts.push_back(f);
    values_seen.emplace_back(f.estimator_values, f.estimator_values + f.estimator_param_count);
    if (drop.count(f.frame_index) != 0) {
      d.drop = 1;
      crvios::sdk::set_reason(d, reason + " " + std::to_string(f.frame_index));
    }
    auto it = changes.find(f.frame_index);
    if (it != changes.end())
      for (const auto& [id, value] : it->second) crvios::sdk::add_change(d, id, value);
    crvios::sdk::add_diagnostic(d, "index", static_cast<double>(f.frame_index));
    return CRVIOS_OK;
  }
  int32_t on_frame_done(const crvios_frame_outcome& o) override {
    outcomes.push_back(o);
    return CRVIOS_OK;
  }

  std::set<uint64_t> drop;
  std::map<uint64_t, std::map<std::string, double>> changes;
  std::map<std::string, double> initial;
  std::string reason;
  crvios_policy_context context{};
  std::vector<std::string> start_ids;
  std::vector<double> start_values;
  std::vector<int64_t> imu_times;
  std::vector<crvios_resource_sample> resources;
  std::vector<crvios_frame_context> contexts;
  std::vector<std::vector<double>> values_seen;
  std::vector<crvios_frame_outcome> outcomes;
};

/// A sample every `every` polls with chi = number of polls so far.
class Monitor : public crvios::resources::ResourceMonitor {
 public:
  explicit Monitor(int every = 5) : every_(every) {}
  crvios_cpu_spec cpu_spec() const override {
    crvios_cpu_spec s{};
    s.struct_size = sizeof s;
    s.cores = 4;
    s.freq_max_ghz = 1.5;
    s.freq_min_ghz = 0.6;
    return s;
  }
  bool pin_current_thread() override {
    pinned_thread = std::this_thread::get_id();
    return true;
  }
  std::optional<crvios_resource_sample> poll(int64_t t_ns, int64_t frame_cpu_ns) override {
    polls.emplace_back(t_ns, frame_cpu_ns);
    if ((polls.size() - 1) % static_cast<size_t>(every_) != 0) return std::nullopt;
    crvios_resource_sample s{};
    s.struct_size = sizeof s;
    s.t_ns = t_ns;
    s.core_usage_percent = static_cast<double>(polls.size());
    s.process_usage_percent = 1;
    return s;
  }
  bool stress_active() const override { return polls.size() > 10; }
  /// board_ns > 0: every processed frame takes the monitored CPU that long.
  int64_t emulated_frame_wall_ns(int64_t frame_cpu_ns) const override {
    return board_ns > 0 ? board_ns : std::llround(static_cast<double>(frame_cpu_ns) * board_scale);
  }

  int64_t board_ns = 0;
  double board_scale = 1.0;  ///< with board_ns 0: the board's time per CPU ns
  std::thread::id pinned_thread;
  std::vector<std::pair<int64_t, int64_t>> polls;

 private:
  int every_;
};

/// frames at `frame_period_ns`, `imu_per_frame` IMU samples between them.
class Source : public crvios::run::SensorSource {
 public:
  Source(size_t frames, int64_t frame_period_ns, int imu_per_frame, int width = 8, int height = 4)
      : frames_(frames), period_(frame_period_ns), imu_per_frame_(imu_per_frame), width_(width), height_(height) {}
  bool next(crvios::run::SensorEvent& out) override {
    const size_t per = static_cast<size_t>(imu_per_frame_) + 1;
    if (i_ >= frames_ * per) return false;
    const size_t frame = i_ / per, k = i_ % per;
    const int64_t t = 1000000000LL + static_cast<int64_t>(frame) * period_ +
                      static_cast<int64_t>(k) * period_ / static_cast<int64_t>(per);
    ++i_;
    out.t_ns = t;
    if (k + 1 < per) {
      out.kind = crvios::run::SensorEvent::Kind::Imu;
      out.imu = crvios_imu_sample{};
      out.imu.struct_size = sizeof out.imu;
      out.imu.t_ns = t;
      out.imu.accel_i[2] = 9.81;
      out.images.clear();
    } else {
      out.kind = crvios::run::SensorEvent::Kind::Frame;
      out.frame_index = frame;
      out.images = {cv::Mat(height_, width_, CV_8UC1, cv::Scalar(7))};
    }
    return true;
  }
  size_t frame_count() const override { return frames_; }

 private:
  size_t frames_;
  int64_t period_;
  int imu_per_frame_;
  int width_, height_;
  size_t i_ = 0;
};

inline crvios_calibration calibration() {
  crvios_calibration c{};
  c.struct_size = sizeof c;
  c.camera_count = 1;
  c.cameras[0].struct_size = sizeof c.cameras[0];
  c.cameras[0].width = 8;
  c.cameras[0].height = 4;
  c.cameras[0].rate_hz = 20;
  return c;
}

/// A Source whose frames come with images_deferred; load_images fails for
/// the frame indices in `unreadable` and records every call.
class DeferredSource : public Source {
 public:
  using Source::Source;
  bool next(crvios::run::SensorEvent& out) override {
    if (!Source::next(out)) return false;
    if (out.kind == crvios::run::SensorEvent::Kind::Frame) {
      out.images.clear();
      out.images_deferred = true;
    }
    return true;
  }
  bool load_images(crvios::run::SensorEvent& event, std::string& error) override {
    loaded.push_back(event.frame_index);
    if (unreadable.count(event.frame_index) != 0) {
      error = "unreadable";
      return false;
    }
    event.images = {cv::Mat(4, 8, CV_8UC1, cv::Scalar(7))};
    event.images_deferred = false;
    return true;
  }
  std::set<uint64_t> unreadable;
  std::vector<uint64_t> loaded;  ///< frame indices load_images was called for
};

/// The fakes as the host's instances (made through the SDK glue, so the
/// player sees real vtables): estimator "fake", policies "p0", "p1", ...
struct Instances {
  crvios_calibration calib = calibration();
  crvios::plugin_host::EstimatorInstance estimator;
  std::vector<crvios::plugin_host::PolicyInstance> policies;
  Instances(const std::string& estimator_config, const std::vector<std::string>& policy_configs) {
    Policy::all().clear();
    crvios_estimator_config ec{};
    ec.struct_size = sizeof ec;
    ec.config_json = estimator_config.c_str();
    ec.calibration = &calib;
    estimator = crvios::plugin_host::EstimatorInstance(nullptr, crvios::sdk::detail::make_estimator<Estimator>(ec),
                                                       "fake");
    for (const auto& pc : policy_configs) {
      crvios_policy_config c{};
      c.struct_size = sizeof c;
      c.config_json = pc.c_str();
      policies.emplace_back(nullptr, crvios::sdk::detail::make_policy<Policy>(c),
                            "p" + std::to_string(policies.size()));
    }
  }
};

/// Records everything the player reports.
struct Recorder : crvios::run::PlayerObserver {
  std::vector<std::string> logged;
  std::vector<crvios::run::FrameRecord> frames;
  std::vector<crvios_state> poses;
  std::vector<std::string> messages;
  void on_start(const std::vector<std::string>& ids) override { logged = ids; }
  void on_frame(const crvios::run::FrameRecord& r) override { frames.push_back(r); }
  void on_pose(const crvios_state& s) override { poses.push_back(s); }
  void on_message(const std::string& m) override { messages.push_back(m); }
};

}  // namespace fakes
