#include "crvios/policies/estimator_params.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace crvios::policies {

EstimatorParams::EstimatorParams(const crvios_policy_context& context) {
  if (context.estimator_params == nullptr) return;
  for (uint32_t i = 0; i < context.estimator_param_count; ++i) {
    const crvios_param_info& p = context.estimator_params[i];
    DeclaredParam d;
    d.id = std::string(p.id, strnlen(p.id, sizeof p.id));
    d.min_value = p.min_value;
    d.max_value = p.max_value;
    d.default_value = p.default_value;
    d.integer = p.type == CRVIOS_PARAM_INTEGER;
    d.online = p.mutability == CRVIOS_PARAM_ONLINE;
    params_.push_back(std::move(d));
  }
}

long EstimatorParams::find(const std::string& id) const {
  for (size_t i = 0; i < params_.size(); ++i)
    if (params_[i].id == id) return static_cast<long>(i);
  return -1;
}

long EstimatorParams::find_online(const std::string& id) const {
  const long i = find(id);
  return i >= 0 && params_[static_cast<size_t>(i)].online ? i : -1;
}

double EstimatorParams::fit(size_t index, double value) const {
  const DeclaredParam& p = params_[index];
  if (!std::isfinite(value)) value = p.default_value;
  if (p.integer) {
    // An integer parameter with fractional bounds: the integers inside them.
    const double lo = std::ceil(p.min_value), hi = std::floor(p.max_value);
    return std::clamp(std::round(value), lo, std::max(lo, hi));
  }
  return std::clamp(value, p.min_value, p.max_value);
}

std::string fmt(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", value);
  return buffer;
}

}  // namespace crvios::policies
