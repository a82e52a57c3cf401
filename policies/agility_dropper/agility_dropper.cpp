#include "agility_dropper.hpp"

#include <crvios/core/json/nesting.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "crvios/policies/estimator_params.hpp"

namespace crvios::policies {

AgilityDropper::AgilityDropper(const crvios_policy_config& config) : sdk::Policy(config) {
  const std::string text = config.config_json ? config.config_json : "{}";
  if (const auto deep = core::find_json_too_deep(text))
    throw sdk::ConfigError("agility_dropper config " + deep->str());
  const auto c = nlohmann::json::parse(text, nullptr, false);
  if (!c.is_object() || !c.empty())
    throw sdk::ConfigError("agility_dropper takes no config (its settings are parameters); found " + text);
  l_alpha_ = declare_param({"l_alpha", "agility window l_alpha", "IMU samples", 1, 10000, 100, true, false});
  alpha_w_ = declare_param({"alpha_w_threshold", "initial angular-rate threshold alpha_T^w", "rad/s", 0, 20, 0.25, false, false});
  alpha_a_ = declare_param({"alpha_a_threshold", "initial linear-acceleration threshold alpha_T^a", "m/s^2", 0, 50, 0.5, false, false});
  w_min_ = declare_param({"alpha_w_threshold_min", "lowest alpha_T^w", "rad/s", 0, 20, 0.02, false, false});
  w_max_ = declare_param({"alpha_w_threshold_max", "highest alpha_T^w", "rad/s", 0, 20, 2.0, false, false});
  a_min_ = declare_param({"alpha_a_threshold_min", "lowest alpha_T^a", "m/s^2", 0, 50, 0.05, false, false});
  a_max_ = declare_param({"alpha_a_threshold_max", "highest alpha_T^a", "m/s^2", 0, 50, 4.0, false, false});
  step_ = declare_param({"threshold_step", "relative threshold step per adaptation", "", 0, 1, 0.02, false, false});
  kappa_0_f_ = declare_param({"kappa_0_f", "kappa_0,f: a drop needs more processed frames since the last", "frames", 0, 1000, 1, true, false});
  l_i_ = declare_param({"l_i", "queue length l_I", "frames", 1, 10000, 40, true, false});
  n_min_ = declare_param({"n_processed_min", "fewest processed frames in the queue (lower the thresholds below)", "frames", 0, 10000, 28, true, false});
  n_max_ = declare_param({"n_processed_max", "most processed frames in the queue (raise the thresholds above)", "frames", 0, 10000, 34, true, false});
}

int32_t AgilityDropper::on_start(const crvios_policy_context& /*context*/, crvios_decision& initial) {
  if (param(n_min_) > param(n_max_) || param(n_max_) > param(l_i_))
    return fail("agility_dropper: need n_processed_min <= n_processed_max <= l_i", CRVIOS_ERR_BAD_CONFIG);
  if (!(param(w_min_) <= param(alpha_w_) && param(alpha_w_) <= param(w_max_)) ||
      !(param(a_min_) <= param(alpha_a_) && param(alpha_a_) <= param(a_max_)))
    return fail("agility_dropper: need *_threshold_min <= *_threshold <= *_threshold_max", CRVIOS_ERR_BAD_CONFIG);
  threshold_w_ = param(alpha_w_);
  threshold_a_ = param(alpha_a_);
  sdk::set_reason(initial, "agility thresholds w=" + fmt(threshold_w_) + " rad/s, a=" + fmt(threshold_a_) + " m/s^2");
  return CRVIOS_OK;
}

int32_t AgilityDropper::on_imu(const crvios_imu_sample& s) {
  imu_.push_back({s.gyro_i[0], s.gyro_i[1], s.gyro_i[2], s.accel_i[0], s.accel_i[1], s.accel_i[2]});
  while (imu_.size() > static_cast<size_t>(param(l_alpha_))) imu_.pop_front();
  return CRVIOS_OK;
}

std::array<double, 2> AgilityDropper::averages() const {
  if (imu_.empty()) return {0.0, 0.0};
  const double n = static_cast<double>(imu_.size());
  double mean_a[3] = {0, 0, 0};
  double w = 0;
  for (const auto& m : imu_) {
    w += std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    for (int k = 0; k < 3; ++k) mean_a[k] += m[3 + k];
  }
  for (double& v : mean_a) v /= n;
  double a = 0;
  for (const auto& m : imu_) {
    const double dx = m[3] - mean_a[0], dy = m[4] - mean_a[1], dz = m[5] - mean_a[2];
    a += std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  return {w / n, a / n};
}

int32_t AgilityDropper::on_decide(const crvios_frame_context& frame, crvios_decision& out) {
  const auto [w, a] = averages();
  const double kappa_f = frame.frames_since_drop;
  sdk::add_diagnostic(out, "alpha_w_avg", w);
  sdk::add_diagnostic(out, "alpha_a_avg", a);
  sdk::add_diagnostic(out, "alpha_T_w", threshold_w_);
  sdk::add_diagnostic(out, "alpha_T_a", threshold_a_);
  sdk::add_diagnostic(out, "N_P", processed_);
  sdk::add_diagnostic(out, "kappa_f", kappa_f);
  sdk::add_diagnostic(out, "threshold_adapted", last_adaptation_);
  out.drop = 0;
  if (frame.estimator_status == CRVIOS_TRACKING_INITIALIZING) {
    sdk::set_reason(out, "estimator initializing: no drop");
    return CRVIOS_OK;
  }
  if (imu_.size() < static_cast<size_t>(param(l_alpha_))) {
    sdk::set_reason(out, "agility window not full yet");
    return CRVIOS_OK;
  }
  const bool gentle = w < threshold_w_ && a < threshold_a_;
  if (gentle && kappa_f > param(kappa_0_f_)) {
    out.drop = 1;
    sdk::set_reason(out, "low agility: w " + fmt(w) + " < " + fmt(threshold_w_) + " and a " + fmt(a) + " < " +
                             fmt(threshold_a_) + ", kappa_f " + fmt(kappa_f) + " > " + fmt(param(kappa_0_f_)));
  } else if (gentle) {
    sdk::set_reason(out, "low agility but kappa_f " + fmt(kappa_f) + " <= kappa_0_f " + fmt(param(kappa_0_f_)));
  } else {
    sdk::set_reason(out, "agile: w " + fmt(w) + (w < threshold_w_ ? " < " : " >= ") + fmt(threshold_w_) + ", a " +
                             fmt(a) + (a < threshold_a_ ? " < " : " >= ") + fmt(threshold_a_));
  }
  return CRVIOS_OK;
}

int32_t AgilityDropper::on_frame_done(const crvios_frame_outcome& outcome) {
  const int processed = outcome.processed ? 1 : 0;
  queue_.push_back(processed);
  processed_ += processed;
  const size_t l_i = static_cast<size_t>(param(l_i_));
  while (queue_.size() > l_i) {
    processed_ -= queue_.front();
    queue_.pop_front();
  }
  last_adaptation_ = 0;
  if (queue_.size() < l_i) return CRVIOS_OK;  // N(P) over a partial queue would say nothing
  const double factor = 1.0 + param(step_);
  if (processed_ > param(n_max_)) {
    last_adaptation_ = 1;
    threshold_w_ = std::min(threshold_w_ * factor, param(w_max_));
    threshold_a_ = std::min(threshold_a_ * factor, param(a_max_));
  } else if (processed_ < param(n_min_)) {
    last_adaptation_ = -1;
    threshold_w_ = std::max(threshold_w_ / factor, param(w_min_));
    threshold_a_ = std::max(threshold_a_ / factor, param(a_min_));
  }
  return CRVIOS_OK;
}

}  // namespace crvios::policies
