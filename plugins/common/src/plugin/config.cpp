#include "crvios/common/plugin/config.hpp"

#include <crvios/core/json/nesting.hpp>
#include <crvios/sdk/plugin.hpp>

#include <algorithm>

namespace crvios::common::plugin {

nlohmann::json parse_config(const char* text, const std::vector<std::string>& known, const std::string& who) {
  nlohmann::json j;
  if (const auto deep = core::find_json_too_deep(text ? text : ""))
    throw sdk::ConfigError(who + ": config " + deep->str());
  try {
    j = nlohmann::json::parse(text ? text : "{}");
  } catch (const std::exception& e) {
    throw sdk::ConfigError(who + ": config is not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw sdk::ConfigError(who + ": config must be a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (std::find(known.begin(), known.end(), it.key()) != known.end()) continue;
    std::string expected;
    for (const std::string& k : known) expected += (expected.empty() ? "" : ", ") + k;
    throw sdk::ConfigError(who + ": unknown config key '" + it.key() + "' (" +
                           (known.empty() ? who + " takes no config keys; its settings are parameters"
                                          : "expected one of: " + expected) +
                           ")");
  }
  return j;
}

}  // namespace crvios::common::plugin
