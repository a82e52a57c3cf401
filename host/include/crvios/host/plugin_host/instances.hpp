// RAII wrappers of plugin instances. Each holds a shared_ptr to its library
// (the code stays loaded while the instance lives) and destroys the instance
// in its destructor. Move-only. Methods mirror the C vtables and return the
// plugin's status codes unchanged; last_error() gives the plugin's text.
// Threading: as the ABI says, calls on one instance must be serialized by
// the caller; the wrapper adds no locking.
#pragma once

#include <crvios/crvios.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace crvios::plugin_host {

class PluginLibrary;

/// Human-readable name of a status code ("CRVIOS_ERR_OUT_OF_RANGE").
std::string status_name(int32_t status);

/// Parameter descriptor with C++ strings (for listing and profiles).
struct ParamDescriptor {
  std::string id, name, unit;
  bool integer = false;
  bool online = false;  ///< false: before start only
  double min_value = 0, max_value = 0, default_value = 0;
};
ParamDescriptor to_descriptor(const crvios_param_info& info);

/// What an estimator and a policy instance have in common: the owned plugin
/// instance, the library kept loaded while it lives, its parameters, error
/// text and extensions. `Raw` is crvios_estimator or crvios_policy, whose
/// vtables share these members' layout by name.
template <class Raw>
class InstanceBase {
 public:
  /// Most parameters the host reads from one instance. A count beyond it
  /// is a broken plugin (a garbage or uninitialized count would otherwise
  /// have the host call param_info billions of times and keep every answer).
  static constexpr uint32_t kMaxParams = 4096;

  explicit operator bool() const { return raw_ != nullptr; }
  const std::string& plugin_id() const { return plugin_id_; }
  const Raw* raw() const { return raw_; }
  const std::shared_ptr<const PluginLibrary>& library() const { return library_; }

  /// All parameter descriptors (struct_size set to the host's size).
  /// Throws crvios::PluginError when param_count exceeds kMaxParams.
  std::vector<crvios_param_info> params() const;
  int32_t param_get(const std::string& id, double* value) const;
  /// Current value, nullopt when the plugin refuses the get.
  std::optional<double> param(const std::string& id) const;
  int32_t set_param(const std::string& id, double value);
  std::string last_error() const;
  const void* get_extension(const std::string& extension_id) const;

  /// Destroys the instance now (also done by the destructor).
  void reset();

 protected:
  InstanceBase() = default;
  /// Takes ownership of `raw` (already validated by PluginLibrary).
  InstanceBase(std::shared_ptr<const PluginLibrary> library, const Raw* raw, std::string plugin_id);
  ~InstanceBase() { reset(); }
  InstanceBase(InstanceBase&& other) noexcept;
  InstanceBase& operator=(InstanceBase&& other) noexcept;
  InstanceBase(const InstanceBase&) = delete;
  InstanceBase& operator=(const InstanceBase&) = delete;

  std::shared_ptr<const PluginLibrary> library_;
  const Raw* raw_ = nullptr;
  std::string plugin_id_;
};

extern template class InstanceBase<crvios_estimator>;
extern template class InstanceBase<crvios_policy>;

class EstimatorInstance : public InstanceBase<crvios_estimator> {
 public:
  EstimatorInstance() = default;
  /// Takes ownership of `raw` (already validated by PluginLibrary).
  EstimatorInstance(std::shared_ptr<const PluginLibrary> library, const crvios_estimator* raw, std::string plugin_id)
      : InstanceBase(std::move(library), raw, std::move(plugin_id)) {}

  int32_t start();
  int32_t add_imu(const crvios_imu_sample& sample);
  int32_t add_frame(const crvios_frame& frame);
  /// `out` is zeroed and its struct_size set by the wrapper.
  int32_t get_state(crvios_state& out) const;
  int32_t get_frame_stats(crvios_frame_stats& out) const;
};

/// A policy's answer for one frame (or its initial request at start).
struct Decision {
  bool drop = false;
  std::string reason;
  std::vector<crvios_param_change> changes;
  std::vector<crvios_diagnostic> diagnostics;
};

/// The content of a filled crvios_decision: counts clamped to the
/// capacities, strings bounded by their buffers (a plugin may forget the NUL).
Decision to_decision(const crvios_decision& abi);

/// Host-owned buffers of one start/decide call, as policy.h requires.
class DecisionBuffers {
 public:
  /// Capacities of the change/diagnostic buffers offered to the policy.
  static constexpr uint32_t kChangeCapacity = 32;
  static constexpr uint32_t kDiagnosticCapacity = 32;

  DecisionBuffers();
  DecisionBuffers(const DecisionBuffers&) = delete;
  DecisionBuffers& operator=(const DecisionBuffers&) = delete;
  /// The decision to hand to the policy, pointing into these buffers.
  crvios_decision& abi() { return abi_; }
  /// What the policy put there (within these buffers' real capacities,
  /// whatever it wrote into the capacity fields).
  Decision decision();

 private:
  crvios_decision abi_{};
  crvios_param_change changes_[kChangeCapacity]{};
  crvios_diagnostic diagnostics_[kDiagnosticCapacity]{};
};

class PolicyInstance : public InstanceBase<crvios_policy> {
 public:
  static constexpr uint32_t kChangeCapacity = DecisionBuffers::kChangeCapacity;
  static constexpr uint32_t kDiagnosticCapacity = DecisionBuffers::kDiagnosticCapacity;

  PolicyInstance() = default;
  PolicyInstance(std::shared_ptr<const PluginLibrary> library, const crvios_policy* raw, std::string plugin_id)
      : InstanceBase(std::move(library), raw, std::move(plugin_id)) {}

  /// Calls start with host-owned buffers; the initial parameter requests are
  /// copied into `initial` (drop ignored). Counts above the capacities
  /// are clamped (and counted as a plugin fault by the conformance suite).
  int32_t start(const crvios_policy_context& context, Decision& initial);
  int32_t add_imu(const crvios_imu_sample& sample);
  int32_t add_resource(const crvios_resource_sample& sample);
  int32_t decide(const crvios_frame_context& frame, Decision& out);
  int32_t frame_done(const crvios_frame_outcome& outcome);
};

}  // namespace crvios::plugin_host
