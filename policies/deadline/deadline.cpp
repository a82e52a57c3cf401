#include "deadline.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace crvios::policies {

namespace {

/// The ladder's rungs: Phi as a fraction of its value at the first frame,
/// the factor on the solve interval, and Lambda as a fraction; cheapest
/// last. The order is a choice, not a measurement: Phi first (the cost that
/// scales most), the solve interval and Lambda on the lower rungs. Kept
/// against a variant with Lambda >= 1/2 and the interval doubled only on
/// the last two rungs, which reset vins twice on V1_02 seed 1 under the
/// periodic stress (this ladder: no reset on that run).
struct Rung {
  double features_fraction;
  double solve_factor;
  double iterations_fraction;
};
constexpr Rung kRungs[] = {{1.0, 1, 1.0},  {0.75, 1, 1.0}, {0.55, 1, 0.75},
                           {0.55, 2, 0.5}, {0.4, 2, 0.5},  {0.0, 2, 0.25}};  // 0: min_fraction

constexpr double kMeanRate = 0.2;      ///< weight of a new frame in the learned mean
constexpr double kHighDecay = 0.95;    ///< per processed frame, of the learned maximum's excess over the mean
constexpr double kFixedShare = 0.35;   ///< prior: the part of a frame's cost that Phi does not scale
constexpr double kSolveShare = 0.4;    ///< prior: the part of the mean cost that the solve interval divides
constexpr double kIterationShare = 0.3;  ///< prior: the part of a frame's cost that the iterations scale

}  // namespace

Deadline::Deadline(const crvios_policy_config& config) : sdk::Policy(config) {
  const std::string text = config.config_json ? config.config_json : "{}";
  const auto c = nlohmann::json::parse(text, nullptr, false);
  if (!c.is_object() || !c.empty())
    throw sdk::ConfigError("deadline takes no config (its settings are parameters); found " + text);
  deadline_ms_ = declare_param({"deadline_ms", "pose latency deadline (0: two frame periods)", "ms", 0, 10000, 0,
                                false, false});
  chi_t_ = declare_param({"chi_threshold", "chi_T: the core usage to stay under", "%", 1, 100, 95, false, false});
  chi_margin_ = declare_param({"chi_margin", "planned distance under chi_T", "%", 0, 50, 2, false, false});
  max_gap_s_ = declare_param({"max_gap_s", "longest time between processed frames", "s", 0.05, 10, 0.3, false, false});
  utilization_ = declare_param({"utilization", "most of the time the estimator is planned busy", "", 0.05, 1, 0.9,
                                false, false});
  latency_fraction_ = declare_param({"latency_fraction", "planned frame time as a fraction of the deadline", "", 0.1,
                                     1, 0.8, false, false});
  hold_s_ = declare_param({"hold_s", "how long a better setting must fit before the policy climbs to it", "s", 0, 60,
                           1, false, false});
  climb_margin_ = declare_param({"climb_margin", "factor on the costs when testing a climb", "", 1, 4, 1.3, false,
                                 false});
  min_fraction_ = declare_param({"min_fraction", "lowest Phi as a fraction of its value at the first frame", "",
                                 0.05, 1, 0.3, false, false});
}

int32_t Deadline::on_start(const crvios_policy_context& context, crvios_decision& initial) {
  params_ = EstimatorParams(context);
  features_index_ = params_.find_online(CRVIOS_PARAM_FRONTEND_MAX_FEATURES);
  solve_index_ = params_.find_online(CRVIOS_PARAM_BACKEND_SOLVE_INTERVAL);
  iterations_index_ = params_.find_online(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS);
  if (context.frame_rate_hz > 0) frame_rate_hz_ = context.frame_rate_hz;
  std::string levers = "levers: frame drops";
  if (features_index_ >= 0) levers += ", " CRVIOS_PARAM_FRONTEND_MAX_FEATURES;
  if (solve_index_ >= 0) levers += ", " CRVIOS_PARAM_BACKEND_SOLVE_INTERVAL;
  if (iterations_index_ >= 0) levers += ", " CRVIOS_PARAM_BACKEND_MAX_ITERATIONS;
  sdk::set_reason(initial, levers);
  return CRVIOS_OK;
}

int32_t Deadline::on_resource(const crvios_resource_sample& sample) {
  others_resource_ = std::clamp(sample.core_usage_percent - sample.process_usage_percent, 0.0, 100.0);
  return CRVIOS_OK;
}

void Deadline::build_ladder(const crvios_frame_context& frame) {
  built_ = true;
  const double features0 = features_index_ >= 0 ? frame.estimator_values[features_index_] : 0;
  const double solve0 = solve_index_ >= 0 ? frame.estimator_values[solve_index_] : 0;
  const double iterations0 = iterations_index_ >= 0 ? frame.estimator_values[iterations_index_] : 0;
  const double floor_fraction = param(min_fraction_);
  for (const Rung& r : kRungs) {
    Setting s;
    const double fraction = std::max(r.features_fraction, floor_fraction);
    if (features_index_ >= 0) s.features = params_.fit(static_cast<size_t>(features_index_), fraction * features0);
    if (solve_index_ >= 0) s.solve_interval = params_.fit(static_cast<size_t>(solve_index_), r.solve_factor * solve0);
    if (iterations_index_ >= 0)
      s.iterations = params_.fit(static_cast<size_t>(iterations_index_), r.iterations_fraction * iterations0);
    const double used_fraction = features0 > 0 ? s.features / features0 : 1.0;
    const double solve_ratio = solve0 > 0 && s.solve_interval > 0 ? solve0 / s.solve_interval : 1.0;
    const double iterations_ratio = iterations0 > 0 ? s.iterations / iterations0 : 1.0;
    s.prior_high_weight = (kFixedShare + (1 - kFixedShare) * used_fraction) *
                          (1 - kIterationShare + kIterationShare * iterations_ratio);
    s.prior_weight = s.prior_high_weight * (1 - kSolveShare + kSolveShare * solve_ratio);
    const bool same = !ladder_.empty() && ladder_.back().features == s.features &&
                      ladder_.back().solve_interval == s.solve_interval &&
                      ladder_.back().iterations == s.iterations;
    if (!same) ladder_.push_back(s);
  }
}

void Deadline::learn(const crvios_frame_context& frame) {
  if (!awaiting_cost_ || frame.last_frame_cpu_ns <= 0) return;
  const double cpu = static_cast<double>(frame.last_frame_cpu_ns);
  const size_t visited = *awaiting_cost_;
  Setting& s = ladder_[visited];
  s.mean_ns = s.mean_ns < 0 ? cpu : s.mean_ns + kMeanRate * (cpu - s.mean_ns);
  s.high_ns = s.high_ns < 0 ? cpu : std::max(cpu, s.mean_ns + (s.high_ns - s.mean_ns) * kHighDecay);
  const bool pose_known = crvios_frame_context_has_pose_cpu(&frame) && frame.last_frame_pose_cpu_ns > 0;
  if (pose_known) {
    // As the frame's: equal to them when the pose waits for the whole frame.
    const double pose = std::min(cpu, static_cast<double>(frame.last_frame_pose_cpu_ns));
    s.pose_mean_ns = s.pose_mean_ns < 0 ? pose : s.pose_mean_ns + kMeanRate * (pose - s.pose_mean_ns);
    s.pose_high_ns =
        s.pose_high_ns < 0 ? pose : std::max(pose, s.pose_mean_ns + (s.pose_high_ns - s.pose_mean_ns) * kHighDecay);
  }
  // A spike is forgotten on every rung, visited or not: else one dear frame
  // at a rung the policy then leaves would keep it from ever coming back.
  for (size_t r = 0; r < ladder_.size(); ++r) {
    Setting& other = ladder_[r];
    if (r != visited && other.high_ns >= 0) other.high_ns = other.mean_ns + (other.high_ns - other.mean_ns) * kHighDecay;
    if (r != visited && other.pose_high_ns >= 0)
      other.pose_high_ns = other.pose_mean_ns + (other.pose_high_ns - other.pose_mean_ns) * kHighDecay;
  }
  awaiting_cost_.reset();
  late_handled_ = false;
  if (frame.last_frame_busy_ns <= 0) return;
  lambda_ = static_cast<double>(frame.last_frame_busy_ns) / cpu;
  lambda_quiet_ = lambda_quiet_ > 0 ? std::min(lambda_quiet_, lambda_) : lambda_;
  share_ = std::clamp(lambda_quiet_ / lambda_, 0.01, 1.0);
}

double Deadline::cost(size_t rung, Cost which) const {
  const auto learned = [&](size_t r) {
    const Setting& s = ladder_[r];
    return which == Cost::Mean ? s.mean_ns : which == Cost::High ? s.high_ns : s.pose_high_ns;
  };
  // The solve interval divides the mean cost, not the cost of a solved frame.
  const auto prior = [&](size_t r) {
    return which == Cost::Mean ? ladder_[r].prior_weight : ladder_[r].prior_high_weight;
  };
  if (learned(rung) >= 0) return learned(rung);
  // The nearest visited rung, scaled by the priors (the cheaper side first on a tie).
  for (size_t d = 1; d < ladder_.size(); ++d) {
    for (const long r : {static_cast<long>(rung + d), static_cast<long>(rung) - static_cast<long>(d)}) {
      if (r < 0 || r >= static_cast<long>(ladder_.size()) || learned(static_cast<size_t>(r)) < 0) continue;
      return learned(static_cast<size_t>(r)) * prior(rung) / prior(static_cast<size_t>(r));
    }
  }
  // No pose time known anywhere (a host without it): the whole frame's.
  return which == Cost::Pose ? cost(rung, Cost::High) : -1;
}

double Deadline::others_percent() const { return std::max(100.0 * (1.0 - share_), others_resource_); }

double Deadline::budget_ns(double period_ns) const {
  const double others = others_percent();
  const double room = param(chi_t_) - param(chi_margin_) - others;
  const double chi_fraction = others < 99.0 ? std::max(0.01, room / (100.0 - others)) : 0.01;
  return std::min(param(utilization_), chi_fraction) * period_ns;
}

int Deadline::max_stride() const {
  return std::max(1, static_cast<int>(std::floor(param(max_gap_s_) * frame_rate_hz_ + 1e-9)));
}

double Deadline::busy_ns(size_t rung, Cost which, double inflation) const {
  return cost(rung, which) * inflation * (lambda_ > 0 ? lambda_ : 1.0);
}

int Deadline::stride_for(size_t rung, double inflation, double period_ns) const {
  const double needed = std::ceil(busy_ns(rung, Cost::Mean, inflation) / budget_ns(period_ns) - 1e-9);
  return std::clamp(static_cast<int>(std::min(needed, 1e6)), 1, max_stride());
}

size_t Deadline::choose_rung(double period_ns, double deadline_ns, double inflation) const {
  const double latency_target = param(latency_fraction_) * deadline_ns;
  const double two_periods = std::min(2, max_stride()) * budget_ns(period_ns);
  for (size_t r = 0; r < ladder_.size(); ++r)
    if (busy_ns(r, Cost::Pose, inflation) <= latency_target && busy_ns(r, Cost::Mean, inflation) <= two_periods)
      return r;
  return ladder_.size() - 1;
}

void Deadline::replan(int64_t t_ns, double period_ns, double deadline_ns) {
  if (ladder_.empty() || cost(0, Cost::Mean) < 0) return;
  const int64_t hold_ns = std::llround(param(hold_s_) * 1e9);
  const double margin = param(climb_margin_);
  // Down at once; up once a better value has fitted with margin for hold_s.
  const auto move = [&](auto& value, auto needed, auto roomy, std::optional<int64_t>& since) {
    if (needed > value) {
      value = needed;
      since.reset();
    } else if (roomy < value) {
      if (!since) since = t_ns;
      if (t_ns - *since >= hold_ns) {
        value = roomy;
        since.reset();
      }
    } else {
      since.reset();
    }
  };
  move(current_.rung, choose_rung(period_ns, deadline_ns, 1.0), choose_rung(period_ns, deadline_ns, margin),
       climb_rung_since_);
  move(current_.stride, stride_for(current_.rung, 1.0, period_ns), stride_for(current_.rung, margin, period_ns),
       climb_stride_since_);
}

void Deadline::request(const crvios_frame_context& frame, crvios_decision& out) const {
  if (ladder_.empty()) return;
  const Setting& s = ladder_[current_.rung];
  const bool values_ok = frame.estimator_values != nullptr && frame.estimator_param_count == params_.size();
  if (!values_ok) return;
  if (features_index_ >= 0 && frame.estimator_values[features_index_] != s.features)
    sdk::add_change(out, CRVIOS_PARAM_FRONTEND_MAX_FEATURES, s.features);
  if (solve_index_ >= 0 && frame.estimator_values[solve_index_] != s.solve_interval)
    sdk::add_change(out, CRVIOS_PARAM_BACKEND_SOLVE_INTERVAL, s.solve_interval);
  if (iterations_index_ >= 0 && frame.estimator_values[iterations_index_] != s.iterations)
    sdk::add_change(out, CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, s.iterations);
}

int32_t Deadline::on_decide(const crvios_frame_context& frame, crvios_decision& out) {
  out.drop = 0;
  if (!crvios_frame_context_has_realtime(&frame) || frame.queue_capacity == 0) {
    sdk::set_reason(out, frame.queue_capacity == 0 && crvios_frame_context_has_realtime(&frame)
                             ? "offline: no deadline"
                             : "the host sends no real-time fields: no deadline");
    return CRVIOS_OK;
  }
  const double period_ns = frame.frame_period_ns > 0 ? static_cast<double>(frame.frame_period_ns) : 1e9 / frame_rate_hz_;
  const double deadline_ns = param(deadline_ms_) > 0 ? param(deadline_ms_) * 1e6 : 2 * period_ns;
  const bool values_ok = frame.estimator_values != nullptr && frame.estimator_param_count == params_.size();
  if (!built_ && values_ok) build_ladder(frame);
  learn(frame);
  decided_initializing_ = frame.estimator_status == CRVIOS_TRACKING_INITIALIZING;
  replan(frame.t_ns, period_ns, deadline_ns);

  sdk::add_diagnostic(out, "chi_T", param(chi_t_));
  sdk::add_diagnostic(out, "share", share_);
  sdk::add_diagnostic(out, "others", others_percent());
  sdk::add_diagnostic(out, "rung", static_cast<double>(current_.rung));
  sdk::add_diagnostic(out, "stride", current_.stride);
  sdk::add_diagnostic(out, "waiting", frame.frames_waiting);
  if (!ladder_.empty() && cost(current_.rung, Cost::Mean) >= 0)
    sdk::add_diagnostic(out, "busy_pred_ms", busy_ns(current_.rung, Cost::Mean, 1.0) * 1e-6);

  if (frame.estimator_status == CRVIOS_TRACKING_INITIALIZING) {
    sdk::set_reason(out, "estimator initializing: no drop");
    return CRVIOS_OK;
  }
  const double seq_period_ns = 1e9 / frame_rate_hz_;
  const double since_ns = last_processed_t_ns_ ? static_cast<double>(frame.t_ns - *last_processed_t_ns_)
                                               : std::numeric_limits<double>::infinity();
  const auto drop = [&](const std::string& why) {
    out.drop = 1;
    sdk::set_reason(out, why);
    return CRVIOS_OK;
  };
  if (frame.frames_waiting > 0)
    return drop("stale: " + fmt(frame.frames_waiting) + " newer frame(s) waiting");
  const bool gap_forces = since_ns + seq_period_ns > param(max_gap_s_) * 1e9;
  if (!gap_forces) {
    if (frame.last_pose_latency_ns > deadline_ns && !late_handled_) {
      late_handled_ = true;
      return drop("last pose late: " + fmt(static_cast<double>(frame.last_pose_latency_ns) * 1e-6) + " ms > " +
                  fmt(deadline_ns * 1e-6) + " ms");
    }
    if (current_.stride > 1 && since_ns < (current_.stride - 0.5) * seq_period_ns)
      return drop("budget: 1 frame in " + fmt(current_.stride) + " (share " + fmt(share_) + ")");
  }
  request(frame, out);
  sdk::set_reason(out, std::string(gap_forces && current_.stride > 1 ? "max gap: process" : "process") + " at rung " +
                           fmt(static_cast<double>(current_.rung)) + ", 1 in " + fmt(current_.stride));
  return CRVIOS_OK;
}

int32_t Deadline::on_frame_done(const crvios_frame_outcome& outcome) {
  if (!outcome.processed) return CRVIOS_OK;
  last_processed_t_ns_ = outcome.t_ns;
  // A frame that finds the estimator initializing costs what initialization
  // costs (vins's structure from motion: ten times a tracked frame), not
  // what the setting does: it teaches the cost model nothing.
  if (!ladder_.empty() && !decided_initializing_) awaiting_cost_ = current_.rung;
  return CRVIOS_OK;
}

}  // namespace crvios::policies
