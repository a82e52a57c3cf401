// deadline: a pose on time every frame, whatever else runs on the core.
// Our extension beyond the CRVIOS paper (policies/deadline/README.md): it
// acts on the frame in hand, from the real-time fields of the frame context
// (queue, latency, busy time), not on chi averaged over a second.
//
// Per frame, in this order (the first rule that applies decides):
//   1. the estimator is initializing, the context has no real-time fields,
//      or the player is offline (queue_capacity 0): process, change nothing;
//   2. processing this frame keeps the gap between processed frames within
//      max_gap_s (the next frame would not): process;
//   3. a newer frame already waits behind this one: drop (it is stale);
//   4. the last pose was later than the deadline and no frame was dropped
//      for it yet: drop, so the estimator catches up;
//   5. the planned stride is n and fewer than n periods passed since the
//      last processed frame: drop;
//   6. process, and apply the planned setting.
//
// The plan, at every frame: the load factor lambda = busy / CPU of the last
// processed frame (player-clock time per CPU ns: the board's slowness times
// 1 / the share of the core left to the estimator) against the least lambda
// seen (the unloaded board) gives the share, hence the others' load o. A
// ladder of settings (Phi, the solve interval and Lambda, the estimator's
// online levers, from its values at the first frame down) has a
// cost per processed frame learned online (mean and a decaying maximum of
// CPU ns at each setting; an unvisited setting is scaled from the nearest
// visited one). The plan is the best setting whose decaying-maximum cost up
// to the pose (the whole frame, or the front-end of an estimator whose pose
// goes out before its back-end work), times lambda, meets the latency
// target (latency_fraction x deadline) at
// a stride of at most 2, the stride being the fewest periods between
// processed frames at which the mean cost fits the busy budget: at most
// `utilization` of the time, and at most (chi_T - margin - o) / (100 - o)
// so that chi stays under chi_T. When none fits, the cheapest setting at
// the stride it needs, capped by max_gap_s. Moving to a cheaper setting or a
// longer stride happens at once; back up only once the better plan has
// fitted with costs inflated by climb_margin for hold_s without a break.
// Deterministic: it uses nothing but its calls' arguments.
#pragma once

#include <crvios/sdk/plugin.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "crvios/policies/estimator_params.hpp"

namespace crvios::policies {

class Deadline : public sdk::Policy {
 public:
  explicit Deadline(const crvios_policy_config& config);
  int32_t on_start(const crvios_policy_context& context, crvios_decision& initial) override;
  int32_t on_resource(const crvios_resource_sample& sample) override;
  int32_t on_decide(const crvios_frame_context& frame, crvios_decision& out) override;
  int32_t on_frame_done(const crvios_frame_outcome& outcome) override;

  /// One rung of the ladder: the values of the levers at that rung.
  struct Setting {
    double features = 0;        ///< Phi; unused without the lever
    double solve_interval = 0;  ///< unused without the lever
    double iterations = 0;      ///< Lambda; unused without the lever
    double prior_weight = 1;       ///< mean cost relative to rung 0 before anything is learned
    double prior_high_weight = 1;  ///< the same for the cost of the dearest frame (a solved one)
    double mean_ns = -1;        ///< learned mean CPU per processed frame, -1 unvisited
    double high_ns = -1;        ///< learned decaying maximum
    /// The same mean and maximum of the CPU before the pose could go out (the
    /// front-end of an estimator that gives its pose before its back-end
    /// work, crvios.pose_first/1); -1 unvisited, or a host without it.
    double pose_mean_ns = -1, pose_high_ns = -1;
  };
  struct Plan {
    size_t rung = 0;
    int stride = 1;
  };

  const std::vector<Setting>& ladder() const { return ladder_; }
  Plan plan() const { return current_; }
  /// The share of its core the estimator had at the last processed frame, in (0, 1].
  double share() const { return share_; }

 private:
  void build_ladder(const crvios_frame_context& frame);
  void learn(const crvios_frame_context& frame);
  /// What cost() predicts: the mean or the high CPU of a processed frame,
  /// or the high CPU up to its pose.
  enum class Cost { Mean, High, Pose };
  /// Predicted CPU ns per processed frame at `rung`; -1 unknown.
  double cost(size_t rung, Cost which) const;
  /// The same as time on the player's clock under the current load, times `inflation`.
  double busy_ns(size_t rung, Cost which, double inflation) const;
  /// The others' share of the core, percent: from the load factor or the latest resource sample.
  double others_percent() const;
  /// Busy time per period that keeps chi under chi_T and the estimator under `utilization`.
  double budget_ns(double period_ns) const;
  int max_stride() const;
  /// The fewest periods between processed frames at which `rung` fits the budget.
  int stride_for(size_t rung, double inflation, double period_ns) const;
  /// The best rung that meets the latency target at a stride of at most 2, else the cheapest.
  size_t choose_rung(double period_ns, double deadline_ns, double inflation) const;
  void replan(int64_t t_ns, double period_ns, double deadline_ns);
  void request(const crvios_frame_context& frame, crvios_decision& out) const;

  size_t deadline_ms_, chi_t_, chi_margin_, max_gap_s_, utilization_, latency_fraction_, hold_s_, climb_margin_,
      min_fraction_;
  EstimatorParams params_;
  long features_index_ = -1, solve_index_ = -1, iterations_index_ = -1;
  double frame_rate_hz_ = 20;
  std::vector<Setting> ladder_;
  bool built_ = false;
  Plan current_;
  std::optional<int64_t> climb_rung_since_, climb_stride_since_;
  // What the last processed frame tells once its CPU time arrives.
  std::optional<size_t> awaiting_cost_;  ///< rung in force when it was processed
  std::optional<int64_t> last_processed_t_ns_;
  double lambda_ = 0, lambda_quiet_ = 0, share_ = 1;
  double others_resource_ = 0;  ///< chi minus the process's own usage, latest sample
  bool late_handled_ = false;   ///< a frame was already dropped for the last late pose
  bool decided_initializing_ = false;  ///< the frame decided last found the estimator initializing
};

}  // namespace crvios::policies
