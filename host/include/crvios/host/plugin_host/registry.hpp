// Plugin discovery on the search path and creation of instances by id.
//
// Search path, in this order (first wins for a duplicate id):
//   1. <dir of the running executable>/../lib/crvios/plugins
//   2. CRVIOS_PLUGIN_BUILD_DIR (the build tree's plugin dir)
//   3. CRVIOS_PLUGIN_INSTALL_DIR (the install prefix's plugin dir)
//   4. each directory of $CRVIOS_PLUGIN_PATH (colon-separated)
//   5. extra directories (a profile's "plugin_dirs", --path options)
// Directories are de-duplicated by canonical path; missing ones are skipped.
#pragma once

#include <crvios/crvios.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "crvios/host/plugin_host/instances.hpp"
#include "crvios/host/plugin_host/plugin_library.hpp"

namespace crvios::plugin_host {

struct PluginInfo {
  std::string id, name, version, vendor, description;
  uint32_t kind = 0;
  std::string path;  ///< library file
  uint32_t abi_version = 0;
  /// Parameters, read from a throw-away instance (estimators are created with
  /// Calibration::euroc() and config "{}"); empty with params_error set when
  /// that creation failed.
  std::vector<ParamDescriptor> params;
  std::string params_error;
};

/// A library file that could not be used, and why.
struct LibraryFailure {
  std::string path;
  std::string reason;
};

class PluginRegistry {
 public:
  /// `extra_dirs` are appended after the default path. With
  /// `use_default_path` false only the extra dirs are searched (tests).
  explicit PluginRegistry(std::vector<std::string> extra_dirs = {}, bool use_default_path = true);

  /// Entries 1-4 of the search path (existing or not).
  static std::vector<std::string> default_search_path();
  /// The directories searched, de-duplicated, in order.
  const std::vector<std::string>& search_path() const { return search_path_; }
  /// Appends a directory (before discover()).
  void add_directory(const std::string& dir);

  /// Scans every *.so of the search path (non-recursive, sorted by name per
  /// directory). Never throws for a bad file: it goes to failures(). With
  /// `read_params` each plugin's parameter descriptors are read. Calling it
  /// again rescans.
  void discover(bool read_params = true);

  const std::vector<PluginInfo>& plugins() const { return plugins_; }
  const std::vector<LibraryFailure>& failures() const { return failures_; }
  /// Duplicate ids and similar notes, one line each.
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// nullptr when no plugin has that id (discover() first).
  const PluginInfo* find(const std::string& id) const;

  /// Create by id; throw PluginError (unknown id: the message lists the known
  /// ids of that kind; refusal: the plugin's error text).
  EstimatorInstance create_estimator(const std::string& id, const std::string& config_json,
                                     const crvios_calibration& calibration);
  PolicyInstance create_policy(const std::string& id, const std::string& config_json);

  /// Loads a specific library file (cached by canonical path). Throws
  /// PluginError.
  std::shared_ptr<PluginLibrary> open_file(const std::string& path);

 private:
  std::vector<std::string> search_path_;
  std::vector<PluginInfo> plugins_;
  std::vector<LibraryFailure> failures_;
  std::vector<std::string> warnings_;
  std::map<std::string, std::shared_ptr<PluginLibrary>> libraries_;
};

/// Reads the parameter descriptors of a plugin through a throw-away
/// instance (see PluginInfo::params). Throws PluginError.
std::vector<ParamDescriptor> read_param_descriptors(const PluginLibrary& library, const PluginDescriptor& plugin);

}  // namespace crvios::plugin_host
