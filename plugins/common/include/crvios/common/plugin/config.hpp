// The estimator's "config" object (crvios_estimator_config.config_json).
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace crvios::common::plugin {

/// Parses the config text as a JSON object and refuses keys not in `known`.
/// Throws sdk::ConfigError "<who>: ..." naming the syntax error or the
/// unknown key (and the known ones).
nlohmann::json parse_config(const char* text, const std::vector<std::string>& known, const std::string& who);

}  // namespace crvios::common::plugin
