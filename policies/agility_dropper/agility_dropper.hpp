// agility_dropper: the agility branch of Algorithm 1. A frame is dropped
// when the motion is gentle (both averages below their thresholds) and more
// than kappa_0_f frames were processed since the last drop; the thresholds
// adapt so that the number of processed frames N(P) among the last l_I stays
// between n_processed_min and n_processed_max.
//
// Agility, over the last l_alpha IMU samples (not frames):
//   alpha_w_avg = mean |gyro_n|                      rad/s
//   alpha_a_avg = mean |accel_n - mean(accel)|       m/s^2
// The specific force minus its window mean is the linear acceleration with
// gravity (and the slowly varying bias) removed, without needing an
// orientation estimate: |a| - g would miss horizontal accelerations (|g+a_h|
// - g ~ a_h^2/2g), and a rotation turns the gravity direction in the body
// frame, which is agility as well.
//
// Threshold adaptation (Algorithm 1 lines 18-25, the paper's C0/C1 read as
// the sensible maximum/minimum): after every frame outcome (processed by
// the host or dropped by any policy), once the queue holds l_I outcomes:
//   N(P) > n_processed_max -> thresholds *= (1 + threshold_step)   (drop more)
//   N(P) < n_processed_min -> thresholds /= (1 + threshold_step)   (drop less)
// each kept inside [*_threshold_min, *_threshold_max].
// Never drops while the estimator is INITIALIZING.
#pragma once

#include <crvios/sdk/plugin.hpp>

#include <array>
#include <deque>

namespace crvios::policies {

class AgilityDropper : public sdk::Policy {
 public:
  explicit AgilityDropper(const crvios_policy_config& config);
  int32_t on_start(const crvios_policy_context& context, crvios_decision& initial) override;
  int32_t on_imu(const crvios_imu_sample& sample) override;
  int32_t on_decide(const crvios_frame_context& frame, crvios_decision& out) override;
  int32_t on_frame_done(const crvios_frame_outcome& outcome) override;

  double threshold_w() const { return threshold_w_; }
  double threshold_a() const { return threshold_a_; }
  /// N(P): processed frames among the queued outcomes.
  int processed_in_queue() const { return processed_; }
  size_t queue_size() const { return queue_.size(); }
  /// Current averages (0 before any sample).
  std::array<double, 2> averages() const;

 private:
  size_t l_alpha_, alpha_w_, alpha_a_, w_min_, w_max_, a_min_, a_max_, step_, kappa_0_f_, l_i_, n_min_, n_max_;
  std::deque<std::array<double, 6>> imu_;  ///< gyro xyz, accel xyz
  std::deque<int> queue_;                   ///< 1 processed, 0 dropped
  int processed_ = 0;
  double threshold_w_ = 0, threshold_a_ = 0;
  /// The threshold adaptation made after the latest outcome: +1 raised
  /// (N(P) > n_processed_max), -1 lowered (N(P) < n_processed_min), 0 none;
  /// logged with the next decision, which is the first one it affects.
  int last_adaptation_ = 0;
};

}  // namespace crvios::policies
