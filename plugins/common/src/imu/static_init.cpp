#include "crvios/common/imu/static_init.hpp"

#include <crvios/core/geometry/so3.hpp>

#include <cmath>

namespace crvios::common {

void StaticInitializer::add(const ImuMeasurement& m) {
  if (first_ns_ < 0) first_ns_ = m.t_ns;
  samples_.push_back(m);
  const int64_t window_ns = static_cast<int64_t>(options_.window_s * 1e9);
  while (!samples_.empty() && samples_.front().t_ns < m.t_ns - window_ns) samples_.pop_front();
}

std::optional<StaticInitResult> StaticInitializer::try_initialize() const {
  if (samples_.size() < 10) return std::nullopt;
  const double span = 1e-9 * static_cast<double>(samples_.back().t_ns - samples_.front().t_ns);
  if (span < 0.9 * options_.window_s) return std::nullopt;
  Eigen::Vector3d mean_a = Eigen::Vector3d::Zero(), mean_g = Eigen::Vector3d::Zero();
  for (const ImuMeasurement& m : samples_) {
    mean_a += m.accel;
    mean_g += m.gyro;
  }
  const double n = static_cast<double>(samples_.size());
  mean_a /= n;
  mean_g /= n;
  Eigen::Vector3d var_a = Eigen::Vector3d::Zero(), var_g = Eigen::Vector3d::Zero();
  for (const ImuMeasurement& m : samples_) {
    var_a += (m.accel - mean_a).cwiseAbs2();
    var_g += (m.gyro - mean_g).cwiseAbs2();
  }
  const double std_a = std::sqrt(var_a.maxCoeff() / (n - 1.0));
  const double std_g = std::sqrt(var_g.maxCoeff() / (n - 1.0));
  const bool still = std_a <= options_.max_accel_std && std_g <= options_.max_gyro_std &&
                     std::abs(mean_a.norm() - options_.gravity) <= options_.max_gravity_error;
  const double waited = 1e-9 * static_cast<double>(samples_.back().t_ns - first_ns_);
  const bool forced = !still && options_.force_after_s > 0.0 && waited >= options_.force_after_s;
  if (!still && !forced) return std::nullopt;
  StaticInitResult r;
  r.t_ns = samples_.back().t_ns;
  r.q_w_i = core::gravity_aligned_rotation(mean_a);
  // In motion the mean rate is not the bias; zero is the safer guess.
  r.bias_gyro = forced ? Eigen::Vector3d::Zero() : mean_g;
  r.accel_std = std_a;
  r.gyro_std = std_g;
  r.forced = forced;
  r.last = samples_.back();
  return r;
}

}  // namespace crvios::common
