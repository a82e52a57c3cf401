#include "crvios/host/run/divergence.hpp"

#include <algorithm>
#include <cmath>

#include "crvios/host/number_text.hpp"

namespace crvios::run {

namespace {

bool finite(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

std::string vector_text(const double* v, int n) {
  std::string out = "(";
  for (int i = 0; i < n; ++i) out += (i == 0 ? "" : ", ") + number_text(v[i]);
  return out + ")";
}

double norm3(const double* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

}  // namespace

std::optional<std::string> DivergenceDetector::non_finite(const crvios_state& s) const {
  if ((s.flags & CRVIOS_STATE_POSE_VALID) != 0) {
    if (!finite(s.p_w_i, 3)) return "non-finite position p_w_i " + vector_text(s.p_w_i, 3);
    if (!finite(s.q_w_i, 4)) return "non-finite orientation q_w_i " + vector_text(s.q_w_i, 4);
    const double q2 = s.q_w_i[0] * s.q_w_i[0] + s.q_w_i[1] * s.q_w_i[1] + s.q_w_i[2] * s.q_w_i[2] +
                      s.q_w_i[3] * s.q_w_i[3];
    if (q2 < 1e-12) return "zero orientation quaternion q_w_i";
  }
  if ((s.flags & CRVIOS_STATE_VELOCITY_VALID) != 0 && !finite(s.v_w_i, 3))
    return "non-finite velocity v_w_i " + vector_text(s.v_w_i, 3);
  return std::nullopt;
}

std::optional<std::string> DivergenceDetector::covariance(const crvios_state& s) const {
  if ((s.flags & CRVIOS_STATE_COVARIANCE_VALID) == 0) return std::nullopt;
  if (!finite(s.covariance_pose, 36)) return "non-finite entry in the pose covariance";
  for (int i = 0; i < 6; ++i)
    if (s.covariance_pose[i * 7] < 0)
      return "negative variance " + number_text(s.covariance_pose[i * 7]) + " on the pose covariance's diagonal (" +
             std::to_string(i) + ")";
  // Order [dtheta, dp]: the position variances are diagonal entries 3..5.
  double max_variance = 0;
  for (int i = 3; i < 6; ++i) max_variance = std::max(max_variance, s.covariance_pose[i * 7]);
  const double sigma = std::sqrt(max_variance);
  if (sigma > settings_.max_position_sigma_m)
    return "position sigma " + number_text(sigma) + " m > " + number_text(settings_.max_position_sigma_m) + " m";
  return std::nullopt;
}

std::optional<DivergenceEvent> DivergenceDetector::check(const crvios_state& s, int64_t t_ns, uint64_t frame_index) {
  if (!settings_.enabled) return std::nullopt;
  DivergenceEvent event;
  event.t_ns = t_ns;
  event.frame_index = frame_index;
  auto met = [&](const char* criterion, std::string reason) {
    event.criterion = criterion;
    event.reason = std::move(reason);
    return event;
  };
  if (auto why = non_finite(s)) return met("non_finite", *why);
  if (auto why = covariance(s)) return met("covariance", *why);
  if ((s.flags & CRVIOS_STATE_VELOCITY_VALID) != 0) {
    const double speed = norm3(s.v_w_i);
    if (speed > settings_.max_speed_mps)
      return met("speed", "speed |v_w_i| " + number_text(speed) + " m/s > " + number_text(settings_.max_speed_mps) +
                              " m/s");
  }
  if ((s.flags & CRVIOS_STATE_POSE_VALID) == 0) return std::nullopt;
  if (has_previous_ && t_ns >= previous_t_ns_) {
    const double dt = static_cast<double>(t_ns - previous_t_ns_) * 1e-9;
    const double d[3] = {s.p_w_i[0] - previous_p_w_i_[0], s.p_w_i[1] - previous_p_w_i_[1],
                         s.p_w_i[2] - previous_p_w_i_[2]};
    const double step = norm3(d);
    const double limit = settings_.max_speed_mps * dt + settings_.step_tolerance_m;
    if (step > limit)
      return met("position_jump", "position step " + number_text(step) + " m in " + number_text(dt) + " s > " +
                                      number_text(limit) + " m (max_speed_mps * dt + step_tolerance_m)");
  }
  has_previous_ = true;
  previous_t_ns_ = t_ns;
  for (int i = 0; i < 3; ++i) previous_p_w_i_[i] = s.p_w_i[i];
  return std::nullopt;
}

}  // namespace crvios::run
