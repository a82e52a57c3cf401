#include "test_support.hpp"

#include <crvios/optimization/imu_factor.hpp>

#include <doctest/doctest.h>

#include <cstdio>

using namespace crvios;
using namespace crvios::optimization;
using namespace crvios::optimization::test;

namespace {

ImuNoise factor_noise() {
  ImuNoise n;
  n.gyro_noise_density = 0.01;
  n.accel_noise_density = 0.1;
  n.gyro_random_walk = 0.002;
  n.accel_random_walk = 0.02;
  return n;
}

std::vector<double> speed_bias(const Eigen::Vector3d& v, const ImuBias& b) {
  return {v.x(), v.y(), v.z(), b.gyro.x(), b.gyro.y(), b.gyro.z(), b.accel.x(), b.accel.y(), b.accel.z()};
}

}  // namespace

TEST_CASE("IMU factor: zero residual at the states of the trajectory that produced the measurements") {
  const SinusoidTrajectory traj;
  const double t0 = 0.2, t1 = 0.45;
  auto pre = std::make_shared<ImuPreintegration>(factor_noise(), ImuBias{});
  for (const auto& s : traj.samples(t0, t1, 2000.0)) pre->add(s);
  const ImuFactor factor(pre, traj.g_w);

  std::vector<double> pose_i(7), pose_j(7);
  set_pose(pose_i.data(), traj.p_w_b(t0), traj.q_w_b(t0));
  set_pose(pose_j.data(), traj.p_w_b(t1), traj.q_w_b(t1));
  const auto sb_i = speed_bias(traj.v_w_b(t0), ImuBias{});
  const auto sb_j = speed_bias(traj.v_w_b(t1), ImuBias{});
  const double* params[] = {pose_i.data(), sb_i.data(), pose_j.data(), sb_j.data()};
  Eigen::Matrix<double, 15, 1> whitened;
  REQUIRE(factor.Evaluate(params, whitened.data(), nullptr));
  const Eigen::Matrix<double, 15, 1> raw = pre->sqrt_information().triangularView<Eigen::Lower>().solve(whitened);
  std::printf("IMU factor residual at the true states (unwhitened): %.2e\n", raw.cwiseAbs().maxCoeff());
  CHECK(raw.cwiseAbs().maxCoeff() < 1e-6);

  // Moving state j by 1 cm makes r_p 1 cm.
  pose_j[0] += 0.01;
  REQUIRE(factor.Evaluate(params, whitened.data(), nullptr));
  const Eigen::Matrix<double, 15, 1> moved = pre->sqrt_information().triangularView<Eigen::Lower>().solve(whitened);
  CHECK(moved.head<3>().norm() == doctest::Approx(0.01).epsilon(1e-6));
}

TEST_CASE("IMU factor: analytic Jacobians match central differences on the manifold") {
  std::mt19937 rng(11);
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    ImuBias linearization;
    linearization.gyro = random_vector(rng, 0.01);
    linearization.accel = random_vector(rng, 0.1);
    auto pre = std::make_shared<ImuPreintegration>(factor_noise(), linearization);
    common::ImuMeasurement m;
    const Eigen::Vector3d w0 = random_vector(rng, 1.0), a0 = random_vector(rng, 3.0) + Eigen::Vector3d(0, 0, 9.81);
    for (int k = 0; k <= 40; ++k) {
      m.t_ns = k * 5'000'000;
      m.gyro = w0 + random_vector(rng, 0.2);
      m.accel = a0 + random_vector(rng, 0.5);
      pre->add(m);
    }
    const ImuFactor factor(pre, Eigen::Vector3d(0, 0, -9.81));
    // State i's bias away from the linearization bias, so the correction
    // (and Jr of it) is exercised.
    ImuBias b_i, b_j;
    b_i.gyro = linearization.gyro + random_vector(rng, 0.02);
    b_i.accel = linearization.accel + random_vector(rng, 0.2);
    b_j.gyro = b_i.gyro + random_vector(rng, 0.01);
    b_j.accel = b_i.accel + random_vector(rng, 0.1);
    // State j within a moderate rotation of state i (r_theta away from pi,
    // where Log is not differentiable).
    const std::vector<double> pose_i = random_pose(rng, 2.0);
    std::vector<double> pose_j(kPoseSize);
    Eigen::Matrix<double, 6, 1> delta;
    delta << random_vector(rng, 1.0), random_vector(rng, 0.3);
    PoseManifold().Plus(pose_i.data(), delta.data(), pose_j.data());
    const double error = jacobian_error(factor,
                                        {pose_i, speed_bias(random_vector(rng, 1.0), b_i), pose_j,
                                         speed_bias(random_vector(rng, 1.0), b_j)},
                                        {true, false, true, false});
    worst = std::max(worst, error);
  }
  std::printf("IMU factor Jacobians: worst relative error %.2e over 20 random states\n", worst);
  CHECK(worst < 1e-6);
}

TEST_CASE("IMU factor rejects an unusable preintegration") {
  CHECK_THROWS_AS(ImuFactor(nullptr, Eigen::Vector3d(0, 0, -9.81)), std::invalid_argument);
  auto pre = std::make_shared<ImuPreintegration>(factor_noise(), ImuBias{});
  CHECK_THROWS_AS(ImuFactor(pre, Eigen::Vector3d(0, 0, -9.81)), std::invalid_argument);
}
