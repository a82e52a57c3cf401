// Test fixtures for the policies: an estimator parameter table, a policy
// context, decision buffers for calling a policy class directly, and the
// host's policy chain (crvios/host/plugin_host/policy_chain.hpp, the rules
// and counters the player uses) driving the policy classes through a thin
// adapter.
#pragma once

#include <crvios/crvios.h>
#include <crvios/sdk/plugin.hpp>

#include <cstring>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "crvios/host/plugin_host/policy_chain.hpp"

namespace test {

inline crvios_param_info param(const char* id, double lo, double hi, double def, bool integer, bool online) {
  crvios_param_info p{};
  p.struct_size = sizeof p;
  p.type = integer ? CRVIOS_PARAM_INTEGER : CRVIOS_PARAM_REAL;
  p.mutability = online ? CRVIOS_PARAM_ONLINE : CRVIOS_PARAM_BEFORE_START;
  std::strncpy(p.id, id, sizeof p.id - 1);
  p.min_value = lo;
  p.max_value = hi;
  p.default_value = def;
  return p;
}

/// An msckf-like estimator: the canonical ids with S-MSCKF-like ranges.
inline std::vector<crvios_param_info> msckf_params(bool iterations_online = true) {
  return {param("frontend.max_features", 20, 400, 200, true, true),
          param("frontend.grid_rows", 1, 10, 4, true, false),
          param("frontend.grid_cols", 1, 10, 5, true, false),
          param("backend.max_iterations", 1, 30, 10, true, iterations_online),
          param("frontend.image_scale", 0.25, 1.0, 1.0, false, false)};
}

struct Estimator {
  std::string id = "msckf";
  std::vector<crvios_param_info> params = msckf_params();
  std::vector<double> values;
  crvios_cpu_spec cpu{sizeof(crvios_cpu_spec), 2, 1.7, 0.8};
  Estimator() { reset_values(); }
  void reset_values() {
    values.clear();
    for (const auto& p : params) values.push_back(p.default_value);
  }
  crvios_policy_context context() const {
    crvios_policy_context c{};
    c.struct_size = sizeof c;
    c.estimator_param_count = static_cast<uint32_t>(params.size());
    c.cpu = cpu;
    c.estimator_id = id.c_str();
    c.estimator_params = params.data();
    c.estimator_values = values.data();
    c.frame_rate_hz = 20;
    return c;
  }
  /// Index of `pid`, -1 when not declared.
  long find(const std::string& pid) const {
    for (size_t i = 0; i < params.size(); ++i)
      if (pid == params[i].id) return static_cast<long>(i);
    return -1;
  }
  double& value(const std::string& pid) {
    const long i = find(pid);
    if (i < 0) throw std::runtime_error("no param " + pid);
    return values[static_cast<size_t>(i)];
  }
};

/// An Estimator as the chain's target: accepts a declared parameter within
/// its bounds.
class Target final : public crvios::plugin_host::ParamTarget {
 public:
  explicit Target(Estimator& e) : e_(&e) {}
  const std::string& id() const override { return e_->id; }
  std::vector<crvios_param_info> params() const override { return e_->params; }
  std::optional<double> get(const std::string& pid) const override {
    const long i = e_->find(pid);
    if (i < 0) return std::nullopt;
    return e_->values[static_cast<size_t>(i)];
  }
  int32_t set(const std::string& pid, double v) override {
    const long i = e_->find(pid);
    if (i < 0) return CRVIOS_ERR_UNKNOWN_ID;
    const crvios_param_info& p = e_->params[static_cast<size_t>(i)];
    if (!(v >= p.min_value && v <= p.max_value)) return CRVIOS_ERR_OUT_OF_RANGE;
    e_->values[static_cast<size_t>(i)] = v;
    return CRVIOS_OK;
  }
  std::string last_error() const override { return ""; }

 private:
  Estimator* e_;
};

inline double diag(const crvios::plugin_host::Decision& d, const std::string& key) {
  for (const auto& g : d.diagnostics)
    if (key == g.key) return g.value;
  throw std::runtime_error("no diagnostic " + key);
}
inline bool has_change(const crvios::plugin_host::Decision& d, const std::string& id, double* value = nullptr) {
  for (const auto& c : d.changes)
    if (id == c.id) {
      if (value) *value = c.value;
      return true;
    }
  return false;
}

/// Buffers for calling a policy class's on_start / on_decide directly.
struct Decision {
  crvios_decision d{};
  crvios_param_change changes[16]{};
  crvios_diagnostic diagnostics[32]{};
  Decision() { reset(); }
  void reset() {
    d = crvios_decision{};
    d.struct_size = sizeof d;
    d.changes = changes;
    d.change_capacity = 16;
    d.diagnostics = diagnostics;
    d.diagnostic_capacity = 32;
  }
  crvios::plugin_host::Decision content() const { return crvios::plugin_host::to_decision(d); }
  double diag(const std::string& key) const { return test::diag(content(), key); }
  bool has_change(const std::string& id, double* value = nullptr) const {
    return test::has_change(content(), id, value);
  }
  std::string reason() const { return content().reason; }
};

/// A policy class in the chain (not owned).
class LogicPolicy final : public crvios::plugin_host::ChainPolicy {
 public:
  LogicPolicy(crvios::sdk::Policy& policy, std::string id) : p_(&policy), id_(std::move(id)) {}
  const std::string& id() const override { return id_; }
  int32_t start(const crvios_policy_context& context, crvios::plugin_host::Decision& initial) override {
    return call(initial, [&](crvios_decision& d) { return p_->on_start(context, d); });
  }
  int32_t add_imu(const crvios_imu_sample& s) override { return p_->on_imu(s); }
  int32_t add_resource(const crvios_resource_sample& s) override { return p_->on_resource(s); }
  int32_t decide(const crvios_frame_context& frame, crvios::plugin_host::Decision& out) override {
    return call(out, [&](crvios_decision& d) { return p_->on_decide(frame, d); });
  }
  int32_t frame_done(const crvios_frame_outcome& o) override { return p_->on_frame_done(o); }
  std::string last_error() const override {
    char text[256] = "";
    p_->copy_error(text, sizeof text);
    return text;
  }

 private:
  template <class F>
  static int32_t call(crvios::plugin_host::Decision& out, F&& f) {
    crvios::plugin_host::DecisionBuffers b;
    const int32_t status = f(b.abi());
    out = b.decision();
    return status;
  }
  crvios::sdk::Policy* p_;
  std::string id_;
};

/// Another policy of the profile that drops the frames `drops(k)` says
/// (k counts the frames decided on).
class ScriptedDropper final : public crvios::plugin_host::ChainPolicy {
 public:
  explicit ScriptedDropper(std::function<bool(uint64_t)> drops) : drops_(std::move(drops)) {}
  const std::string& id() const override { return id_; }
  int32_t start(const crvios_policy_context&, crvios::plugin_host::Decision&) override { return CRVIOS_OK; }
  int32_t add_imu(const crvios_imu_sample&) override { return CRVIOS_OK; }
  int32_t add_resource(const crvios_resource_sample&) override { return CRVIOS_OK; }
  int32_t decide(const crvios_frame_context& frame, crvios::plugin_host::Decision& out) override {
    out = {};
    out.drop = drops_(frame.frame_index);
    return CRVIOS_OK;
  }
  int32_t frame_done(const crvios_frame_outcome&) override { return CRVIOS_OK; }
  std::string last_error() const override { return ""; }

 private:
  std::function<bool(uint64_t)> drops_;
  std::string id_ = "scripted";
};

/// The host around policies: the chain over an Estimator, frames counted
/// from 0, each processed unless dropped. The estimator's status is
/// `status` (OK unless a test says otherwise).
struct Host {
  Host(Estimator& e, std::vector<crvios::plugin_host::ChainPolicy*> policies)
      : target(e), chain(target, std::move(policies)) {}
  std::vector<crvios::plugin_host::PolicyAnswer> start(const Estimator& e) { return chain.start(e.cpu, 20); }
  /// One frame at t_ns: decide, then finish as processed unless dropped.
  crvios::plugin_host::ChainDecision step(int64_t t_ns) {
    crvios::plugin_host::ChainDecision d =
        chain.decide(crvios::plugin_host::ChainFrame{t_ns, frame, status, -1});
    chain.finish(d, d.drop ? crvios::plugin_host::FrameFate::Dropped : crvios::plugin_host::FrameFate::Processed);
    ++frame;
    return d;
  }
  Target target;
  crvios::plugin_host::PolicyChain chain;
  uint64_t frame = 0;
  uint32_t status = CRVIOS_TRACKING_OK;
};

/// A frame context with given counters, for calling a policy class's
/// on_decide directly.
inline crvios_frame_context frame_context(const Estimator& e, int64_t t_ns, uint32_t kappa_f, uint32_t kappa_p,
                                          uint32_t status = CRVIOS_TRACKING_OK) {
  crvios_frame_context f{};
  f.struct_size = sizeof f;
  f.estimator_status = status;
  f.t_ns = t_ns;
  f.frames_since_drop = kappa_f;
  f.frames_since_param_change = kappa_p;
  f.estimator_param_count = static_cast<uint32_t>(e.values.size());
  f.estimator_values = e.values.data();
  f.last_frame_cpu_ns = -1;
  return f;
}

inline crvios_imu_sample imu(int64_t t_ns, double wx, double wy, double wz, double ax, double ay, double az) {
  crvios_imu_sample s{};
  s.struct_size = sizeof s;
  s.t_ns = t_ns;
  s.gyro_i[0] = wx;
  s.gyro_i[1] = wy;
  s.gyro_i[2] = wz;
  s.accel_i[0] = ax;
  s.accel_i[1] = ay;
  s.accel_i[2] = az;
  return s;
}

inline crvios_resource_sample chi_sample(int64_t t_ns, double chi) {
  crvios_resource_sample r{};
  r.struct_size = sizeof r;
  r.t_ns = t_ns;
  r.core_usage_percent = chi;
  return r;
}

inline crvios_policy_config config(const char* json) {
  crvios_policy_config c{};
  c.struct_size = sizeof c;
  c.config_json = json;
  return c;
}

}  // namespace test
