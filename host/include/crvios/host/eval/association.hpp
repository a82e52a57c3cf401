// Association of estimated and ground-truth poses by timestamp, as
// rpg_trajectory_evaluation's associate_timestamps.associate does it: no
// interpolation; every (estimate, gt) pair with |t_est - t_gt| < max_dt is a
// candidate; candidates are taken closest first (ties: lower estimate index,
// then lower gt index), each pose used at most once; matches come out in
// estimate order. On a 200 Hz ground truth this gives the same pairs as evo's
// nearest-within-max_diff rule.
#pragma once

#include "crvios/host/eval/trajectory.hpp"

#include <cstddef>
#include <vector>

namespace crvios::eval {

struct Match {
  size_t gt = 0;   ///< index into the ground truth
  size_t est = 0;  ///< index into the estimate
};

/// rpg's default tolerance (load_stamped_dataset max_diff).
constexpr double kDefaultMaxDtS = 0.02;

std::vector<Match> associate(const Trajectory& gt, const Trajectory& est, double max_dt_s = kDefaultMaxDtS);

}  // namespace crvios::eval
