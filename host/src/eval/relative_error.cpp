// Relative (odometry) error over sub-trajectories of given travelled length.
#include "crvios/host/eval/relative_error.hpp"

#include "crvios/host/error.hpp"
#include "angles.hpp"

#include <algorithm>
#include <cmath>

namespace crvios::eval {
namespace {

using detail::rad2deg;

// Cumulative travelled distance, summed in order like numpy's cumsum.
std::vector<double> distances_from_start(const Trajectory& traj) {
  std::vector<double> d(traj.size(), 0.0);
  for (size_t i = 1; i < traj.size(); ++i) d[i] = d[i - 1] + (traj[i].p - traj[i - 1].p).norm();
  return d;
}

// End index of the sub-trajectory starting at `start`: the first index whose
// distance is strictly closest to d[start] + length, within max_diff; -1 if none.
long end_index(const std::vector<double>& d, size_t start, double length, double max_diff) {
  const double target = d[start] + length;
  // d is non-decreasing: only indices with d in (target - max_diff, target + max_diff) qualify.
  auto lo = std::lower_bound(d.begin() + static_cast<long>(start), d.end(), target - max_diff);
  long best = -1;
  double best_err = max_diff;
  for (auto it = lo; it != d.end() && *it < target + max_diff; ++it) {
    const double err = std::abs(*it - target);
    if (err < best_err) {
      best_err = err;
      best = it - d.begin();
    }
  }
  return best;
}

struct Rigid {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

Rigid relative(const StampedPose& a, const StampedPose& b) {
  const Eigen::Matrix3d Ra = a.q.toRotationMatrix();
  return {Ra.transpose() * b.q.toRotationMatrix(), Ra.transpose() * (b.p - a.p)};
}

// Angle from the trace, clamped, as rpg's compute_angle.
double angle_from_trace(const Eigen::Matrix3d& R) {
  return std::acos(std::min(1.0, std::max(-1.0, (R.trace() - 1.0) / 2.0)));
}

std::vector<double> lengths_from_fractions(const Trajectory& gt, const std::vector<double>& fractions) {
  const double total = path_length(gt);
  std::vector<double> lengths;
  for (double f : fractions) {
    if (!(f > 0) || !std::isfinite(f))
      throw InputError("relative error: sub-trajectory fraction must be positive, got " + std::to_string(f));
    // rpg truncates the preset lengths to 2 decimals (cm).
    lengths.push_back(std::trunc(f * total * 100.0) / 100.0);
  }
  return lengths;
}

}  // namespace

double path_length(const Trajectory& trajectory) {
  double total = 0;
  for (size_t i = 1; i < trajectory.size(); ++i) total += (trajectory[i].p - trajectory[i - 1].p).norm();
  return total;
}

RelativeErrorResult relative_error_matched(const Trajectory& gt_m, const Trajectory& est_m, double length_m,
                                           double scale) {
  if (gt_m.size() != est_m.size()) throw std::invalid_argument("relative_error_matched: sizes differ");
  RelativeErrorResult r;
  r.length_m = length_m;
  if (!(length_m > 0)) return r;
  const std::vector<double> d = distances_from_start(gt_m);
  const double max_diff = 0.2 * length_m;
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t i = 0; i < d.size(); ++i) {
    const long j = end_index(d, i, length_m, max_diff);
    if (j >= 0) pairs.emplace_back(i, static_cast<size_t>(j));
  }
  if (pairs.size() < 2) return r;  // rpg: "Too few samples! Will not compute."

  std::vector<double> e_trans, e_pct, e_rot, e_rot_per_m, e_yaw;
  for (const auto& [i, j] : pairs) {
    Rigid est_ij = relative(est_m[i], est_m[j]);
    est_ij.t *= scale;
    const Rigid gt_ij = relative(gt_m[i], gt_m[j]);
    // E = T_gt_ij^-1 T_est_ij
    const Eigen::Matrix3d R_E = gt_ij.R.transpose() * est_ij.R;
    const Eigen::Vector3d t_E = gt_ij.R.transpose() * (est_ij.t - gt_ij.t);
    // rpg reports E rotated into the (estimate's) world frame at the end pose;
    // norm and angle do not change, the yaw does.
    const Eigen::Matrix3d R_c2 = est_m[j].q.toRotationMatrix();
    const Eigen::Matrix3d R_E_w = R_c2 * R_E * R_c2.transpose();
    const double tn = t_E.norm();
    const double ang = rad2deg(angle_from_trace(R_E));
    e_trans.push_back(tn);
    e_pct.push_back(tn / length_m * 100.0);
    e_rot.push_back(ang);
    e_rot_per_m.push_back(ang / length_m);
    e_yaw.push_back(std::abs(rad2deg(std::atan2(R_E_w(1, 0), R_E_w(0, 0)))));
  }
  r.count = pairs.size();
  r.trans_m = error_stats(e_trans);
  r.trans_pct = error_stats(e_pct);
  r.rot_deg = error_stats(e_rot);
  r.rot_deg_per_m = error_stats(e_rot_per_m);
  r.yaw_deg = error_stats(e_yaw);
  return r;
}

std::vector<RelativeErrorResult> compute_relative_error_lengths(const Trajectory& gt, const Trajectory& est,
                                                                const std::vector<double>& lengths_m,
                                                                Alignment alignment, double max_dt_s) {
  const auto matches = associate(gt, est, max_dt_s);
  Trajectory gt_m, est_m;
  for (const auto& m : matches) {
    gt_m.push_back(gt[m.gt]);
    est_m.push_back(est[m.est]);
  }
  double scale = 1.0;
  if (alignment == Alignment::Sim3) {
    std::vector<Eigen::Vector3d> p_gt, p_est;
    for (size_t k = 0; k < gt_m.size(); ++k) {
      p_gt.push_back(gt_m[k].p);
      p_est.push_back(est_m[k].p);
    }
    scale = align_positions(p_gt, p_est, Alignment::Sim3).s;
  }
  std::vector<RelativeErrorResult> out;
  for (double L : lengths_m) {
    if (!(L > 0) || !std::isfinite(L))
      throw InputError("relative error: sub-trajectory length must be positive, got " + std::to_string(L));
    out.push_back(relative_error_matched(gt_m, est_m, L, scale));
  }
  return out;
}

std::vector<RelativeErrorResult> compute_relative_error(const Trajectory& gt, const Trajectory& est,
                                                        const std::vector<double>& fractions, Alignment alignment,
                                                        double max_dt_s) {
  auto out = compute_relative_error_lengths(gt, est, lengths_from_fractions(gt, fractions), alignment, max_dt_s);
  for (size_t k = 0; k < out.size(); ++k) out[k].fraction = fractions[k];
  return out;
}

}  // namespace crvios::eval
