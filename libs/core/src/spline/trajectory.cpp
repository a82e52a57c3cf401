#include "crvios/core/spline/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace crvios::core {

namespace {

Eigen::Quaterniond quat(const Eigen::Vector4d& v) { return Eigen::Quaterniond(v[0], v[1], v[2], v[3]); }

}  // namespace

Trajectory::Trajectory(UniformBSpline<3> position, UniformBSpline<4> rotation)
    : position_(std::move(position)), rotation_(std::move(rotation)) {}

double Trajectory::t_begin() const { return std::max(position_.t_start(), rotation_.t_start()); }
double Trajectory::t_end() const { return std::min(position_.t_end(), rotation_.t_end()); }

Eigen::Quaterniond Trajectory::orientation(double t) const {
  return quat(rotation_.value(t).normalized());
}

BodyState Trajectory::state(double t) const {
  BodyState s;
  s.t = t;
  position_.evaluate(t, &s.p_w_b, &s.v_w_b, &s.a_w_b);

  Eigen::Vector4d u, du, ddu;
  rotation_.evaluate(t, &u, &du, &ddu);
  const double n = u.norm();
  if (!(n > 1e-9)) throw std::runtime_error("rotation spline passes through zero");
  // q = u/n;  q' = w - q (q.w) with w = u'/n;  q'' by differentiating that.
  const Eigen::Vector4d q = u / n;
  const Eigen::Vector4d w = du / n;
  const double n_dot = q.dot(du);
  const Eigen::Vector4d w_dot = ddu / n - du * (n_dot / (n * n));
  const Eigen::Vector4d dq = w - q * q.dot(w);
  const Eigen::Vector4d ddq = w_dot - dq * q.dot(w) - q * (dq.dot(w) + q.dot(w_dot));
  const Eigen::Quaterniond qc = quat(q).conjugate();
  // For a unit q: q* (x) q' = (0, omega/2) and Im(q* (x) q'') = alpha/2.
  s.q_w_b = quat(q);
  s.omega_b = 2.0 * (qc * quat(dq)).vec();
  s.alpha_b = 2.0 * (qc * quat(ddq)).vec();
  return s;
}

std::vector<Eigen::Vector4d> continuous_quaternions(const std::vector<Eigen::Quaterniond>& q) {
  std::vector<Eigen::Vector4d> out(q.size());
  for (size_t k = 0; k < q.size(); ++k) {
    const Eigen::Quaterniond n = q[k].normalized();
    Eigen::Vector4d v(n.w(), n.x(), n.y(), n.z());
    if (k > 0 && v.dot(out[k - 1]) < 0) v = -v;
    out[k] = v;
  }
  return out;
}

Trajectory fit_trajectory(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p_w_b,
                          const std::vector<Eigen::Quaterniond>& q_w_b, const FitOptions& options,
                          FitReport* report) {
  if (t.size() != p_w_b.size() || t.size() != q_w_b.size())
    throw std::invalid_argument("fit_trajectory: times, positions and orientations differ in count");
  auto position = UniformBSpline<3>::fit(t, p_w_b, options.position_knot_spacing_s, options.position_smoothing);
  auto rotation = UniformBSpline<4>::fit(t, continuous_quaternions(q_w_b), options.rotation_knot_spacing_s,
                                         options.rotation_smoothing);
  Trajectory trajectory(std::move(position), std::move(rotation));
  if (report) {
    *report = FitReport{};
    report->samples = t.size();
    double sp = 0, sr = 0;
    for (size_t k = 0; k < t.size(); ++k) {
      const double ep = (trajectory.position(t[k]) - p_w_b[k]).norm();
      const double er = trajectory.orientation(t[k]).angularDistance(q_w_b[k].normalized()) * 180.0 / M_PI;
      sp += ep * ep;
      sr += er * er;
      report->position_max_m = std::max(report->position_max_m, ep);
      report->rotation_max_deg = std::max(report->rotation_max_deg, er);
    }
    report->position_rmse_m = std::sqrt(sp / static_cast<double>(t.size()));
    report->rotation_rmse_deg = std::sqrt(sr / static_cast<double>(t.size()));
  }
  return trajectory;
}

}  // namespace crvios::core
