// Relative error over sub-trajectories, with the definitions of
// rpg_trajectory_evaluation (Trajectory.compute_relative_error_at_subtraj_len,
// compute_trajectory_errors.compute_relative_error, trajectory_utils):
// - distances: travelled distance along the matched ground-truth positions;
// - for every start pose i, the end pose j >= i is the one whose distance
//   from i is closest to the length L, and kept only if that difference is
//   < 0.2 L; fewer than 2 sub-trajectories -> no result for that length;
// - relative motions T_gt_ij = T_gt_i^-1 T_gt_j and T_est_ij (its translation
//   multiplied by the alignment's scale: 1 except sim3; relative motions are
//   otherwise independent of the alignment) give E = T_gt_ij^-1 T_est_ij;
// - translation error ||t(E)|| (m), / L * 100 (%); rotation error angle(E)
//   (deg), / L (deg/m); yaw error |yaw| of R_est_j E R_est_j^T (rzyx), deg.
// The lengths are fractions of the total distance of the whole ground truth
// file, truncated to cm as rpg does (10..50 %).
// One deliberate difference: rpg pairs the k-th found end with start pose k
// (it enumerates the list of found ends), which is the same thing as long as
// only the last starts lack an end; a gap in the estimate longer than 0.4 L
// would shift rpg's pairs, here each end stays with its own start.
// rpg also reports a "gravity" (roll/pitch) error, not computed here.
#pragma once

#include "crvios/host/eval/alignment.hpp"
#include "crvios/host/eval/ate.hpp"
#include "crvios/host/eval/trajectory.hpp"

#include <vector>

namespace crvios::eval {

struct RelativeErrorResult {
  double length_m = 0;       ///< sub-trajectory length L
  double fraction = 0;       ///< of the total gt distance (0 when lengths were given)
  size_t count = 0;          ///< number of sub-trajectories (0: too few, no stats)
  ErrorStats trans_m;        ///< ||t(E)|| in m
  ErrorStats trans_pct;      ///< ||t(E)|| / L * 100
  ErrorStats rot_deg;        ///< angle of E in deg
  ErrorStats rot_deg_per_m;  ///< angle / L
  ErrorStats yaw_deg;        ///< |yaw| of E in the world frame, deg
};

/// Default fractions of the total travelled gt distance: 10..50 %.
inline std::vector<double> default_re_fractions() { return {0.1, 0.2, 0.3, 0.4, 0.5}; }

/// Total travelled distance along a trajectory (sum of position steps).
double path_length(const Trajectory& trajectory);

/// Relative error for each fraction of the total travelled distance of `gt`.
/// Associates with max_dt_s; `alignment` only decides the scale (sim3).
std::vector<RelativeErrorResult> compute_relative_error(const Trajectory& gt, const Trajectory& est,
                                                        const std::vector<double>& fractions = default_re_fractions(),
                                                        Alignment alignment = Alignment::PosYaw,
                                                        double max_dt_s = kDefaultMaxDtS);

/// Same, with absolute lengths in metres (rpg's preset_boxplot_distances).
std::vector<RelativeErrorResult> compute_relative_error_lengths(const Trajectory& gt, const Trajectory& est,
                                                                const std::vector<double>& lengths_m,
                                                                Alignment alignment = Alignment::PosYaw,
                                                                double max_dt_s = kDefaultMaxDtS);

/// The core, on already associated pose pairs (gt_m[k] <-> est_m[k]) and a
/// given scale.
RelativeErrorResult relative_error_matched(const Trajectory& gt_m, const Trajectory& est_m, double length_m,
                                           double scale);

}  // namespace crvios::eval
