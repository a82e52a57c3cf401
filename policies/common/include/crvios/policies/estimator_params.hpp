// What a policy knows of the estimator it adapts: the parameters the
// estimator declared at start, addressed by canonical id (params.h, plugin_api/README.md), and
// how to bring a wanted value within their bounds.
#pragma once

#include <crvios/policy.h>

#include <cstddef>
#include <string>
#include <vector>

namespace crvios::policies {

struct DeclaredParam {
  std::string id;
  double min_value = 0;
  double max_value = 0;
  double default_value = 0;
  bool integer = false;
  bool online = false;
};

class EstimatorParams {
 public:
  EstimatorParams() = default;
  explicit EstimatorParams(const crvios_policy_context& context);

  /// Index in the context's order, -1 when the estimator does not declare `id`.
  long find(const std::string& id) const;
  /// Index of `id` only when it is declared ONLINE, else -1.
  long find_online(const std::string& id) const;
  const DeclaredParam& at(size_t index) const { return params_[index]; }
  size_t size() const { return params_.size(); }
  /// `value` clamped to the declared bounds; rounded to the nearest integer
  /// (and kept inside the bounds) for an integer parameter.
  double fit(size_t index, double value) const;

 private:
  std::vector<DeclaredParam> params_;
};

/// "%g"-like short text of a number for reasons.
std::string fmt(double value);

}  // namespace crvios::policies
