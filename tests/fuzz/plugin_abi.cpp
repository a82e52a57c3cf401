// Harness of the host's side of the plugin ABI. A fake estimator and a fake
// policy, built here as C vtables, answer every call with what the fuzz
// input says: any status (documented or not), parameter descriptors with
// NaN ranges, strings without their NUL, absurd counts, error texts longer
// than the buffer, decisions whose counts exceed their capacities. The fakes
// keep the one rule a host cannot defend against: they write no byte beyond
// the buffers and sizes the host hands them.
//
// The host code then runs as the player and `crvios run` drive it: the
// instance wrappers (params, last_error, get_state), the profile's param
// check and set, the policy chain over both fakes, the stage-times extension
// and the divergence detector on the states.
#include <algorithm>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "crvios/host/error.hpp"
#include "crvios/host/plugin_host/instances.hpp"
#include "crvios/host/plugin_host/policy_chain.hpp"
#include "crvios/host/plugin_host/stage_times.hpp"
#include "crvios/host/profile/param_check.hpp"
#include "crvios/host/run/divergence.hpp"
#include "harness.hpp"

namespace crvios::fuzz {

namespace {

/// The fuzz input, consumed front to back; zeros once it is exhausted, so
/// that every call still gets an answer.
class Script {
 public:
  Script(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  uint32_t u32() {
    uint32_t v = 0;
    bytes(&v, sizeof v);
    return v;
  }
  void bytes(void* out, size_t n) {
    const size_t have = std::min(n, size_ - pos_);
    if (have > 0) std::memcpy(out, data_ + pos_, have);
    std::memset(static_cast<uint8_t*>(out) + have, 0, n - have);
    pos_ += have;
  }
  /// A status: mostly the documented ones, sometimes any int32.
  int32_t status() {
    const uint8_t b = byte();
    if (b < 200) return static_cast<int32_t>(b % 11) - 9;  // CRVIOS_ERR_INTERNAL .. CRVIOS_NOT_READY
    return static_cast<int32_t>(u32());
  }
  /// A count: small, or anything up to UINT32_MAX.
  uint32_t count() {
    const uint8_t b = byte();
    return b < 240 ? b % 12 : u32();
  }
  /// A double, with the values that break naive range code made likely.
  double real() {
    static const double special[] = {std::numeric_limits<double>::quiet_NaN(),
                                     std::numeric_limits<double>::infinity(),
                                     -std::numeric_limits<double>::infinity(),
                                     0.0, -0.0, 1.0, -1.0, 0.5, 100.0,
                                     std::numeric_limits<double>::max(),
                                     std::numeric_limits<double>::lowest(),
                                     std::numeric_limits<double>::denorm_min()};
    const uint8_t b = byte();
    if (b < 160) return special[b % (sizeof special / sizeof special[0])];
    double v = 0;
    bytes(&v, sizeof v);
    return v;
  }
  /// Fills a char buffer of `capacity`: a short id-like text with its NUL,
  /// or raw bytes up to the end with no NUL.
  void text(char* out, size_t capacity) {
    const uint8_t b = byte();
    if (b >= 224) {
      bytes(out, capacity);
      return;
    }
    static const char* const ids[] = {"frontend.max_features", "backend.max_iterations", "a", "", "x.y"};
    const char* id = ids[b % 5];
    std::memset(out, 0, capacity);
    std::strncpy(out, id, capacity - 1);
    if (b >= 160) out[std::min(capacity - 1, std::strlen(id))] = static_cast<char>('0' + b % 10);
  }
  bool exhausted() const { return pos_ >= size_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

/// What both fakes share: the vtable members of params.h and last_error.
struct Fake {
  Script* script = nullptr;
  crvios_stage_times_ext stage_ext{};
  bool has_stage_ext = false;
};

Fake& fake_of(const void* plugin_data) { return *static_cast<Fake*>(const_cast<void*>(plugin_data)); }

template <class V>
uint32_t fake_param_count(const V* self) {
  return fake_of(self->plugin_data).script->count();
}

template <class V>
int32_t fake_param_info(const V* self, uint32_t, crvios_param_info* out) {
  Script& s = *fake_of(self->plugin_data).script;
  const int32_t rc = s.status();
  if (out->struct_size < sizeof *out) return rc;
  if (s.byte() >= 200) {
    // Raw bytes over the whole struct the host offers, its struct_size too.
    s.bytes(out, sizeof *out);
    return rc;
  }
  out->type = s.byte() < 200 ? CRVIOS_PARAM_INTEGER : s.u32();
  out->mutability = s.byte() < 200 ? CRVIOS_PARAM_ONLINE : s.u32();
  s.text(out->id, sizeof out->id);
  s.text(out->name, sizeof out->name);
  s.text(out->unit, sizeof out->unit);
  out->min_value = s.real();
  out->max_value = s.real();
  out->default_value = s.real();
  return rc;
}

template <class V>
int32_t fake_param_get(const V* self, const char*, double* value) {
  Script& s = *fake_of(self->plugin_data).script;
  const int32_t rc = s.status();
  if (value != nullptr) *value = s.real();
  return rc;
}

template <class V>
int32_t fake_param_set(const V* self, const char*, double) {
  return fake_of(self->plugin_data).script->status();
}

template <class V>
uint32_t fake_last_error(const V* self, char* buffer, uint32_t buffer_size) {
  Script& s = *fake_of(self->plugin_data).script;
  // Any number of bytes up to the buffer, NUL or not; any claimed length.
  const uint32_t n = std::min<uint32_t>(buffer_size, s.count() * 97u);
  if (buffer != nullptr) s.bytes(buffer, n);
  return s.u32();
}

template <class V>
void fake_destroy(const V*) {}

template <class V>
void fill_common(V& v, Fake& fake) {
  v.struct_size = sizeof v;
  v.plugin_data = &fake;
  v.destroy = &fake_destroy<V>;
  v.param_count = &fake_param_count<V>;
  v.param_info = &fake_param_info<V>;
  v.param_get = &fake_param_get<V>;
  v.param_set = &fake_param_set<V>;
  v.last_error = &fake_last_error<V>;
}

// ------------------------------------------------------------- estimator

int32_t est_start(const crvios_estimator* self) { return fake_of(self->plugin_data).script->status(); }
int32_t est_add_imu(const crvios_estimator* self, const crvios_imu_sample*) {
  return fake_of(self->plugin_data).script->status();
}
int32_t est_add_frame(const crvios_estimator* self, const crvios_frame*) {
  return fake_of(self->plugin_data).script->status();
}
int32_t est_get_state(const crvios_estimator* self, crvios_state* out) {
  Script& s = *fake_of(self->plugin_data).script;
  const int32_t rc = s.status();
  const size_t n = std::min<size_t>(out->struct_size, sizeof *out);
  if (s.byte() >= 128) {
    s.bytes(out, n);
    return rc;
  }
  // Mostly plausible states, so that the detector's later criteria run.
  out->flags = s.byte();
  out->status = s.byte() % 4;
  out->t_ns = static_cast<int64_t>(s.u32()) * 1000;
  for (double& p : out->p_w_i) p = s.byte() < 200 ? (s.byte() - 128) * 0.1 : s.real();
  out->q_w_i[3] = 1.0;
  if (s.byte() >= 200)
    for (double& q : out->q_w_i) q = s.real();
  for (double& v : out->v_w_i) v = s.byte() < 200 ? (s.byte() - 128) * 0.5 : s.real();
  for (int k = 0; k < 6; ++k) out->covariance_pose[7 * k] = s.byte() < 200 ? s.byte() * 0.01 : s.real();
  return rc;
}
int32_t est_get_frame_stats(const crvios_estimator* self, crvios_frame_stats* out) {
  Script& s = *fake_of(self->plugin_data).script;
  const int32_t rc = s.status();
  s.bytes(out, std::min<size_t>(out->struct_size, sizeof *out));
  return rc;
}

uint32_t stage_count(const crvios_estimator* self) { return fake_of(self->plugin_data).script->count(); }
int32_t stage_info(const crvios_estimator* self, uint32_t, crvios_stage_info* out) {
  Script& s = *fake_of(self->plugin_data).script;
  const int32_t rc = s.byte() < 200 ? CRVIOS_OK : s.status();
  s.text(out->name, sizeof out->name);
  s.text(out->description, sizeof out->description);
  return rc;
}
int32_t stage_last_frame(const crvios_estimator* self, int64_t* t_ns, int64_t* stage_ns, uint32_t capacity) {
  Script& s = *fake_of(self->plugin_data).script;
  const int32_t rc = s.status();
  if (t_ns != nullptr) *t_ns = s.byte() < 128 ? 0 : static_cast<int64_t>(s.u32());
  if (stage_ns != nullptr) s.bytes(stage_ns, sizeof *stage_ns * capacity);
  return rc;
}

const void* est_get_extension(const crvios_estimator* self, const char* id) {
  Fake& fake = fake_of(self->plugin_data);
  if (!fake.has_stage_ext || std::strcmp(id, CRVIOS_EXT_STAGE_TIMES) != 0) return nullptr;
  return &fake.stage_ext;
}

// ---------------------------------------------------------------- policy

/// A decision as a careless or hostile policy fills one: counts and
/// capacities of its choice, entries only within the buffers offered.
int32_t fill_decision(Script& s, crvios_decision* out) {
  const int32_t rc = s.status();
  const uint32_t change_room = out->changes == nullptr ? 0 : out->change_capacity;
  const uint32_t diagnostic_room = out->diagnostics == nullptr ? 0 : out->diagnostic_capacity;
  out->drop = s.byte() < 200 ? s.byte() % 2 : s.u32();
  s.text(out->reason, sizeof out->reason);
  const uint32_t changes = s.count();
  for (uint32_t i = 0; i < std::min(changes, change_room); ++i) {
    s.text(out->changes[i].id, sizeof out->changes[i].id);
    out->changes[i].value = s.real();
  }
  const uint32_t diagnostics = s.count();
  for (uint32_t i = 0; i < std::min(diagnostics, diagnostic_room); ++i) {
    s.text(out->diagnostics[i].key, sizeof out->diagnostics[i].key);
    out->diagnostics[i].value = s.real();
  }
  out->change_count = changes;
  out->diagnostic_count = diagnostics;
  if (s.byte() >= 240) out->change_capacity = s.u32();
  if (s.byte() >= 240) out->diagnostic_capacity = s.u32();
  return rc;
}

int32_t pol_start(const crvios_policy* self, const crvios_policy_context*, crvios_decision* initial) {
  return fill_decision(*fake_of(self->plugin_data).script, initial);
}
int32_t pol_decide(const crvios_policy* self, const crvios_frame_context*, crvios_decision* out) {
  return fill_decision(*fake_of(self->plugin_data).script, out);
}
int32_t pol_add_imu(const crvios_policy* self, const crvios_imu_sample*) {
  return fake_of(self->plugin_data).script->status();
}
int32_t pol_add_resource(const crvios_policy* self, const crvios_resource_sample*) {
  return fake_of(self->plugin_data).script->status();
}
int32_t pol_frame_done(const crvios_policy* self, const crvios_frame_outcome*) {
  return fake_of(self->plugin_data).script->status();
}

// ------------------------------------------------------------------ host

/// What `crvios run` does with a profile section's params
/// (run/profile_plugins.cpp): check them against the descriptors, set them.
template <class Instance>
void check_and_set(Instance& instance, Script& s) {
  profile::PluginSection section;
  section.plugin = "fake";
  section.json_path = "/estimator";
  for (const crvios_param_info& info : instance.params()) {
    (void)plugin_host::to_descriptor(info);
    if (s.byte() % 2 == 0) section.params[info.id] = s.real();
  }
  if (s.byte() % 4 == 0) section.params["no.such.param"] = 1.0;
  const auto issues = profile::check_params(section, instance.params(), "fuzz.json");
  try {
    profile::throw_if_any(issues);
  } catch (const InputError&) {
  }
  if (!issues.empty()) return;
  for (const auto& [id, value] : section.params) {
    const int32_t rc = instance.set_param(id, value);
    if (rc != CRVIOS_OK) (void)(plugin_host::status_name(rc) + instance.last_error());
  }
}

}  // namespace

int plugin_abi(const uint8_t* data, size_t size) {
  Script script(data, size);
  Fake est_fake, pol_fake;
  est_fake.script = pol_fake.script = &script;

  crvios_estimator est{};
  fill_common(est, est_fake);
  est.start = &est_start;
  est.add_imu = &est_add_imu;
  est.add_frame = &est_add_frame;
  est.get_state = &est_get_state;
  est.get_frame_stats = &est_get_frame_stats;
  est.get_extension = &est_get_extension;
  est_fake.has_stage_ext = script.byte() % 2 == 1;
  est_fake.stage_ext.struct_size = sizeof est_fake.stage_ext;
  est_fake.stage_ext.stage_count = &stage_count;
  est_fake.stage_ext.stage_info = &stage_info;
  est_fake.stage_ext.last_frame = &stage_last_frame;

  crvios_policy pol{};
  fill_common(pol, pol_fake);
  pol.start = &pol_start;
  pol.add_imu = &pol_add_imu;
  pol.add_resource = &pol_add_resource;
  pol.decide = &pol_decide;
  pol.frame_done = &pol_frame_done;

  try {
    plugin_host::EstimatorInstance estimator(nullptr, &est, "fake_estimator");
    plugin_host::PolicyInstance policy(nullptr, &pol, "fake_policy");
    check_and_set(estimator, script);
    check_and_set(policy, script);
    (void)estimator.last_error();

    plugin_host::StageTimes stages(estimator.raw());
    plugin_host::EstimatorTarget target(estimator);
    plugin_host::InstancePolicy chain_policy(policy);
    plugin_host::PolicyChain chain(target, {&chain_policy}, [](plugin_host::ChainEvent, const std::string&) {});
    crvios_cpu_spec cpu{};
    cpu.struct_size = sizeof cpu;
    cpu.cores = 2;
    cpu.freq_max_ghz = cpu.freq_min_ghz = 2.0;
    (void)chain.start(cpu, 20.0);
    if (estimator.start() < 0) (void)estimator.last_error();

    profile::DivergenceSettings settings;
    run::DivergenceDetector detector(settings);
    uint32_t tracking = CRVIOS_TRACKING_INITIALIZING;
    for (uint64_t frame = 0; frame < 16 && !script.exhausted(); ++frame) {
      const int64_t t_ns = static_cast<int64_t>(frame) * 50'000'000;
      plugin_host::ChainFrame chain_frame;
      chain_frame.t_ns = t_ns;
      chain_frame.frame_index = frame;
      chain_frame.estimator_status = tracking;
      const plugin_host::ChainDecision decision = chain.decide(chain_frame);
      if (decision.drop) {
        chain.finish(decision, plugin_host::FrameFate::Dropped);
        continue;
      }
      crvios_frame abi_frame{};
      abi_frame.struct_size = sizeof abi_frame;
      abi_frame.t_ns = t_ns;
      const int32_t rc = estimator.add_frame(abi_frame);
      chain.finish(decision, rc < 0 ? plugin_host::FrameFate::Refused : plugin_host::FrameFate::Processed);
      if (rc < 0) {
        (void)(plugin_host::status_name(rc) + estimator.last_error());
        continue;
      }
      std::vector<int64_t> stage_ns;
      (void)stages.frame_times(t_ns, stage_ns);
      crvios_frame_stats stats{};
      (void)estimator.get_frame_stats(stats);
      crvios_state state{};
      if (estimator.get_state(state) == CRVIOS_OK) {
        tracking = state.status;
        if (detector.check(state, t_ns, frame)) detector.restart();
      }
    }
  } catch (const PluginError&) {
  } catch (const InputError&) {
  }
  return 0;
}

}  // namespace crvios::fuzz
