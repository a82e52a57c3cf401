// Absolute trajectory error (ATE) after alignment, with the definitions of
// rpg_trajectory_evaluation (Trajectory.align_trajectory over all matched
// poses, compute_trajectory_errors.compute_absolute_error):
//   translation error e_i = || p_gt_i - (s R p_est_i + t) ||
//   rotation error: angle of (R R_est_i) R_gt_i^T, in degrees
//   RMSE = sqrt(mean(e_i^2)).
// Under se3 the translation RMSE is also evo's APE (translation part, -a).
#pragma once

#include "crvios/host/eval/alignment.hpp"
#include "crvios/host/eval/association.hpp"
#include "crvios/host/eval/trajectory.hpp"

#include <vector>

namespace crvios::eval {

struct ErrorStats {
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0;
  size_t count = 0;
};

/// Statistics of a list of errors (median of an even count: mean of the two
/// middle values, as numpy). All zero for an empty list.
ErrorStats error_stats(std::vector<double> errors);

struct AteResult {
  Alignment alignment = Alignment::PosYaw;
  double trans_rmse_m = 0, trans_mean_m = 0, trans_median_m = 0, trans_max_m = 0;
  double rot_rmse_deg = 0, rot_mean_deg = 0, rot_median_deg = 0, rot_max_deg = 0;
  double scale = 1.0;  ///< s of the alignment (1 unless sim3)
  size_t matched = 0;
  SimilarityTransform transform;  ///< applied to the estimate
  std::vector<Match> matches;
  std::vector<int64_t> t_ns;          ///< estimate time of each match
  std::vector<double> trans_err_m;    ///< per match
  std::vector<double> rot_err_deg;    ///< per match
  Trajectory aligned_est;             ///< the whole estimate after alignment (all poses)
};

/// Associates (see associate()), aligns over all matches, and measures.
/// Throws InputError when fewer poses match than the alignment needs.
AteResult compute_ate(const Trajectory& gt, const Trajectory& est, Alignment alignment,
                      double max_dt_s = kDefaultMaxDtS);

/// Applies S to a trajectory: p' = s R p + t, q' = R q.
Trajectory transform_trajectory(const Trajectory& trajectory, const SimilarityTransform& S);

}  // namespace crvios::eval
