#include "crvios/host/run/profile_plugins.hpp"

#include <algorithm>

#include "crvios/host/error.hpp"
#include "crvios/host/profile/param_check.hpp"
#include "crvios/host/run/fault_injection.hpp"
#include "crvios/host/run/isolated_estimator.hpp"

namespace crvios::run {

using profile::Issue;
using profile::PluginSection;

plugin_host::PluginRegistry make_registry(const profile::Profile& profile) {
  std::vector<std::string> dirs;
  for (const auto& d : profile.plugin_dirs) dirs.push_back(d.string());
  plugin_host::PluginRegistry registry(dirs);
  registry.discover(/*read_params=*/false);
  return registry;
}

namespace {

std::string known_ids(const plugin_host::PluginRegistry& registry, uint32_t kind) {
  std::string out;
  for (const auto& p : registry.plugins())
    if (p.kind == kind) out += (out.empty() ? "" : ", ") + p.id;
  return out.empty() ? std::string("none") : out;
}

std::string hint(const plugin_host::PluginRegistry& registry, const std::string& id, uint32_t kind) {
  std::string best;
  size_t best_d = std::max<size_t>(1, id.size() / 3) + 1;
  for (const auto& p : registry.plugins()) {
    if (p.kind != kind) continue;
    // Levenshtein distance; short ids, so the simple table is enough.
    const std::string& c = p.id;
    std::vector<size_t> prev(c.size() + 1), cur(c.size() + 1);
    for (size_t j = 0; j <= c.size(); ++j) prev[j] = j;
    for (size_t i = 1; i <= id.size(); ++i) {
      cur[0] = i;
      for (size_t j = 1; j <= c.size(); ++j)
        cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (id[i - 1] == c[j - 1] ? 0 : 1)});
      prev.swap(cur);
    }
    if (prev[c.size()] < best_d) {
      best_d = prev[c.size()];
      best = c;
    }
  }
  return best.empty() ? std::string() : " (did you mean '" + best + "'?)";
}

/// Checks that `section.plugin` names a plugin of `kind`; adds an issue if not.
bool find_plugin(const PluginSection& section, uint32_t kind, plugin_host::PluginRegistry& registry,
                 const std::string& file, std::vector<Issue>& issues) {
  const std::string path = section.json_path + "/plugin";
  const auto* info = registry.find(section.plugin);
  const char* kind_text = kind == CRVIOS_KIND_ESTIMATOR ? "estimator" : "policy";
  if (info == nullptr) {
    std::string dirs;
    for (const auto& d : registry.search_path()) dirs += (dirs.empty() ? "" : ", ") + d;
    issues.push_back(Issue{file, path,
                           "no " + std::string(kind_text) + " plugin '" + section.plugin + "' found" +
                               hint(registry, section.plugin, kind) + "; known " + kind_text +
                               " plugins: " + known_ids(registry, kind) + "; searched: " + dirs});
    return false;
  }
  if (info->kind != kind) {
    issues.push_back(Issue{file, path,
                           "plugin '" + section.plugin + "' (" + info->path + ") is a " +
                               plugin_host::kind_name(info->kind) + ", expected a " + kind_text});
    return false;
  }
  return true;
}

template <class Instance>
void check_and_set(Instance& instance, const PluginSection& section, const std::string& file,
                   std::vector<Issue>& issues) {
  const auto found = profile::check_params(section, instance.params(), file);
  issues.insert(issues.end(), found.begin(), found.end());
  if (!found.empty()) return;
  for (const auto& [id, value] : section.params) {
    const int32_t rc = instance.set_param(id, value);
    if (rc != CRVIOS_OK)
      issues.push_back(Issue{file, section.json_path + "/params/" + id,
                             "plugin '" + section.plugin + "' refused " + id + "=" + std::to_string(value) + " (" +
                                 plugin_host::status_name(rc) + "): " + instance.last_error()});
  }
}

/// The profile's estimator, created in this process or in a worker
/// (estimator.isolation), its parameters not set yet.
plugin_host::EstimatorInstance create_estimator(const profile::Profile& profile, plugin_host::PluginRegistry& registry,
                                                const crvios_calibration& calibration) {
  if (profile.isolation.mode == profile::Isolation::InProcess) {
    // The faults are the worker's: in-process they would silently not happen.
    if (!faults_from_environment().empty())
      throw InputError(std::string(kFaultInjectEnv) +
                       " is set, but fault injection needs estimator.isolation \"process\" (the worker injects them)");
    return registry.create_estimator(profile.estimator.plugin, profile.estimator.config_json, calibration);
  }
  const plugin_host::PluginInfo* info = registry.find(profile.estimator.plugin);
  if (info == nullptr || info->kind != CRVIOS_KIND_ESTIMATOR)
    throw PluginError("no estimator plugin '" + profile.estimator.plugin + "' found");
  IsolationSpec spec;
  spec.library_path = info->path;
  spec.plugin_id = profile.estimator.plugin;
  spec.config_json = profile.estimator.config_json;
  spec.calibration = calibration;
  spec.timeout_s = profile.isolation.timeout_s;
  return spawn_isolated_estimator(spec);
}

}  // namespace

plugin_host::EstimatorInstance create_profile_estimator(const profile::Profile& profile,
                                                        plugin_host::PluginRegistry& registry,
                                                        const crvios_calibration& calibration) {
  std::vector<Issue> issues;
  plugin_host::EstimatorInstance estimator = create_estimator(profile, registry, calibration);
  check_and_set(estimator, profile.estimator, profile.file.string(), issues);
  if (!issues.empty()) throw PluginError(issues.front().str());
  return estimator;
}

ProfilePlugins create_profile_plugins(const profile::Profile& profile, plugin_host::PluginRegistry& registry,
                                      const crvios_calibration& calibration, std::vector<Issue>& issues) {
  ProfilePlugins out;
  const std::string file = profile.file.string();
  if (find_plugin(profile.estimator, CRVIOS_KIND_ESTIMATOR, registry, file, issues)) {
    try {
      out.estimator = create_estimator(profile, registry, calibration);
      check_and_set(out.estimator, profile.estimator, file, issues);
    } catch (const PluginError& e) {
      issues.push_back(Issue{file, profile.estimator.json_path + "/config",
                             "plugin '" + profile.estimator.plugin + "' refused to be created: " + e.what()});
    }
  }
  for (const auto& section : profile.policies) {
    if (!find_plugin(section, CRVIOS_KIND_POLICY, registry, file, issues)) continue;
    try {
      out.policies.push_back(registry.create_policy(section.plugin, section.config_json));
      check_and_set(out.policies.back(), section, file, issues);
    } catch (const PluginError& e) {
      issues.push_back(Issue{file, section.json_path + "/config",
                             "plugin '" + section.plugin + "' refused to be created: " + e.what()});
    }
  }
  return out;
}

}  // namespace crvios::run
