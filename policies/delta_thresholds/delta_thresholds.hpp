// delta_thresholds: the resource branch of Algorithm 1 (lines 8-17).
// Delta = chi - chi_T, chi from the latest resource sample.
//   Delta > delta_0 and kappa_f > kappa_0_f          -> drop the frame
//   else, when kappa_p > kappa_0_p (the update branch: Lambda and Phi are
//   requested, at their current values when they stay, so that the host
//   restarts kappa_p as Algorithm 1 does):
//     |Delta| > delta_1 -> UpdateIterations: backend.max_iterations (Lambda)
//     |Delta| > delta_2 -> UpdateFeatures:   frontend.max_features  (Phi)
// An update moves the value by gain * |Delta| / 100 * its initial value
// (at least one step of 1 for an integer parameter): down while Delta > 0,
// back up toward the initial value while Delta < 0, never above the initial
// value and never below max(declared min, min_fraction * initial); a gain
// of 0 leaves that parameter alone (neither moved nor requested). The
// initial values are those the estimator has at the first decide, i.e.
// after region_init's start-time changes. Only parameters the estimator
// declares ONLINE are touched. No frame is dropped while the estimator is
// INITIALIZING, and nothing is done before the first resource sample.
#pragma once

#include <crvios/sdk/plugin.hpp>

#include <optional>
#include <string>

#include "crvios/policies/estimator_params.hpp"

namespace crvios::policies {

class DeltaThresholds : public sdk::Policy {
 public:
  explicit DeltaThresholds(const crvios_policy_config& config);
  int32_t on_start(const crvios_policy_context& context, crvios_decision& initial) override;
  int32_t on_resource(const crvios_resource_sample& sample) override;
  int32_t on_decide(const crvios_frame_context& frame, crvios_decision& out) override;

 private:
  struct Adapted {
    std::string id;
    std::string symbol;  ///< "lambda" / "phi" for the log
    long index = -1;     ///< in the estimator's parameter list; -1 when not adaptable
    double initial = 0;
    bool have_initial = false;
  };
  /// The value an update moves `a` to; nullopt when it stays.
  std::optional<double> update(const Adapted& a, double current, double delta, double gain) const;

  size_t chi_t_, delta_0_, delta_1_, delta_2_, kappa_0_f_, kappa_0_p_, gain_lambda_, gain_phi_, min_fraction_;
  EstimatorParams params_;
  Adapted lambda_, phi_;
  std::optional<double> chi_;
};

}  // namespace crvios::policies
