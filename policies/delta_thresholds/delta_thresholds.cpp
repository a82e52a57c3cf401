#include "delta_thresholds.hpp"

#include <crvios/core/json/nesting.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace crvios::policies {

DeltaThresholds::DeltaThresholds(const crvios_policy_config& config) : sdk::Policy(config) {
  const std::string text = config.config_json ? config.config_json : "{}";
  if (const auto deep = core::find_json_too_deep(text))
    throw sdk::ConfigError("delta_thresholds config " + deep->str());
  const auto c = nlohmann::json::parse(text, nullptr, false);
  if (!c.is_object() || !c.empty())
    throw sdk::ConfigError("delta_thresholds takes no config (its settings are parameters); found " + text);
  chi_t_ = declare_param({"chi_threshold", "chi_T: target core usage", "%", 0, 100, 70, false, false});
  delta_0_ = declare_param({"delta_0", "Delta_0: drop frames above", "%", 0, 100, 20, false, false});
  delta_1_ = declare_param({"delta_1", "Delta_1: change iterations above |Delta|", "%", 0, 100, 3, false, false});
  delta_2_ = declare_param({"delta_2", "Delta_2: change features above |Delta|", "%", 0, 100, 8, false, false});
  kappa_0_f_ = declare_param({"kappa_0_f", "kappa_0,f: a drop needs more processed frames since the last", "frames", 0, 1000, 1, true, false});
  kappa_0_p_ = declare_param({"kappa_0_p", "kappa_0,p: a change needs more frames since the last", "frames", 0, 10000, 20, true, false});
  gain_lambda_ = declare_param({"gain_iterations", "Lambda step per 100 % of Delta, times its initial value", "", 0, 10, 1.0, false, false});
  gain_phi_ = declare_param({"gain_features", "Phi step per 100 % of Delta, times its initial value", "", 0, 10, 1.0, false, false});
  min_fraction_ = declare_param({"min_fraction", "lowest Lambda/Phi as a fraction of the initial value", "", 0, 1, 0.3, false, false});
}

int32_t DeltaThresholds::on_start(const crvios_policy_context& context, crvios_decision& initial) {
  params_ = EstimatorParams(context);
  lambda_ = {CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, "lambda", params_.find_online(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS), 0,
             false};
  phi_ = {CRVIOS_PARAM_FRONTEND_MAX_FEATURES, "phi", params_.find_online(CRVIOS_PARAM_FRONTEND_MAX_FEATURES), 0, false};
  std::string reason = "adapts:";
  for (const Adapted* a : {&lambda_, &phi_})
    reason += " " + a->id + (a->index >= 0 ? "" : params_.find(a->id) >= 0 ? " (not online: left alone)"
                                                                          : " (not declared: left alone)");
  sdk::set_reason(initial, reason);
  return CRVIOS_OK;
}

int32_t DeltaThresholds::on_resource(const crvios_resource_sample& sample) {
  chi_ = sample.core_usage_percent;
  return CRVIOS_OK;
}

std::optional<double> DeltaThresholds::update(const Adapted& a, double current, double delta, double gain) const {
  const DeclaredParam& p = params_.at(static_cast<size_t>(a.index));
  double step = gain * std::fabs(delta) / 100.0 * a.initial;
  if (p.integer) step = std::max(1.0, std::round(step));
  double target;
  if (delta > 0) {
    double floor_value = std::max(p.min_value, param(min_fraction_) * a.initial);
    if (p.integer) floor_value = std::ceil(floor_value);
    if (current <= floor_value) return std::nullopt;
    target = std::max(floor_value, current - step);
  } else {
    if (current >= a.initial) return std::nullopt;
    target = std::min(a.initial, current + step);
  }
  target = params_.fit(static_cast<size_t>(a.index), target);
  if (target == current) return std::nullopt;
  return target;
}

int32_t DeltaThresholds::on_decide(const crvios_frame_context& frame, crvios_decision& out) {
  out.drop = 0;
  const bool values_ok = frame.estimator_values != nullptr && frame.estimator_param_count == params_.size();
  for (Adapted* a : {&lambda_, &phi_}) {
    if (a->index >= 0 && !a->have_initial && values_ok) {
      a->initial = frame.estimator_values[a->index];
      a->have_initial = true;
    }
  }
  const double kappa_f = frame.frames_since_drop, kappa_p = frame.frames_since_param_change;
  sdk::add_diagnostic(out, "kappa_f", kappa_f);
  sdk::add_diagnostic(out, "kappa_p", kappa_p);
  if (!chi_) {
    sdk::set_reason(out, "no resource sample yet");
    return CRVIOS_OK;
  }
  const double chi = *chi_, delta = chi - param(chi_t_);
  sdk::add_diagnostic(out, "chi", chi);
  sdk::add_diagnostic(out, "chi_T", param(chi_t_));
  sdk::add_diagnostic(out, "delta", delta);

  if (delta > param(delta_0_) && kappa_f > param(kappa_0_f_) &&
      frame.estimator_status != CRVIOS_TRACKING_INITIALIZING) {
    out.drop = 1;
    sdk::set_reason(out, "Delta " + fmt(delta) + " > Delta_0 " + fmt(param(delta_0_)) + " and kappa_f " + fmt(kappa_f) +
                             " > " + fmt(param(kappa_0_f_)) + ": drop");
    return CRVIOS_OK;
  }
  // Algorithm 1's ELSIF: reached also when Delta > Delta_0 but the drop was
  // not allowed; the reason says which guard held it back.
  std::string held;
  if (delta > param(delta_0_))
    held = frame.estimator_status == CRVIOS_TRACKING_INITIALIZING
               ? " (> Delta_0 but estimator initializing: no drop)"
               : " (> Delta_0 but kappa_f " + fmt(kappa_f) + " <= kappa_0_f " + fmt(param(kappa_0_f_)) + ": no drop)";
  if (!(kappa_p > param(kappa_0_p_))) {
    sdk::set_reason(out, "Delta " + fmt(delta) + held + ", kappa_p " + fmt(kappa_p) + " <= kappa_0_p " +
                             fmt(param(kappa_0_p_)) + ": no change");
    return CRVIOS_OK;
  }
  int32_t status = CRVIOS_OK;
  std::string reason = "Delta " + fmt(delta) + held + ":";
  bool changed = false;
  const struct {
    Adapted* a;
    size_t threshold, gain;
  } updates[] = {{&lambda_, delta_1_, gain_lambda_}, {&phi_, delta_2_, gain_phi_}};
  for (const auto& u : updates) {
    // A zero gain leaves the parameter alone (the vins profiles adapt Phi
    // only, as the paper does for VINS-Mono), rather than stepping it by the
    // integer minimum of 1.
    if (u.a->index < 0 || !u.a->have_initial || param(u.gain) <= 0) continue;
    const double current = frame.estimator_values[u.a->index];
    sdk::add_diagnostic(out, u.a->symbol, current);
    sdk::add_diagnostic(out, u.a->symbol + "_initial", u.a->initial);
    double next = current;
    if (std::fabs(delta) > param(u.threshold)) {
      if (const auto moved = update(*u.a, current, delta, param(u.gain))) {
        next = *moved;
        reason += std::string(" ") + (delta > 0 ? "reduce " : "restore ") + u.a->id + " " + fmt(current) + " -> " +
                  fmt(next);
        changed = true;
      }
    }
    // The update branch sets Lambda and Phi whenever it runs, to their
    // current values inside the dead band or at a bound: the request is how
    // the host learns that the branch ran, and restarts kappa_p as
    // Algorithm 1 does (policy_chain.hpp); an unchanged value is not applied.
    if (sdk::add_change(out, u.a->id, next) != CRVIOS_OK) status = CRVIOS_ERR_BUFFER_TOO_SMALL;
  }
  sdk::set_reason(out, changed ? reason : reason + " no change needed");
  return status;
}

}  // namespace crvios::policies
