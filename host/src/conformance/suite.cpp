#include "crvios/host/conformance/suite.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <set>

#include "common.hpp"
#include "synthetic.hpp"
#include "crvios/host/conformance/elf_symbols.hpp"
#include "crvios/host/error.hpp"

namespace crvios::conformance {

namespace fs = std::filesystem;

namespace {

CheckResult check_exports(const std::string& path) {
  CheckResult r;
  r.id = "library.exports";
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const std::vector<ExportedSymbol> symbols = exported_symbols(path);
    bool entry = false;
    std::vector<std::string> strong, weak;
    for (const ExportedSymbol& s : symbols) {
      if (s.name == CRVIOS_ENTRY_SYMBOL) entry = true;
      else (s.weak ? weak : strong).push_back(s.name);
    }
    const auto list = [](const std::vector<std::string>& names) {
      std::string out;
      for (size_t i = 0; i < names.size() && i < 6; ++i) out += (i ? ", " : "") + names[i];
      if (names.size() > 6) out += ", ... (" + std::to_string(names.size()) + " in all)";
      return out;
    };
    if (!entry) {
      r.outcome = Outcome::Fail;
      r.message = "symbol " CRVIOS_ENTRY_SYMBOL " is not exported";
    } else if (!strong.empty()) {
      r.outcome = Outcome::Fail;
      r.message = "exports symbols besides " CRVIOS_ENTRY_SYMBOL " (build with hidden visibility): " + list(strong);
    } else if (!weak.empty()) {
      r.outcome = Outcome::Warn;
      r.message = "leaks " + std::to_string(weak.size()) +
                  " weak/unique symbol(s), typically C++ inline or template statics: " + list(weak);
    } else {
      r.outcome = Outcome::Pass;
      r.message = "exports exactly " CRVIOS_ENTRY_SYMBOL;
    }
  } catch (const std::exception& e) {
    r.outcome = Outcome::Fail;
    r.message = e.what();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

CheckResult skipped(const std::string& id, const std::string& plugin, bool mandatory, const std::string& why) {
  CheckResult r;
  r.id = id;
  r.plugin = plugin;
  r.mandatory = mandatory;
  r.outcome = Outcome::Skip;
  r.message = why;
  return r;
}

using Body = Verdict (*)(const PluginRef&, const Options&);
struct PluginCheck {
  const char* id;
  bool mandatory;
  uint32_t kind;  // 0: both kinds
  Body body;
};

const std::vector<PluginCheck>& plugin_checks() {
  static const std::vector<PluginCheck> checks = {
      {"create.refusals", true, 0, &check_create_refusals},
      {"create.null_id", false, 0, &check_create_null_id},
      {"params.descriptors", true, 0, &check_params_descriptors},
      {"params.defaults", true, 0, &check_params_defaults},
      {"params.refusals", true, 0, &check_params_refusals},
      {"params.before_start", true, 0, &check_params_before_start},
      {"params.online_streaming", true, 0, &check_params_online_streaming},
      {"estimator.lifecycle", true, CRVIOS_KIND_ESTIMATOR, &check_estimator_lifecycle},
      {"estimator.replay", true, CRVIOS_KIND_ESTIMATOR, &check_estimator_replay},
      {"estimator.produces_state", false, CRVIOS_KIND_ESTIMATOR, &check_estimator_produces_state},
      {"estimator.warm_start", true, CRVIOS_KIND_ESTIMATOR, &check_estimator_warm_start},
      {"estimator.pose_first", true, CRVIOS_KIND_ESTIMATOR, &check_estimator_pose_first},
      {"policy.lifecycle", true, CRVIOS_KIND_POLICY, &check_policy_lifecycle},
      {"policy.determinism", true, CRVIOS_KIND_POLICY, &check_policy_determinism},
      {"policy.requested_params", true, CRVIOS_KIND_POLICY, &check_policy_requested_params},
      {"policy.context_sizes", true, CRVIOS_KIND_POLICY, &check_policy_context_sizes},
      {"policy.bad_inputs", true, CRVIOS_KIND_POLICY, &check_policy_bad_inputs},
      {"policy.initializing_drop", false, CRVIOS_KIND_POLICY, &check_policy_initializing_drop},
  };
  return checks;
}

const char* const kBadInputs[] = {"imu_out_of_order", "frame_out_of_order", "wrong_image_size",
                                  "unknown_pixel_format", "nan_imu", "null_pointers"};

}  // namespace

LibraryReport run_library(const std::string& path_in, const std::vector<std::string>& only_ids,
                          const Options& options) {
  const auto t0 = std::chrono::steady_clock::now();
  LibraryReport report;
  std::error_code ec;
  const fs::path canonical = fs::canonical(path_in, ec);
  report.path = ec ? path_in : canonical.string();
  const PluginRef lib_ref{report.path, "", 0};

  report.results.push_back(check_exports(report.path));

  // library.load also tells the parent which plugins there are.
  CheckResult load;
  load.id = "library.load";
  const Verdict lv = run_in_child([&] { return check_library_load(lib_ref, options); }, options.timeout_s, &load.seconds);
  load.outcome = lv.outcome;
  load.message = lv.message;
  report.results.push_back(load);

  std::vector<PluginRef> plugins;
  if (lv.outcome == Outcome::Pass && lv.data.is_object() && lv.data.contains("plugins")) {
    std::set<std::string> seen;
    for (const auto& p : lv.data["plugins"]) {
      const std::string id = p.value("id", "");
      const uint32_t kind = p.value("kind", 0u);
      if (id.empty() || !seen.insert(id).second) continue;  // library.descriptors names these
      report.plugins.push_back(id);
      if (!only_ids.empty() && std::find(only_ids.begin(), only_ids.end(), id) == only_ids.end()) continue;
      if (kind != CRVIOS_KIND_ESTIMATOR && kind != CRVIOS_KIND_POLICY) continue;
      plugins.push_back({report.path, id, kind});
    }
  }
  const bool loaded = lv.outcome == Outcome::Pass;
  const std::string not_loaded = "skipped: the library does not load";

  const std::pair<const char*, Body> library_checks[] = {{"library.negotiation", &check_library_negotiation},
                                                         {"library.descriptors", &check_library_descriptors},
                                                         {"library.cycles", &check_library_cycles}};
  for (const auto& [id, body] : library_checks) {
    if (!loaded) {
      report.results.push_back(skipped(id, "", true, not_loaded));
      continue;
    }
    const Body b = body;
    report.results.push_back(run_check(id, lib_ref, true, options, [&] { return b(lib_ref, options); }));
  }

  if (std::any_of(plugins.begin(), plugins.end(), [](const PluginRef& r) { return r.kind == CRVIOS_KIND_ESTIMATOR; }))
    SyntheticStream::prerender(suite_calibration(), kLongestImageStreamSeconds, options.seed);
  for (const PluginRef& ref : plugins) {
    for (const PluginCheck& c : plugin_checks()) {
      if (c.kind != 0 && c.kind != ref.kind) continue;
      const Body b = c.body;
      report.results.push_back(run_check(c.id, ref, c.mandatory, options, [&] { return b(ref, options); }));
    }
    if (ref.kind == CRVIOS_KIND_ESTIMATOR)
      for (const char* kind : kBadInputs) {
        const std::string k = kind;
        report.results.push_back(run_check("estimator.bad_input." + k, ref, true, options,
                                           [&] { return check_estimator_bad_input(ref, options, k); }));
      }
  }
  for (const std::string& id : only_ids)
    if (std::find(report.plugins.begin(), report.plugins.end(), id) == report.plugins.end() && loaded) {
      CheckResult r;
      r.id = "plugin.present";
      r.plugin = id;
      r.outcome = Outcome::Fail;
      r.message = "the library has no plugin with this id";
      report.results.push_back(r);
    }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

namespace {

std::vector<std::string> so_files(const fs::path& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".so" && e.is_regular_file(ec)) files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

std::vector<Target> all_targets(const std::vector<std::string>& extra_dirs) {
  // The registry only computes the path here; nothing is loaded.
  plugin_host::PluginRegistry registry(extra_dirs);
  std::vector<Target> out;
  for (const std::string& dir : registry.search_path())
    for (const std::string& f : so_files(dir)) out.push_back({f, {}});
  return out;
}

std::vector<Target> resolve_targets(const std::string& plugin, const std::vector<std::string>& extra_dirs,
                                    const Options& options) {
  std::error_code ec;
  if (fs::is_directory(plugin, ec)) {
    std::vector<Target> out;
    for (const std::string& f : so_files(plugin)) out.push_back({f, {}});
    if (out.empty()) throw InputError(plugin + ": no plugin libraries (*.so) in this directory");
    return out;
  }
  if (fs::is_regular_file(plugin, ec)) return {{plugin, {}}};
  if (plugin.find('/') != std::string::npos || (plugin.size() > 3 && plugin.compare(plugin.size() - 3, 3, ".so") == 0))
    throw InputError(plugin + ": no such plugin file");
  // A plugin id: discover in a child, so that this process loads nothing.
  const Verdict v = run_in_child(
      [&] {
        plugin_host::PluginRegistry registry(extra_dirs);
        registry.discover(false);
        const plugin_host::PluginInfo* info = registry.find(plugin);
        nlohmann::json known = nlohmann::json::array();
        for (const auto& p : registry.plugins()) known.push_back(p.id);
        if (info == nullptr) return Verdict{Outcome::Fail, "", {{"known", known}}};
        return Verdict{Outcome::Pass, "", {{"path", info->path}}};
      },
      options.timeout_s * 4);
  if (v.outcome == Outcome::Pass) return {{v.data.at("path").get<std::string>(), {plugin}}};
  if (v.outcome == Outcome::Fail && v.data.is_object() && v.data.contains("known")) {
    std::string known;
    for (const auto& k : v.data["known"]) known += (known.empty() ? "" : ", ") + k.get<std::string>();
    throw InputError("no plugin with id '" + plugin + "' on the search path (found: " +
                     (known.empty() ? std::string("none") : known) + "); give a .so path or a directory instead");
  }
  throw PluginError("looking up plugin id '" + plugin + "' failed: " + v.message);
}

Report run(const std::vector<Target>& targets, const Options& options) {
  Report report;
  for (const Target& t : targets) report.libraries.push_back(run_library(t.path, t.only_ids, options));
  return report;
}

}  // namespace crvios::conformance
