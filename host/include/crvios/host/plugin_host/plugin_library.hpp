// One loaded plugin library: dlopen through Boost.DLL (RTLD_NOW|RTLD_LOCAL),
// ABI version negotiation through crvios_entry, init/deinit, descriptors,
// and creation of instances.
//
// Lifetime: a PluginLibrary lives in a std::shared_ptr; every instance
// (EstimatorInstance / PolicyInstance) holds a shared_ptr to its library, so
// the code of a library stays mapped while any of its instances lives.
// deinit runs and the file is unloaded when the last reference dies. The
// same file opened twice yields the same PluginLibrary (init once per load,
// as entry.h requires). entry.h wants init/deinit on the main thread: drop
// the last reference there (the registry normally holds one until exit).
#pragma once

#include <crvios/crvios.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace crvios::plugin_host {

class EstimatorInstance;
class PolicyInstance;

/// ABI versions this host speaks (offered as [min, max] to crvios_entry).
inline constexpr uint32_t kHostAbiMin = CRVIOS_ABI_VERSION;
inline constexpr uint32_t kHostAbiMax = CRVIOS_ABI_VERSION;

/// A plugin's static descriptor, copied out of the library.
struct PluginDescriptor {
  uint32_t kind = 0;  ///< CRVIOS_KIND_ESTIMATOR / CRVIOS_KIND_POLICY
  std::string id, name, version, vendor, description;
};

/// "estimator", "policy" or "unknown(<n>)".
std::string kind_name(uint32_t kind);

/// Where messages of the plugins' crvios_host.log go. Default: stderr as
/// "crvios: [<level>] <library file>: <message>" (debug suppressed).
/// Thread-safe; may be called at any time.
using PluginLogSink = std::function<void(uint32_t level, const std::string& library, const std::string& message)>;
void set_plugin_log_sink(PluginLogSink sink);

/// Result of calling crvios_entry with an offered range (exposed for tests
/// and the conformance suite; open() uses it).
struct Negotiation {
  int32_t status = 0;
  uint32_t abi_spoken = 0;
  const crvios_library* library = nullptr;
};
Negotiation negotiate(crvios_entry_fn entry, uint32_t offer_min, uint32_t offer_max);

class PluginLibrary : public std::enable_shared_from_this<PluginLibrary> {
 public:
  /// Loads `path`, resolves crvios_entry, negotiates [kHostAbiMin,
  /// kHostAbiMax] and calls init. Throws crvios::PluginError naming the file
  /// and the reason (dlopen error, missing symbol, "plugin speaks ABI 2, host
  /// speaks 1..1", bad library table, init failure).
  static std::shared_ptr<PluginLibrary> open(const std::string& path);

  ~PluginLibrary();
  PluginLibrary(const PluginLibrary&) = delete;
  PluginLibrary& operator=(const PluginLibrary&) = delete;

  const std::string& path() const;  ///< canonical file path
  uint32_t abi_version() const;
  const crvios_library& table() const;
  /// The raw entry point (for the conformance suite's own negotiation tests).
  crvios_entry_fn entry() const;

  std::vector<PluginDescriptor> descriptors() const;
  /// True when the library holds a plugin of that id and kind.
  bool has_plugin(const std::string& id, uint32_t kind) const;

  /// Creates an instance. Throws PluginError with the plugin's error text
  /// when the library refuses, or when the returned vtable is malformed.
  EstimatorInstance create_estimator(const std::string& id, const std::string& config_json,
                                     const crvios_calibration& calibration) const;
  PolicyInstance create_policy(const std::string& id, const std::string& config_json) const;

  /// Number of PluginLibrary objects alive in the process (tests).
  static size_t loaded_count();
  /// True while `path` (canonicalized) is held by a live PluginLibrary.
  static bool is_loaded(const std::string& path);

  struct Impl;
  explicit PluginLibrary(std::unique_ptr<Impl> impl);

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace crvios::plugin_host
