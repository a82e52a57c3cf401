// Test fixtures for the policies: an estimator parameter list, a policy
// context, decision buffers, and a minimal host loop that owns the counters
// the way the player does (kappa_f: processed frames since the last drop;
// kappa_p: frames since the last applied change).
#pragma once

#include <crvios/crvios.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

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
  double& value(const std::string& pid) {
    for (size_t i = 0; i < params.size(); ++i)
      if (pid == params[i].id) return values[i];
    throw std::runtime_error("no param " + pid);
  }
};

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
  double diag(const std::string& key) const {
    for (uint32_t i = 0; i < d.diagnostic_count; ++i)
      if (key == diagnostics[i].key) return diagnostics[i].value;
    throw std::runtime_error("no diagnostic " + key);
  }
  bool has_change(const std::string& id, double* value = nullptr) const {
    for (uint32_t i = 0; i < d.change_count; ++i)
      if (id == changes[i].id) {
        if (value) *value = changes[i].value;
        return true;
      }
    return false;
  }
  std::string reason() const { return d.reason; }
};

/// The host's counters and frame bookkeeping.
struct Host {
  uint32_t kappa_f = 0, kappa_p = 0;
  uint64_t frame = 0;
  uint32_t status = CRVIOS_TRACKING_OK;
  crvios_frame_context context(const Estimator& e, int64_t t_ns) const {
    crvios_frame_context f{};
    f.struct_size = sizeof f;
    f.estimator_status = status;
    f.t_ns = t_ns;
    f.frame_index = frame;
    f.frames_since_drop = kappa_f;
    f.frames_since_param_change = kappa_p;
    f.estimator_param_count = static_cast<uint32_t>(e.values.size());
    f.estimator_values = e.values.data();
    f.last_frame_cpu_ns = -1;
    return f;
  }
  /// Applies a decision like the player: drop or process, changes applied.
  crvios_frame_outcome finish(Estimator& e, const Decision& d, int64_t t_ns) {
    crvios_frame_outcome o{};
    o.struct_size = sizeof o;
    o.processed = d.d.drop ? 0 : 1;
    o.t_ns = t_ns;
    o.frame_index = frame;
    for (uint32_t i = 0; i < d.d.change_count; ++i) e.value(d.changes[i].id) = d.changes[i].value;
    o.changes_applied = d.d.change_count;
    kappa_f = o.processed ? kappa_f + 1 : 0;
    kappa_p = d.d.change_count ? 0 : kappa_p + 1;
    ++frame;
    return o;
  }
};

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
