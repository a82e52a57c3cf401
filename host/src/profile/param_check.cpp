#include "crvios/host/profile/param_check.hpp"

#include <cmath>

#include "crvios/host/error.hpp"
#include "crvios/host/number_text.hpp"
#include "profile/json_check.hpp"
#include "profile/suggest.hpp"

namespace crvios::profile {

std::vector<Issue> check_params(const PluginSection& section, const std::vector<crvios_param_info>& declared,
                                const std::string& file) {
  std::vector<Issue> issues;
  std::vector<std::string> ids;
  for (const auto& d : declared) ids.emplace_back(d.id);
  const std::string params_path = detail::child_path(section.json_path, "params");
  for (const auto& [id, value] : section.params) {
    const std::string path = detail::child_path(params_path, id);
    const crvios_param_info* info = nullptr;
    for (const auto& d : declared)
      if (id == d.id) info = &d;
    if (info == nullptr) {
      issues.push_back(Issue{file, path,
                             "unknown parameter '" + id + "' of plugin '" + section.plugin + "'" +
                                 detail::did_you_mean(id, ids) + "; it declares: " +
                                 (ids.empty() ? std::string("no parameters") : detail::join(ids))});
      continue;
    }
    const std::string unit = info->unit[0] != '\0' ? std::string(" ") + info->unit : std::string();
    const std::string range = "[" + number_text(info->min_value) + ", " + number_text(info->max_value) + "]" + unit;
    if (!std::isfinite(value) || value < info->min_value || value > info->max_value) {
      issues.push_back(Issue{file, path,
                             "'" + id + "' (" + info->name + ") expects a value in " + range + ", found " +
                                 number_text(value)});
    } else if (info->type == CRVIOS_PARAM_INTEGER && std::floor(value) != value) {
      issues.push_back(Issue{file, path,
                             "'" + id + "' (" + info->name + ") expects an integer in " + range + ", found " +
                                 number_text(value)});
    }
  }
  return issues;
}

void throw_if_any(const std::vector<Issue>& issues) {
  if (issues.empty()) return;
  std::string message = std::to_string(issues.size()) + (issues.size() == 1 ? " problem:" : " problems:");
  for (const auto& issue : issues) message += "\n  " + issue.str();
  throw InputError(message);
}

}  // namespace crvios::profile
