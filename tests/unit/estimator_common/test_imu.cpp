// IMU integration, gyro prediction and the static initializer of the shared
// estimator code, against exact IMU of a known trajectory.
#include <crvios/common/imu/propagation.hpp>
#include <crvios/common/imu/static_init.hpp>
#include <crvios/core/geometry/so3.hpp>
#include <crvios/test_support/motion.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>
#include <crvios/test_support/draws.hpp>

using namespace crvios::common;
using namespace crvios::core;
namespace test_support = crvios::test_support;

TEST_CASE("imu: integrating exact IMU reproduces the trajectory") {
  const test_support::Trajectory traj(0.5);
  const auto imu = test_support::make_imu(traj, 10.5, 200.0, false, 1);
  const test_support::TruthSample s0 = traj.at(0.0);
  ImuKinematics k{Eigen::Quaterniond(s0.R_w_i), s0.p_w_i, s0.v_w_i};
  const Eigen::Vector3d g(0, 0, -9.81);
  for (size_t i = 1; i < imu.samples.size(); ++i) {
    const auto& a = imu.samples[i - 1];
    const auto& b = imu.samples[i];
    k = integrate_imu(k, a.gyro, a.accel, b.gyro, b.accel, 1e-9 * static_cast<double>(b.t_ns - a.t_ns), g);
  }
  const test_support::TruthSample s1 = traj.at(1e-9 * static_cast<double>(imu.samples.back().t_ns));
  MESSAGE("position error after 10.5 s: " << (k.p_w_i - s1.p_w_i).norm() << " m");
  CHECK((k.p_w_i - s1.p_w_i).norm() < 2e-3);
  CHECK((k.v_w_i - s1.v_w_i).norm() < 1e-3);
  CHECK(log_so3(k.q_w_i.toRotationMatrix().transpose() * s1.R_w_i).norm() < 1e-5);
}

TEST_CASE("imu: gyro integration gives the rotation between two frame times") {
  const test_support::Trajectory traj(0.0);
  const auto imu = test_support::make_imu(traj, 6.0, 200.0, false, 1);
  // Frame times that fall between samples.
  const int64_t t0 = 2'012'345'678, t1 = 2'062'345'678;
  const Eigen::Quaterniond q = integrate_gyro(imu.samples, t0, t1);
  const Eigen::Matrix3d truth = traj.rotation(1e-9 * t0).transpose() * traj.rotation(1e-9 * t1);
  CHECK(log_so3(q.toRotationMatrix().transpose() * truth).norm() < 1e-6);
  CHECK(log_so3(truth).norm() > 1e-3);  // the test actually rotates
  // A constant bias is removed.
  auto biased = imu.samples;
  for (auto& m : biased) m.gyro += Eigen::Vector3d(0.01, -0.02, 0.03);
  const Eigen::Quaterniond qb = integrate_gyro(biased, t0, t1, Eigen::Vector3d(0.01, -0.02, 0.03));
  CHECK(log_so3(qb.toRotationMatrix().transpose() * truth).norm() < 1e-6);
  CHECK(integrate_gyro(imu.samples, t1, t0).angularDistance(Eigen::Quaterniond::Identity()) == 0.0);
}

TEST_CASE("imu: static initializer finds gravity and gyro bias, refuses motion") {
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 1.0);
  const Eigen::Matrix3d R_w_i = Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d bg(0.003, -0.002, 0.001);
  StaticInitializer init;
  for (int k = 0; k < 300; ++k) {
    ImuMeasurement m;
    m.t_ns = k * 5'000'000LL;
    m.gyro = bg + 2.4e-3 * crvios::test_support::draw3(N, rng);
    m.accel = R_w_i.transpose() * Eigen::Vector3d(0, 0, 9.81) + 2.8e-2 * crvios::test_support::draw3(N, rng);
    init.add(m);
  }
  const auto r = init.try_initialize();
  REQUIRE(r.has_value());
  CHECK_FALSE(r->forced);
  // Gravity direction (tilt) recovered; yaw is free.
  const Eigen::Vector3d up_est = r->q_w_i.toRotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_true = R_w_i.transpose() * Eigen::Vector3d::UnitZ();
  CHECK(std::acos(std::min(1.0, up_est.dot(up_true))) < 2e-3);
  CHECK((r->bias_gyro - bg).norm() < 1e-3);

  StaticInitializer moving;
  for (int k = 0; k < 300; ++k) {
    ImuMeasurement m;
    m.t_ns = k * 5'000'000LL;
    m.gyro = Eigen::Vector3d(0.5 * std::sin(0.05 * k), 0, 0);
    m.accel = Eigen::Vector3d(0, 0, 9.81) + Eigen::Vector3d(2.0 * std::sin(0.1 * k), 0, 0);
    moving.add(m);
  }
  CHECK_FALSE(moving.try_initialize().has_value());
}
