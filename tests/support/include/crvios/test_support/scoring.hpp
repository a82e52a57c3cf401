// Trajectory scores for tests that hold positions in memory, through the
// host's own evaluation (crvios::eval), so that tests and `crvios eval` agree.
#pragma once

#include <crvios/host/eval/ate.hpp>

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace crvios::test_support {

/// Translation RMSE after posyaw alignment (rpg_trajectory_evaluation's
/// 4-DoF alignment) of the positions est[k] onto gt[k], paired by index.
inline double posyaw_rmse(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& gt) {
  if (est.size() != gt.size() || est.empty()) throw std::invalid_argument("posyaw_rmse: sizes differ or are zero");
  eval::Trajectory e(est.size()), g(gt.size());
  for (size_t k = 0; k < est.size(); ++k) {
    // One second apart, so that association pairs exactly index with index.
    e[k].t_ns = g[k].t_ns = static_cast<int64_t>(k) * 1000000000LL;
    e[k].p = est[k];
    g[k].p = gt[k];
  }
  return eval::compute_ate(g, e, eval::Alignment::PosYaw).trans_rmse_m;
}

}  // namespace crvios::test_support
