// Noise-free IMU measurements integrated from the true initial state must
// reproduce the trajectory they came from.
#include <doctest/doctest.h>

#include "crvios/host/calibration.hpp"
#include "crvios/host/sim/imu_simulator.hpp"
#include "crvios/host/sim/presets.hpp"
#include "sim_test_util.hpp"

using namespace crvios::sim;

namespace {

std::vector<int64_t> times(double seconds, double rate) {
  std::vector<int64_t> t;
  const auto period = static_cast<int64_t>(1e9 / rate);
  for (int64_t k = 0; k * period <= static_cast<int64_t>(seconds * 1e9); ++k) t.push_back(k * period);
  return t;
}

}  // namespace

TEST_CASE("noise-free IMU of a medium preset integrates back to the trajectory within mm after 10 s") {
  const crvios::Calibration calib = crvios::Calibration::euroc();
  const Eigen::AlignedBox3d volume(Eigen::Vector3d(-2.5, -2.5, 0.8), Eigen::Vector3d(2.5, 2.5, 2.4));
  MotionStats stats;
  const crvios::core::Trajectory traj = make_preset_trajectory(Preset::Medium, 10.5, 2.0, volume, calib.cameras[0].T_b_c, 3, &stats);
  CHECK(stats.speed.mean > 0.5);  // the motion is not trivial

  ImuNoiseOptions off;
  off.white_noise = off.bias_random_walk = false;
  const double start = 2.0;  // integrate the moving part only
  std::vector<int64_t> t_ns;
  for (int64_t t : times(10.0, 200.0)) t_ns.push_back(t + static_cast<int64_t>(start * 1e9));
  const auto imu = simulate_imu(traj, calib.imu, t_ns, 0, off);
  REQUIRE(imu.size() == 2001);

  const crvios::core::BodyState s0 = traj.state(start);
  test::NavState x;
  x.q = s0.q_w_b;
  x.v = s0.v_w_b;
  x.p = s0.p_w_b;
  const test::NavState end = test::integrate_rk4(x, imu, 0, imu.size(), calib.imu.gravity_magnitude);
  const crvios::core::BodyState s1 = traj.state(start + 10.0);
  const double pos_err = (end.p - s1.p_w_b).norm();
  const double rot_err_deg = end.q.angularDistance(s1.q_w_b) * 180 / M_PI;
  const double travelled = (s1.p_w_b - s0.p_w_b).norm();
  MESSAGE("RK4 over 10 s of medium preset: position error " << pos_err * 1e3 << " mm, rotation error "
                                                             << rot_err_deg << " deg, displacement " << travelled << " m");
  CHECK(pos_err < 3e-3);
  CHECK(rot_err_deg < 0.01);
  CHECK((end.v - s1.v_w_b).norm() < 1e-3);
}

TEST_CASE("IMU at rest reads gravity as upward specific force and zero rate") {
  crvios::ImuCalibration imu = crvios::Calibration::euroc().imu;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  const crvios::core::Trajectory traj = test::stationary(Eigen::Vector3d(1, 2, 1), q, 3);
  Eigen::Vector3d w, f;
  ideal_imu(traj.state(1.3), imu, w, f);
  CHECK(w.norm() < 1e-12);
  const Eigen::Vector3d expected = q.conjugate() * Eigen::Vector3d(0, 0, imu.gravity_magnitude);
  CHECK((f - expected).norm() < 1e-9);
}

TEST_CASE("a lever arm between body and IMU adds centripetal acceleration") {
  // Body spinning about z at 2 rad/s; IMU 0.5 m out along body x: the IMU
  // sees omega^2 r = 2 m/s^2 towards the axis, plus gravity.
  std::vector<Eigen::Vector3d> cp(40, Eigen::Vector3d::Zero());
  std::vector<Eigen::Quaterniond> q;
  const double h = 0.05;
  for (int k = 0; k < 40; ++k) q.emplace_back(Eigen::AngleAxisd(2.0 * h * (k - 1), Eigen::Vector3d::UnitZ()));
  const crvios::core::Trajectory traj(crvios::core::UniformBSpline<3>(0, h, cp), crvios::core::UniformBSpline<4>(0, h, crvios::core::continuous_quaternions(q)));
  crvios::ImuCalibration imu;
  imu.T_b_i.translation() = Eigen::Vector3d(0.5, 0, 0);
  Eigen::Vector3d w, f;
  const crvios::core::BodyState s = traj.state(1.0);
  CHECK(s.omega_b.z() == doctest::Approx(2.0).epsilon(1e-3));
  ideal_imu(s, imu, w, f);
  CHECK(f.x() == doctest::Approx(-2.0).epsilon(2e-3));
  CHECK(f.z() == doctest::Approx(imu.gravity_magnitude).epsilon(1e-6));
}
