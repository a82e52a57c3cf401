#include "init/in_motion_start.hpp"

#include <algorithm>
#include <cmath>

namespace crvios::okvis::init {

InMotionStart::InMotionStart(const optimization::DynamicInitOptions& options, const common::TrackerParams& tracker,
                             const core::CameraModel& cam0, const core::CameraModel& cam1,
                             const Eigen::Isometry3d& T_i_c0, const Eigen::Isometry3d& T_i_c1)
    : R_c0_i_(T_i_c0.linear().transpose()),
      tracker_(cam0, cam1, T_i_c1.inverse() * T_i_c0, tracker),
      initializer_(options, T_i_c0, T_i_c1) {}

void InMotionStart::add_imu(const common::ImuMeasurement& m) {
  if (!imu_.empty() && m.t_ns <= imu_.back().t_ns) return;
  imu_.push_back(m);
  if (imu_.size() > 16 && imu_.front().t_ns < m.t_ns - 2'000'000'000LL) {
    const auto cut = std::lower_bound(imu_.begin(), imu_.end(), m.t_ns - 1'000'000'000LL,
                                      [](const common::ImuMeasurement& a, int64_t t) { return a.t_ns < t; });
    imu_.erase(imu_.begin(), cut);
  }
  initializer_.add_imu(m);
}

std::optional<optimization::DynamicInitResult> InMotionStart::add_frame(int64_t t_ns, const cv::Mat& cam0,
                                                                        const cv::Mat& cam1) {
  Eigen::Matrix3d R_pred = Eigen::Matrix3d::Identity();
  if (prev_frame_ns_ >= 0)
    R_pred = R_c0_i_ * common::integrate_gyro(imu_, prev_frame_ns_, t_ns).toRotationMatrix() * R_c0_i_.transpose();
  prev_frame_ns_ = t_ns;
  const std::vector<common::FeatureObservation>& obs = tracker_.process(t_ns, cam0, cam1, R_pred);
  std::vector<optimization::StereoFeature> features;
  features.reserve(obs.size());
  for (const common::FeatureObservation& o : obs) features.push_back({o.id, o.n0, o.n1, o.stereo});
  return initializer_.add_frame(t_ns, features);
}

}  // namespace crvios::okvis::init
