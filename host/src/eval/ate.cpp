// Absolute trajectory error.
#include "crvios/host/eval/ate.hpp"

#include "crvios/host/error.hpp"
#include "angles.hpp"

#include <algorithm>
#include <cmath>

namespace crvios::eval {
namespace {

using detail::rad2deg;

// Rotation angle of q, robust near 0 and pi.
double angle_of(const Eigen::Quaterniond& q) { return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())); }

}  // namespace

ErrorStats error_stats(std::vector<double> errors) {
  ErrorStats s;
  s.count = errors.size();
  if (errors.empty()) return s;
  const double n = static_cast<double>(errors.size());
  double sum = 0, sum_sq = 0;
  for (double e : errors) {
    sum += e;
    sum_sq += e * e;
  }
  s.rmse = std::sqrt(sum_sq / n);
  s.mean = sum / n;
  double var = 0;
  for (double e : errors) var += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(var / n);
  std::sort(errors.begin(), errors.end());
  s.min = errors.front();
  s.max = errors.back();
  const size_t m = errors.size() / 2;
  s.median = errors.size() % 2 ? errors[m] : 0.5 * (errors[m - 1] + errors[m]);
  return s;
}

Trajectory transform_trajectory(const Trajectory& trajectory, const SimilarityTransform& S) {
  const Eigen::Quaterniond q_S(S.R);
  Trajectory out = trajectory;
  for (auto& pose : out) {
    pose.p = S.apply(pose.p);
    pose.q = (q_S * pose.q).normalized();
  }
  return out;
}

AteResult compute_ate(const Trajectory& gt, const Trajectory& est, Alignment alignment, double max_dt_s) {
  AteResult r;
  r.alignment = alignment;
  r.matches = associate(gt, est, max_dt_s);
  r.matched = r.matches.size();
  if (r.matches.empty())
    throw InputError("no estimated pose has a ground-truth pose within " + std::to_string(max_dt_s) +
                     " s (estimate " + format_tum_time(est.front().t_ns) + ".." + format_tum_time(est.back().t_ns) +
                     " s, ground truth " + format_tum_time(gt.front().t_ns) + ".." +
                     format_tum_time(gt.back().t_ns) + " s)");
  std::vector<Eigen::Vector3d> p_gt, p_est;
  p_gt.reserve(r.matched);
  p_est.reserve(r.matched);
  for (const auto& m : r.matches) {
    p_gt.push_back(gt[m.gt].p);
    p_est.push_back(est[m.est].p);
  }
  r.transform = align_positions(p_gt, p_est, alignment);
  r.scale = r.transform.s;
  r.aligned_est = transform_trajectory(est, r.transform);

  r.t_ns.reserve(r.matched);
  r.trans_err_m.reserve(r.matched);
  r.rot_err_deg.reserve(r.matched);
  for (const auto& m : r.matches) {
    const StampedPose& a = r.aligned_est[m.est];
    const StampedPose& g = gt[m.gt];
    r.t_ns.push_back(a.t_ns);
    r.trans_err_m.push_back((g.p - a.p).norm());
    r.rot_err_deg.push_back(rad2deg(angle_of(a.q * g.q.conjugate())));
  }
  const ErrorStats t = error_stats(r.trans_err_m);
  const ErrorStats q = error_stats(r.rot_err_deg);
  r.trans_rmse_m = t.rmse;
  r.trans_mean_m = t.mean;
  r.trans_median_m = t.median;
  r.trans_max_m = t.max;
  r.rot_rmse_deg = q.rmse;
  r.rot_mean_deg = q.mean;
  r.rot_median_deg = q.median;
  r.rot_max_deg = q.max;
  return r;
}

}  // namespace crvios::eval
