// The plugins of a profile: found on the search path (default path plus the
// profile's plugin_dirs), created with their configs, their "params" checked
// against the descriptors they declare and set.
#pragma once

#include <crvios/crvios.h>

#include <vector>

#include "crvios/host/plugin_host/registry.hpp"
#include "crvios/host/profile/profile.hpp"

namespace crvios::run {

struct ProfilePlugins {
  plugin_host::EstimatorInstance estimator;
  std::vector<plugin_host::PolicyInstance> policies;  ///< profile order
};

/// A registry searching the default path and the profile's plugin_dirs,
/// already discovered (without reading parameters).
plugin_host::PluginRegistry make_registry(const profile::Profile& profile);

/// Creates every plugin of `profile` and sets its params (estimator
/// parameters before start). Collects every problem (unknown plugin id with
/// a hint, wrong kind, config refused, unknown/out-of-range/non-integer
/// parameter) into `issues`; the returned instances are complete only when
/// `issues` stays empty.
ProfilePlugins create_profile_plugins(const profile::Profile& profile, plugin_host::PluginRegistry& registry,
                                      const crvios_calibration& calibration, std::vector<profile::Issue>& issues);

/// Another instance of the profile's estimator (created, params set, not
/// started), as create_profile_plugins made the first: for a reset. Throws
/// crvios::PluginError when the plugin refuses (it accepted the same before).
plugin_host::EstimatorInstance create_profile_estimator(const profile::Profile& profile,
                                                        plugin_host::PluginRegistry& registry,
                                                        const crvios_calibration& calibration);

}  // namespace crvios::run
