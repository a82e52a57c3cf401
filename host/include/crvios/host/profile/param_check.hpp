// Checks the "params" of a profile section against the descriptors the
// loaded plugin declares (unknown id, out of range, integer).
#pragma once

#include <crvios/params.h>

#include <string>
#include <vector>

#include "crvios/host/profile/profile.hpp"

namespace crvios::profile {

/// Every problem of `section.params` against `declared`, with JSON paths
/// like "/estimator/params/frontend.max_features" and a "did you mean"
/// hint for a misspelled id.
std::vector<Issue> check_params(const PluginSection& section, const std::vector<crvios_param_info>& declared,
                                const std::string& file);

/// Throws crvios::InputError listing every problem, if there is any.
void throw_if_any(const std::vector<Issue>& issues);

}  // namespace crvios::profile
