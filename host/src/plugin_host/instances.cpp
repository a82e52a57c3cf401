#include "crvios/host/plugin_host/instances.hpp"

#include <algorithm>
#include <cstring>

#include "crvios/host/error.hpp"
#include "crvios/host/plugin_host/plugin_library.hpp"

namespace crvios::plugin_host {

std::string status_name(int32_t status) {
  switch (status) {
    case CRVIOS_OK: return "CRVIOS_OK";
    case CRVIOS_NOT_READY: return "CRVIOS_NOT_READY";
    case CRVIOS_ERR_INVALID_ARGUMENT: return "CRVIOS_ERR_INVALID_ARGUMENT";
    case CRVIOS_ERR_UNKNOWN_ID: return "CRVIOS_ERR_UNKNOWN_ID";
    case CRVIOS_ERR_OUT_OF_RANGE: return "CRVIOS_ERR_OUT_OF_RANGE";
    case CRVIOS_ERR_BAD_STATE: return "CRVIOS_ERR_BAD_STATE";
    case CRVIOS_ERR_UNSUPPORTED: return "CRVIOS_ERR_UNSUPPORTED";
    case CRVIOS_ERR_OUT_OF_ORDER: return "CRVIOS_ERR_OUT_OF_ORDER";
    case CRVIOS_ERR_BAD_CONFIG: return "CRVIOS_ERR_BAD_CONFIG";
    case CRVIOS_ERR_BUFFER_TOO_SMALL: return "CRVIOS_ERR_BUFFER_TOO_SMALL";
    case CRVIOS_ERR_INTERNAL: return "CRVIOS_ERR_INTERNAL";
    default: return "status " + std::to_string(status);
  }
}

namespace {

std::string fixed_string(const char* s, size_t capacity) {
  // A plugin may forget the NUL: never read past the buffer.
  return std::string(s, strnlen(s, capacity));
}

template <class V>
std::vector<crvios_param_info> read_params(const V* raw, const std::string& plugin_id, uint32_t max_count) {
  std::vector<crvios_param_info> out;
  const uint32_t count = raw->param_count(raw);
  if (count > max_count)
    throw PluginError("plugin '" + plugin_id + "': param_count returned " + std::to_string(count) +
                      ", more than the " + std::to_string(max_count) + " parameters a host reads");
  for (uint32_t i = 0; i < count; ++i) {
    crvios_param_info info{};
    info.struct_size = sizeof info;
    if (raw->param_info(raw, i, &info) != CRVIOS_OK) continue;
    info.id[sizeof info.id - 1] = '\0';
    info.name[sizeof info.name - 1] = '\0';
    info.unit[sizeof info.unit - 1] = '\0';
    out.push_back(info);
  }
  return out;
}

template <class V>
std::string read_error(const V* raw) {
  char buffer[CRVIOS_TEXT_SIZE * 4] = {0};
  raw->last_error(raw, buffer, sizeof buffer);
  return fixed_string(buffer, sizeof buffer);
}

}  // namespace

ParamDescriptor to_descriptor(const crvios_param_info& info) {
  ParamDescriptor d;
  d.id = fixed_string(info.id, sizeof info.id);
  d.name = fixed_string(info.name, sizeof info.name);
  d.unit = fixed_string(info.unit, sizeof info.unit);
  d.integer = info.type == CRVIOS_PARAM_INTEGER;
  d.online = info.mutability == CRVIOS_PARAM_ONLINE;
  d.min_value = info.min_value;
  d.max_value = info.max_value;
  d.default_value = info.default_value;
  return d;
}

// ------------------------------------------------------ what both share

template <class Raw>
InstanceBase<Raw>::InstanceBase(std::shared_ptr<const PluginLibrary> library, const Raw* raw, std::string plugin_id)
    : library_(std::move(library)), raw_(raw), plugin_id_(std::move(plugin_id)) {}

template <class Raw>
InstanceBase<Raw>::InstanceBase(InstanceBase&& other) noexcept
    : library_(std::move(other.library_)), raw_(other.raw_), plugin_id_(std::move(other.plugin_id_)) {
  other.raw_ = nullptr;
}

template <class Raw>
InstanceBase<Raw>& InstanceBase<Raw>::operator=(InstanceBase&& other) noexcept {
  if (this != &other) {
    reset();
    library_ = std::move(other.library_);
    raw_ = other.raw_;
    plugin_id_ = std::move(other.plugin_id_);
    other.raw_ = nullptr;
  }
  return *this;
}

template <class Raw>
void InstanceBase<Raw>::reset() {
  if (raw_ != nullptr) raw_->destroy(raw_);
  raw_ = nullptr;
  library_.reset();  // after destroy: the code must stay mapped until then
}

template <class Raw>
std::vector<crvios_param_info> InstanceBase<Raw>::params() const {
  return read_params(raw_, plugin_id_, kMaxParams);
}
template <class Raw>
int32_t InstanceBase<Raw>::param_get(const std::string& id, double* value) const {
  return raw_->param_get(raw_, id.c_str(), value);
}
template <class Raw>
std::optional<double> InstanceBase<Raw>::param(const std::string& id) const {
  double v = 0;
  if (param_get(id, &v) != CRVIOS_OK) return std::nullopt;
  return v;
}
template <class Raw>
int32_t InstanceBase<Raw>::set_param(const std::string& id, double value) {
  return raw_->param_set(raw_, id.c_str(), value);
}
template <class Raw>
std::string InstanceBase<Raw>::last_error() const {
  return read_error(raw_);
}
template <class Raw>
const void* InstanceBase<Raw>::get_extension(const std::string& extension_id) const {
  return raw_->get_extension ? raw_->get_extension(raw_, extension_id.c_str()) : nullptr;
}

template class InstanceBase<crvios_estimator>;
template class InstanceBase<crvios_policy>;

// ---------------------------------------------------------------- estimator

int32_t EstimatorInstance::start() { return raw_->start(raw_); }
int32_t EstimatorInstance::add_imu(const crvios_imu_sample& sample) { return raw_->add_imu(raw_, &sample); }
int32_t EstimatorInstance::add_frame(const crvios_frame& frame) { return raw_->add_frame(raw_, &frame); }
int32_t EstimatorInstance::get_state(crvios_state& out) const {
  out = crvios_state{};
  out.struct_size = sizeof out;
  return raw_->get_state(raw_, &out);
}
int32_t EstimatorInstance::get_frame_stats(crvios_frame_stats& out) const {
  out = crvios_frame_stats{};
  out.struct_size = sizeof out;
  return raw_->get_frame_stats(raw_, &out);
}

// ------------------------------------------------------------------- policy

Decision to_decision(const crvios_decision& abi) {
  Decision out;
  out.drop = abi.drop != 0;
  out.reason = fixed_string(abi.reason, sizeof abi.reason);
  const uint32_t nc = abi.changes == nullptr ? 0 : std::min(abi.change_count, abi.change_capacity);
  const uint32_t nd = abi.diagnostics == nullptr ? 0 : std::min(abi.diagnostic_count, abi.diagnostic_capacity);
  for (uint32_t i = 0; i < nc; ++i) {
    crvios_param_change c = abi.changes[i];
    c.id[sizeof c.id - 1] = '\0';
    out.changes.push_back(c);
  }
  for (uint32_t i = 0; i < nd; ++i) {
    crvios_diagnostic d = abi.diagnostics[i];
    d.key[sizeof d.key - 1] = '\0';
    out.diagnostics.push_back(d);
  }
  return out;
}

DecisionBuffers::DecisionBuffers() {
  abi_.struct_size = sizeof abi_;
  abi_.changes = changes_;
  abi_.change_capacity = kChangeCapacity;
  abi_.diagnostics = diagnostics_;
  abi_.diagnostic_capacity = kDiagnosticCapacity;
}

Decision DecisionBuffers::decision() {
  crvios_decision filled = abi_;
  filled.changes = changes_;
  filled.change_capacity = kChangeCapacity;
  filled.diagnostics = diagnostics_;
  filled.diagnostic_capacity = kDiagnosticCapacity;
  return to_decision(filled);
}

int32_t PolicyInstance::start(const crvios_policy_context& context, Decision& initial) {
  DecisionBuffers b;
  const int32_t status = raw_->start(raw_, &context, &b.abi());
  initial = b.decision();
  initial.drop = false;
  return status;
}
int32_t PolicyInstance::add_imu(const crvios_imu_sample& sample) { return raw_->add_imu(raw_, &sample); }
int32_t PolicyInstance::add_resource(const crvios_resource_sample& sample) {
  return raw_->add_resource(raw_, &sample);
}
int32_t PolicyInstance::decide(const crvios_frame_context& frame, Decision& out) {
  DecisionBuffers b;
  const int32_t status = raw_->decide(raw_, &frame, &b.abi());
  out = b.decision();
  return status;
}
int32_t PolicyInstance::frame_done(const crvios_frame_outcome& outcome) { return raw_->frame_done(raw_, &outcome); }

}  // namespace crvios::plugin_host
