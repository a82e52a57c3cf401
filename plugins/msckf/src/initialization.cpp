// How the msckf filter starts: from the static initializer when the IMU is
// at rest, from the shared dynamic initializer (crvios/optimization/
// dynamic_init.hpp) when it moves.
#include "crvios/msckf/estimator_core.hpp"

namespace crvios::msckf {

optimization::DynamicInitOptions dynamic_options(const EstimatorOptions& options) {
  optimization::DynamicInitOptions d = options.dynamic;
  d.noise.gyro_noise_density = options.filter.gyro_noise_density;
  d.noise.accel_noise_density = options.filter.accel_noise_density;
  d.noise.gyro_random_walk = options.filter.gyro_random_walk;
  d.noise.accel_random_walk = options.filter.accel_random_walk;
  d.gravity = options.filter.gravity;
  d.focal_px = options.filter.focal_px;
  return d;
}

void EstimatorCore::add_imu_before_start(const common::ImuMeasurement& m) {
  initializer_.add(m);
  if (dynamic_) dynamic_->add_imu(m);
}

bool EstimatorCore::try_initialize(int64_t t_ns, const std::vector<FeatureMeasurement>& features) {
  const std::optional<common::StaticInitResult> still = initializer_.try_initialize();
  if (still && still->t_ns <= t_ns) {
    ImuState s;
    s.t_ns = still->t_ns;
    s.q_w_i = still->q_w_i;
    s.b_g = still->bias_gyro;
    filter_.initialize(s, options_.initial.covariance(s.q_w_i.toRotationMatrix()), still->last);
    init_kind_ = "static";
  } else {
    if (!dynamic_) return false;
    std::vector<optimization::StereoFeature> stereo;
    stereo.reserve(features.size());
    for (const FeatureMeasurement& f : features) stereo.push_back({f.id, f.n0, f.n1, f.stereo});
    const std::optional<optimization::DynamicInitResult> moving = dynamic_->add_frame(t_ns, stereo);
    if (!moving) return false;
    filter_.initialize(moving->state, moving->covariance, moving->imu_at_state);
    init_kind_ = "dynamic";
  }
  initializer_.clear();
  if (dynamic_) dynamic_->clear();
  last_update_ns_ = t_ns;
  return true;
}

}  // namespace crvios::msckf
