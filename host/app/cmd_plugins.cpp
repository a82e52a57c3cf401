// `crvios plugins [--json] [--path DIR...]`: lists the plugins found on the
// search path with their parameters, and the libraries that failed to load.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "command.hpp"
#include "crvios/host/plugin_host/registry.hpp"

namespace {

using crvios::plugin_host::kind_name;
using crvios::plugin_host::ParamDescriptor;
using crvios::plugin_host::PluginRegistry;

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

nlohmann::json to_json(const PluginRegistry& r) {
  nlohmann::json plugins = nlohmann::json::array();
  for (const auto& p : r.plugins()) {
    nlohmann::json params = nlohmann::json::array();
    for (const ParamDescriptor& d : p.params)
      params.push_back({{"id", d.id},
                        {"name", d.name},
                        {"unit", d.unit},
                        {"type", d.integer ? "integer" : "real"},
                        {"min", d.min_value},
                        {"max", d.max_value},
                        {"default", d.default_value},
                        {"mutability", d.online ? "online" : "before_start"}});
    nlohmann::json j = {{"id", p.id},           {"kind", kind_name(p.kind)}, {"name", p.name},
                        {"version", p.version}, {"vendor", p.vendor},        {"description", p.description},
                        {"file", p.path},       {"abi_version", p.abi_version}, {"parameters", params}};
    if (!p.params_error.empty()) j["parameters_error"] = p.params_error;
    plugins.push_back(j);
  }
  nlohmann::json failures = nlohmann::json::array();
  for (const auto& f : r.failures()) failures.push_back({{"file", f.path}, {"reason", f.reason}});
  return {{"search_path", r.search_path()}, {"plugins", plugins}, {"failures", failures}, {"warnings", r.warnings()}};
}

std::string to_text(const PluginRegistry& r, bool color) {
  const auto bold = [&](const std::string& s) { return color ? "\033[1m" + s + "\033[0m" : s; };
  std::ostringstream out;
  out << "Search path:\n";
  for (const std::string& d : r.search_path()) out << "  " << d << "\n";
  out << "\n";
  if (r.plugins().empty()) out << "No plugins found.\n";
  for (const auto& p : r.plugins()) {
    out << bold(p.id) << "  (" << kind_name(p.kind) << ", version " << (p.version.empty() ? "?" : p.version) << ")  "
        << p.name << "\n";
    out << "  file: " << p.path << "\n";
    if (!p.description.empty()) out << "  " << p.description << "\n";
    if (!p.params_error.empty()) {
      out << "  parameters: unavailable (" << p.params_error << ")\n\n";
      continue;
    }
    if (p.params.empty()) {
      out << "  parameters: none\n\n";
      continue;
    }
    // Column widths from the longest id and unit, so that "changeable" lines up.
    size_t w = 9, uw = 4;
    for (const ParamDescriptor& d : p.params) {
      w = std::max(w, d.id.size());
      uw = std::max(uw, d.unit.size());
    }
    char line[512];
    std::snprintf(line, sizeof line, "  %-*s  %-7s  %10s  %10s  %10s  %-*s  %s\n", static_cast<int>(w), "parameter",
                  "type", "min", "max", "default", static_cast<int>(uw), "unit", "changeable");
    out << line;
    for (const ParamDescriptor& d : p.params) {
      std::snprintf(line, sizeof line, "  %-*s  %-7s  %10s  %10s  %10s  %-*s  %s\n", static_cast<int>(w), d.id.c_str(),
                    d.integer ? "integer" : "real", number(d.min_value).c_str(), number(d.max_value).c_str(),
                    number(d.default_value).c_str(), static_cast<int>(uw), d.unit.empty() ? "-" : d.unit.c_str(),
                    d.online ? "online" : "before start");
      out << line;
    }
    out << "\n";
  }
  if (!r.failures().empty()) {
    out << bold("Libraries that failed to load:") << "\n";
    for (const auto& f : r.failures()) out << "  " << f.path << "\n    " << f.reason << "\n";
  }
  if (!r.warnings().empty()) {
    out << bold("Warnings:") << "\n";
    for (const std::string& w : r.warnings()) out << "  " << w << "\n";
  }
  return out.str();
}

}  // namespace

CRVIOS_COMMAND(20, [](CLI::App& app) -> std::function<int()> {
  struct Args {
    bool json = false;
    std::vector<std::string> dirs;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand("plugins", "List the plugins found on the search path, with their parameters");
  sub->add_flag("--json", args->json, "Print JSON instead of a table");
  sub->add_option("--path", args->dirs, "Extra plugin directory (searched after the default path)")->expected(1, -1);
  return [args] {
    PluginRegistry registry(args->dirs);
    registry.discover(true);
    if (args->json)
      std::cout << to_json(registry).dump(2) << "\n";
    else
      std::cout << to_text(registry, ::isatty(STDOUT_FILENO) != 0);
    return 0;
  };
});
