#include "subject.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "crvios/host/error.hpp"
#include "crvios/host/plugin_host/policy_chain.hpp"

namespace crvios::conformance {

using plugin_host::status_name;

namespace {

constexpr double kStreamSeconds = 3.0;
static_assert(kStreamSeconds <= kLongestImageStreamSeconds, "frames the suite does not prerender");

class EstimatorSubject : public Subject {
 public:
  explicit EstimatorSubject(plugin_host::EstimatorInstance e) : e_(std::move(e)) {}
  std::vector<crvios_param_info> params() const override { return e_.params(); }
  int32_t get(const char* id, double* value) const override { return e_.raw()->param_get(e_.raw(), id, value); }
  int32_t set(const char* id, double value) override { return e_.raw()->param_set(e_.raw(), id, value); }
  int32_t start() override { return e_.start(); }
  void stream(const Options& options, Findings& f, const std::function<void(size_t)>& between) override {
    SyntheticStream s(suite_calibration(), kStreamSeconds, options.seed);
    ReplayState rs;
    feed_estimator(e_, s, 0, s.items().size(), f, rs, between);
  }

 private:
  plugin_host::EstimatorInstance e_;
};

class PolicySubject : public Subject {
 public:
  explicit PolicySubject(plugin_host::PolicyInstance p) : p_(std::move(p)) {}
  std::vector<crvios_param_info> params() const override { return p_.params(); }
  int32_t get(const char* id, double* value) const override { return p_.raw()->param_get(p_.raw(), id, value); }
  int32_t set(const char* id, double value) override { return p_.raw()->param_set(p_.raw(), id, value); }
  int32_t start() override {
    const FakeEstimator est = canonical_estimator();
    const crvios_policy_context c = est.context();
    plugin_host::Decision initial;
    return p_.start(c, initial);
  }
  void stream(const Options& options, Findings& f, const std::function<void(size_t)>& between) override {
    drive_policy(p_, canonical_estimator(), options, f, false, between, false);
  }

 private:
  plugin_host::PolicyInstance p_;
};

}  // namespace

std::unique_ptr<Subject> make_subject(const plugin_host::PluginLibrary& lib, const PluginRef& ref) {
  if (ref.kind == CRVIOS_KIND_ESTIMATOR) return std::make_unique<EstimatorSubject>(make_estimator(lib, ref.id));
  return std::make_unique<PolicySubject>(make_policy(lib, ref.id));
}

void check_state_after_frame(const plugin_host::EstimatorInstance& e, int64_t t_ns, Findings& f, ReplayState& rs) {
  const std::string at = "after frame t=" + std::to_string(t_ns);
  crvios_state st;
  const int32_t status = e.get_state(st);
  if (status == CRVIOS_NOT_READY) {
    if (st.flags != 0 || st.status != CRVIOS_TRACKING_INITIALIZING)
      f.fail(at + ": get_state NOT_READY but flags/status not 0/INITIALIZING");
    return;
  }
  if (status != CRVIOS_OK) {
    f.fail(at + ": get_state returned " + status_name(status));
    return;
  }
  if (st.t_ns != t_ns)
    f.fail(at + ": state time " + std::to_string(st.t_ns) + " differs from the frame time");
  if (rs.states > 0 && st.t_ns <= rs.last_state_ns) f.fail(at + ": state time not after the previous state's");
  rs.last_state_ns = st.t_ns;
  ++rs.states;
  const auto finite = [](const double* v, int n) {
    for (int k = 0; k < n; ++k)
      if (!std::isfinite(v[k])) return false;
    return true;
  };
  if (st.flags & CRVIOS_STATE_POSE_VALID) {
    if (!finite(st.p_w_i, 3) || !finite(st.q_w_i, 4)) {
      f.fail(at + ": non-finite pose");
    } else {
      const double n = std::sqrt(st.q_w_i[0] * st.q_w_i[0] + st.q_w_i[1] * st.q_w_i[1] + st.q_w_i[2] * st.q_w_i[2] +
                                 st.q_w_i[3] * st.q_w_i[3]);
      if (std::abs(n - 1.0) >= 1e-6) f.fail(at + ": quaternion not unit (|q| = " + num(n) + ")");
    }
  } else {
    f.warn(at + ": get_state OK but CRVIOS_STATE_POSE_VALID not set");
  }
  if ((st.flags & CRVIOS_STATE_VELOCITY_VALID) && !finite(st.v_w_i, 3)) f.fail(at + ": non-finite velocity");
  if ((st.flags & CRVIOS_STATE_BIASES_VALID) && (!finite(st.bias_gyro, 3) || !finite(st.bias_accel, 3)))
    f.fail(at + ": non-finite biases");
  if ((st.flags & CRVIOS_STATE_COVARIANCE_VALID) && !finite(st.covariance_pose, 36))
    f.fail(at + ": non-finite covariance");
  if (st.status > CRVIOS_TRACKING_LOST) f.fail(at + ": unknown tracking status " + std::to_string(st.status));

  crvios_frame_stats stats;
  const int32_t ss = e.get_frame_stats(stats);
  if (ss == CRVIOS_OK && stats.t_ns != t_ns) f.fail(at + ": frame statistics carry time " + std::to_string(stats.t_ns));
  if (ss < 0) f.fail(at + ": get_frame_stats returned " + status_name(ss));
}

void feed_estimator(plugin_host::EstimatorInstance& e, SyntheticStream& s, size_t begin, size_t end, Findings& f,
                    ReplayState& rs, const std::function<void(size_t)>& between) {
  for (size_t k = begin; k < end && k < s.items().size(); ++k) {
    const SyntheticStream::Item& item = s.items()[k];
    if (!item.is_frame) {
      const int32_t st = e.add_imu(s.imu()[item.index]);
      if (st < 0) f.fail("add_imu(t=" + std::to_string(s.imu()[item.index].t_ns) + ") returned " + status_name(st) +
                         ": " + e.last_error());
      continue;
    }
    const crvios_frame& frame = s.frame(item.index);
    const int32_t st = e.add_frame(frame);
    ++rs.frames;
    if (st < 0) {
      f.fail("add_frame(t=" + std::to_string(frame.t_ns) + ") returned " + status_name(st) + ": " + e.last_error());
      continue;
    }
    if (rs.check_states) check_state_after_frame(e, frame.t_ns, f, rs);
    if (between) between(item.index);
  }
}

namespace {

std::string bits(double v) {
  uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  char out[20];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(b));
  return out;
}

std::string serialize(const plugin_host::Decision& d, int32_t status) {
  std::string s = "status=" + std::to_string(status) + " drop=" + (d.drop ? "1" : "0") + " reason=" + d.reason;
  for (const auto& c : d.changes) s += " change " + std::string(c.id) + "=" + bits(c.value);
  for (const auto& g : d.diagnostics) s += " diag " + std::string(g.key) + "=" + bits(g.value);
  return s;
}

// The host's acceptance of one requested change (policy.h: checked against
// the estimator's declared bounds).
bool acceptable(const FakeEstimator& est, const crvios_param_change& c, bool at_start, std::string* why) {
  const int i = est.find(c.id);
  if (i < 0) return *why = "undeclared parameter '" + std::string(c.id) + "'", false;
  const crvios_param_info& p = est.params[static_cast<size_t>(i)];
  if (!std::isfinite(c.value) || c.value < p.min_value || c.value > p.max_value)
    return *why = describe(c.id, c.value) + " outside [" + num(p.min_value) + ", " +
                  num(p.max_value) + "]",
           false;
  if (p.type == CRVIOS_PARAM_INTEGER && std::floor(c.value) != c.value)
    return *why = describe(c.id, c.value) + " not an integer", false;
  if (!at_start && p.mutability == CRVIOS_PARAM_BEFORE_START)
    return *why = "before-start parameter '" + std::string(c.id) + "' changed after start", false;
  return true;
}

}  // namespace

namespace {

/// The fake estimator as the chain's target: accepts what the host would
/// accept (declared, in bounds, integer, before-start only before start).
class FakeTarget : public plugin_host::ParamTarget {
 public:
  explicit FakeTarget(FakeEstimator& est) : est_(est) {}
  const std::string& id() const override { return est_.id; }
  std::vector<crvios_param_info> params() const override { return est_.params; }
  std::optional<double> get(const std::string& param_id) const override {
    const int i = est_.find(param_id.c_str());
    if (i < 0) return std::nullopt;
    return est_.values[static_cast<size_t>(i)];
  }
  int32_t set(const std::string& param_id, double value) override {
    crvios_param_change c{};
    std::snprintf(c.id, sizeof c.id, "%s", param_id.c_str());
    c.value = value;
    if (!acceptable(est_, c, !started, &error_)) return CRVIOS_ERR_OUT_OF_RANGE;
    est_.values[static_cast<size_t>(est_.find(c.id))] = value;
    return CRVIOS_OK;
  }
  std::string last_error() const override { return error_; }
  bool started = false;

 private:
  FakeEstimator& est_;
  std::string error_;
};

}  // namespace

DriveResult drive_policy(plugin_host::PolicyInstance& p, FakeEstimator est, const Options& options, Findings& f,
                         bool check_requests, const std::function<void(size_t)>& between, bool do_start,
                         uint32_t context_size) {
  constexpr double kSeconds = 12.0;
  constexpr uint64_t kInitializingFrames = 10;
  DriveResult r;
  SyntheticStream s(suite_calibration(), kSeconds, options.seed);
  // Every request is checked, also those of a dropped frame the chain
  // does not apply: the policy's requests are what the suite judges.
  const auto check = [&](const plugin_host::Decision& d, bool at_start, const std::string& at) {
    if (!check_requests) return;
    for (const auto& c : d.changes) {
      std::string why;
      if (!acceptable(est, c, at_start, &why)) f.fail(at + ": " + why);
    }
  };
  FakeTarget target(est);
  plugin_host::InstancePolicy link(p);
  plugin_host::PolicyChain chain(target, {&link}, [&](plugin_host::ChainEvent event, const std::string& text) {
    if (event != plugin_host::ChainEvent::ChangeRefused) f.fail(text);
  });
  if (do_start) {
    const crvios_cpu_spec cpu = est.cpu;
    std::vector<plugin_host::PolicyAnswer> initial;
    try {
      initial = chain.start(cpu, 20.0);
    } catch (const PluginError& e) {
      f.fail(e.what());
      return r;
    }
    r.log.push_back("start " + serialize(initial[0].decision, initial[0].status));
    check(initial[0].decision, true, "initial request at start");
    r.changes += chain.stats().param_changes_applied;
  }
  target.started = true;
  int64_t last_cpu = -1, last_busy = -1;
  int64_t next_resource_ns = s.t0_ns();
  for (const SyntheticStream::Item& item : s.items()) {
    if (!item.is_frame) {
      const crvios_imu_sample& imu = s.imu()[item.index];
      if (imu.t_ns >= next_resource_ns) {
        const double t = static_cast<double>(imu.t_ns - s.t0_ns()) * 1e-9;
        crvios_resource_sample rs{};
        rs.struct_size = sizeof rs;
        rs.t_ns = imu.t_ns;
        rs.core_usage_percent = 50.0 + 45.0 * std::sin(2.0 * 3.14159265358979 * t / 5.0);
        rs.process_usage_percent = 0.8 * rs.core_usage_percent;
        chain.add_resource(rs);
        next_resource_ns += 1000000000LL;
      }
      chain.add_imu(imu);
      continue;
    }
    const uint64_t index = item.index;
    plugin_host::ChainFrame frame;
    frame.t_ns = s.frame_times()[item.index];
    frame.frame_index = index;
    frame.estimator_status = index < kInitializingFrames ? CRVIOS_TRACKING_INITIALIZING : CRVIOS_TRACKING_OK;
    frame.last_frame_cpu_ns = last_cpu;
    frame.context_size = context_size;
    frame.queue_capacity = 3;
    frame.frames_waiting = index % 7 == 3 ? 1 : 0;
    frame.frame_period_ns = 50000000;
    frame.last_frame_busy_ns = last_busy;
    frame.last_pose_latency_ns = last_busy;
    // As a host giving poses before the back-end work: part of the frame.
    frame.last_frame_pose_cpu_ns = last_cpu > 0 ? last_cpu * 3 / 5 : last_cpu;
    const size_t applied_before = chain.stats().param_changes_applied;
    const plugin_host::ChainDecision d = chain.decide(frame);
    const plugin_host::PolicyAnswer& answer = d.answers[0];
    const std::string at = "frame " + std::to_string(index);
    r.log.push_back(at + " " + serialize(answer.decision, answer.status));
    check(answer.decision, false, at);
    r.changes += chain.stats().param_changes_applied - applied_before;
    if (d.drop_refused) ++r.drops_while_initializing;
    chain.finish(d, d.drop ? plugin_host::FrameFate::Dropped : plugin_host::FrameFate::Processed);
    ++r.frames;
    if (d.drop) {
      ++r.dropped;
    } else {
      last_cpu = 8000000 + static_cast<int64_t>(index % 5) * 1000000;
      const double t = static_cast<double>(frame.t_ns - s.t0_ns()) * 1e-9;
      last_busy = last_cpu * (t >= 4.0 && t < 8.0 ? 10 : 1);
    }
    if (between) between(item.index);
  }
  return r;
}

}  // namespace crvios::conformance
