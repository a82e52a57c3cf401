#include "crvios/msckf/estimator_core.hpp"

#include <crvios/types.h>

#include <algorithm>

namespace crvios::msckf {

Eigen::Matrix<double, 15, 15> InitialUncertainty::covariance(const Eigen::Matrix3d& R_w_i) const {
  Eigen::Matrix<double, 15, 15> P = Eigen::Matrix<double, 15, 15>::Zero();
  // World-frame error e_w = R dtheta, so dtheta's covariance is R^T C_w R.
  const Eigen::Vector3d c_w(tilt_std * tilt_std, tilt_std * tilt_std, yaw_std * yaw_std);
  P.block<3, 3>(0, 0) = R_w_i.transpose() * c_w.asDiagonal() * R_w_i;
  P.block<3, 3>(3, 3) = position_std * position_std * Eigen::Matrix3d::Identity();
  P.block<3, 3>(6, 6) = velocity_std * velocity_std * Eigen::Matrix3d::Identity();
  P.block<3, 3>(9, 9) = gyro_bias_std * gyro_bias_std * Eigen::Matrix3d::Identity();
  P.block<3, 3>(12, 12) = accel_bias_std * accel_bias_std * Eigen::Matrix3d::Identity();
  return P;
}

EstimatorCore::EstimatorCore(EstimatorOptions options, StereoRig rig)
    : options_(options), rig_(rig), filter_(options.filter, rig), initializer_(options.init),
      status_(CRVIOS_TRACKING_INITIALIZING) {
  if (options_.dynamic_init) dynamic_.emplace(dynamic_options(options_), rig_.T_i_c0, rig_.T_i_c1);
}

void EstimatorCore::add_imu(const common::ImuMeasurement& m) {
  recent_.push_back(m);
  // Keep about three seconds: more than any frame gap the front-end predicts over.
  if (recent_.size() > 2000 || (recent_.size() > 16 && recent_.front().t_ns < m.t_ns - 3'000'000'000LL)) {
    const auto cut = std::lower_bound(recent_.begin(), recent_.end(), m.t_ns - 2'000'000'000LL,
                                      [](const common::ImuMeasurement& a, int64_t t) { return a.t_ns < t; });
    recent_.erase(recent_.begin(), cut);
  }
  have_imu_ = true;
  last_imu_ = m;
  if (warm_ && !filter_.initialized()) {
    if (m.t_ns <= warm_->state.t_ns) {
      warm_->held = m;
      return;
    }
    // No sample at or before the state time: this one's rates hold back to it.
    filter_.initialize(warm_->state, warm_->P, warm_->held ? *warm_->held : m);
    status_ = CRVIOS_TRACKING_OK;
    last_update_ns_ = warm_->state.t_ns;
    warm_.reset();
  }
  if (filter_.initialized())
    filter_.add_imu(m);
  else
    add_imu_before_start(m);
}

void EstimatorCore::initialize_from(const ImuState& state, const Eigen::Matrix<double, 15, 15>& P) {
  warm_ = WarmStart{state, P, std::nullopt};
}

Eigen::Matrix3d EstimatorCore::predict_camera_rotation(int64_t t_prev_ns, int64_t t_cur_ns) const {
  const Eigen::Vector3d bias = filter_.initialized() ? filter_.state().b_g : Eigen::Vector3d::Zero();
  const Eigen::Matrix3d R_i0_i1 = common::integrate_gyro(recent_, t_prev_ns, t_cur_ns, bias).toRotationMatrix();
  const Eigen::Matrix3d R_i_c = rig_.T_i_c0.linear();
  return R_i_c.transpose() * R_i0_i1 * R_i_c;
}

void EstimatorCore::initialize(const ImuState& state, const Eigen::Matrix<double, 15, 15>& P,
                               const common::ImuMeasurement& last) {
  filter_.initialize(state, P, last);
  status_ = CRVIOS_TRACKING_OK;
}

UpdateReport EstimatorCore::process_frame(int64_t t_ns, const std::vector<FeatureMeasurement>& features) {
  if (warm_ && !filter_.initialized() && warm_->held && t_ns >= warm_->state.t_ns) {
    // The frame is at the state time, or no sample after it came yet: the
    // held sample's rates carry the state to the frame.
    filter_.initialize(warm_->state, warm_->P, *warm_->held);
    status_ = CRVIOS_TRACKING_OK;
    warm_.reset();
    last_update_ns_ = t_ns;
  }
  // A pending warm start waits for its time; otherwise the initializers run.
  if (warm_ || (!filter_.initialized() && !try_initialize(t_ns, features))) {
    UpdateReport r;
    r.features_in_frame = static_cast<int>(features.size());
    last_frame_ns_ = t_ns;
    return r;
  }
  const UpdateReport report = filter_.process_frame(t_ns, features);
  last_frame_ns_ = t_ns;
  if (report.update_applied) last_update_ns_ = t_ns;
  const double since_update = 1e-9 * static_cast<double>(t_ns - last_update_ns_);
  status_ = (report.features_in_frame < options_.min_features_ok || since_update > options_.max_seconds_without_update)
                ? CRVIOS_TRACKING_DEGRADED
                : CRVIOS_TRACKING_OK;
  return report;
}

}  // namespace crvios::msckf
