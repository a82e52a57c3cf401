// The motion-only pose of crvios.pose_first/1: from a perturbed start it
// finds the true pose from clean matches, the prior holds it without any,
// and with few noisy matches the prior keeps it near the prediction.
#include <crvios/optimization/motion_only.hpp>

#include <doctest/doctest.h>

#include <random>

#include "test_support.hpp"

using crvios::optimization::MotionOnlyMatches;
using crvios::optimization::MotionOnlyOptions;

namespace {

/// 0.25 s of IMU at rest (gravity up), 200 Hz: the prior's covariance.
crvios::optimization::ImuPreintegration motion_rest_preintegration() {
  crvios::optimization::ImuNoise noise;
  noise.gyro_noise_density = 1.7e-4;
  noise.accel_noise_density = 2e-3;
  noise.gyro_random_walk = 2e-5;
  noise.accel_random_walk = 3e-3;
  std::vector<crvios::common::ImuMeasurement> samples;
  for (int k = 0; k <= 50; ++k) {
    crvios::common::ImuMeasurement m;
    m.t_ns = k * 5000000LL;
    m.accel = Eigen::Vector3d(0, 0, 9.81);
    samples.push_back(m);
  }
  return crvios::optimization::preintegrate(samples, 0, 250000000LL, noise, {});
}

struct MotionScene {
  crvios::common::NavState truth;
  MotionOnlyMatches matches;
};

/// `n` points 2-6 m in front of a camera looking along the IMU's x axis,
/// seen from the true pose with `noise` (normalized plane) on the observations.
MotionScene motion_scene(int n, double noise, std::mt19937& rng) {
  MotionScene s;
  s.truth.q_w_i = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  s.truth.p_w_i = Eigen::Vector3d(1.0, -2.0, 1.5);
  Eigen::Matrix3d R_i_c;
  R_i_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // camera z along the IMU's x
  s.matches.T_i_c.linear() = R_i_c;
  s.matches.T_i_c.translation() = Eigen::Vector3d(0.05, 0.0, 0.0);
  std::uniform_real_distribution<double> lateral(-1.5, 1.5), depth(2.0, 6.0);
  std::normal_distribution<double> gauss(0.0, noise);
  const Eigen::Isometry3d T_w_i = Eigen::Translation3d(s.truth.p_w_i) * s.truth.q_w_i;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d p_c(lateral(rng), lateral(rng), depth(rng));
    s.matches.p_w.push_back(T_w_i * s.matches.T_i_c * p_c);
    s.matches.xy.push_back(p_c.head<2>() / p_c.z() + Eigen::Vector2d(gauss(rng), gauss(rng)));
  }
  return s;
}

double motion_rotation_error(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) { return a.angularDistance(b); }

}  // namespace

TEST_CASE("motion-only pose: clean matches bring a perturbed start to the truth; under the prior they correct the prediction") {
  std::mt19937 rng(3);
  const MotionScene s = motion_scene(60, 0.0, rng);
  crvios::common::NavState predicted = s.truth;
  predicted.p_w_i += Eigen::Vector3d(0.03, -0.02, 0.01);  // the IMU's prediction is 4 cm off
  predicted.q_w_i = predicted.q_w_i * Eigen::Quaterniond(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY()));
  const auto imu = motion_rest_preintegration();
  const Eigen::Isometry3d start = Eigen::Translation3d(predicted.p_w_i) * predicted.q_w_i;
  // A prior of metres and radians: the matches alone decide, to the truth.
  MotionOnlyOptions loose;
  loose.sigma = 1.0 / 460;
  loose.prior_floor_m = 10.0;
  loose.prior_floor_rad = 1.0;
  loose.max_iterations = 20;
  const auto free = crvios::optimization::motion_only_pose(
      predicted, crvios::optimization::motion_only_prior(imu, Eigen::Matrix3d::Identity(), loose), start, s.matches, loose);
  REQUIRE(free);
  CHECK((free->p_w_i - s.truth.p_w_i).norm() < 1e-6);
  CHECK(motion_rotation_error(free->q_w_i, s.truth.q_w_i) < 1e-6);
  CHECK(free->t_ns == predicted.t_ns);
  // Under the default prior (about 2 cm, 0.1 deg) the pose lies between
  // the prediction and the truth, much nearer the truth.
  MotionOnlyOptions o;
  o.sigma = 1.0 / 460;
  const auto pose = crvios::optimization::motion_only_pose(
      predicted, crvios::optimization::motion_only_prior(imu, Eigen::Matrix3d::Identity(), o), start, s.matches, o);
  REQUIRE(pose);
  const double before = (predicted.p_w_i - s.truth.p_w_i).norm(), after = (pose->p_w_i - s.truth.p_w_i).norm();
  MESSAGE("prediction " << before << " m off, the step " << after << " m");
  CHECK(after < 0.3 * before);
  CHECK(motion_rotation_error(pose->q_w_i, s.truth.q_w_i) < motion_rotation_error(predicted.q_w_i, s.truth.q_w_i));
}

TEST_CASE("motion-only pose: without matches it is the prediction; with three noisy ones it stays near it") {
  std::mt19937 rng(5);
  const MotionScene clean = motion_scene(0, 0.0, rng);
  crvios::common::NavState predicted = clean.truth;
  MotionOnlyOptions o;
  o.sigma = 1.0 / 460;
  const auto imu = motion_rest_preintegration();
  const auto prior = crvios::optimization::motion_only_prior(imu, Eigen::Matrix3d::Identity(), o);
  const Eigen::Isometry3d at_prediction = Eigen::Translation3d(predicted.p_w_i) * predicted.q_w_i;
  const auto none = crvios::optimization::motion_only_pose(predicted, prior, at_prediction, clean.matches, o);
  REQUIRE(none);
  CHECK((none->p_w_i - predicted.p_w_i).norm() < 1e-12);
  // Three matches with 5 px of noise: a PnP pose on them would be off by
  // decimetres; under the prior the pose moves by centimetres at most.
  const MotionScene noisy = motion_scene(3, 5.0 / 460, rng);
  const auto few = crvios::optimization::motion_only_pose(predicted, prior, at_prediction, noisy.matches, o);
  REQUIRE(few);
  CHECK((few->p_w_i - predicted.p_w_i).norm() < 0.03);
}
