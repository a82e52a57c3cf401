// Online calibration of the msckf: the Jacobians of the new blocks against
// finite differences, and t_d and the extrinsics recovered on image-free
// simulated data from a wrong start.
#include <crvios/core/geometry/so3.hpp>
#include <crvios/msckf/estimator_core.hpp>
#include <crvios/msckf/online_calibration.hpp>

#include <doctest/doctest.h>

#include <cmath>

#include "sim_harness.hpp"

namespace {

using crvios::core::exp_quat;
using crvios::core::log_so3;
using Eigen::Matrix3d;
using Eigen::Vector3d;

Eigen::Matrix<double, 6, 1> pose_difference(const crvios::msckf::ShiftedPose& a, const crvios::msckf::ShiftedPose& b) {
  // The pose error of a relative to b: [dtheta (right), dp].
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = log_so3(b.q_w_i.toRotationMatrix().transpose() * a.q_w_i.toRotationMatrix());
  d.tail<3>() = a.p_w_i - b.p_w_i;
  return d;
}

TEST_CASE("msckf online calibration: the shifted clone's Jacobians match finite differences") {
  crvios::common::NavState x;
  x.q_w_i = exp_quat(Vector3d(0.3, -0.2, 1.1));
  x.p_w_i = Vector3d(1.0, -2.0, 0.5);
  x.v_w_i = Vector3d(0.8, 0.3, -0.4);
  x.b_g = Vector3d(0.01, -0.02, 0.005);
  x.b_a = Vector3d(0.05, 0.02, -0.1);
  const Vector3d gyro_m(0.4, -0.9, 0.6), accel_m(1.5, -0.4, 9.9), g(0.0, 0.0, -9.81);
  for (double dt : {0.025, -0.03}) {
    auto shifted = [&](const crvios::common::NavState& s, double t) {
      return crvios::msckf::shift_pose(s, gyro_m - s.b_g, accel_m - s.b_a, g, t);
    };
    const crvios::msckf::ShiftedPose s0 = shifted(x, dt);
    const double h = 1e-6;
    for (int k = 0; k < 15; ++k) {
      Eigen::Matrix<double, 15, 1> e = Eigen::Matrix<double, 15, 1>::Zero();
      e(k) = h;
      crvios::common::NavState y = x;
      y.q_w_i = (x.q_w_i * exp_quat(e.segment<3>(0))).normalized();
      y.p_w_i += e.segment<3>(3);
      y.v_w_i += e.segment<3>(6);
      y.b_g += e.segment<3>(9);
      y.b_a += e.segment<3>(12);
      const Eigen::Matrix<double, 6, 1> numeric = pose_difference(shifted(y, dt), s0) / h;
      CHECK((numeric - s0.J_imu.col(k)).norm() < 1e-6 * std::max(1.0, numeric.norm()) + 2e-6);
    }
    const Eigen::Matrix<double, 6, 1> numeric_dt = pose_difference(shifted(x, dt + h), s0) / h;
    CHECK((numeric_dt - s0.J_dt).norm() < 1e-5);
  }
}

TEST_CASE("msckf online calibration: the camera point's extrinsic Jacobian matches finite differences") {
  Eigen::Isometry3d T_i_c = Eigen::Isometry3d::Identity();
  T_i_c.linear() = crvios::core::exp_so3(Vector3d(1.2, -0.4, 0.2));
  T_i_c.translation() = Vector3d(-0.02, 0.06, 0.01);
  const Vector3d p_i(0.7, -0.3, 3.2);
  auto point_in_camera = [&](const Eigen::Isometry3d& T) { return T.inverse() * p_i; };
  const Vector3d p_c = point_in_camera(T_i_c);
  const Eigen::Matrix<double, 3, 6> J = crvios::msckf::point_jacobian_extrinsics(p_c, T_i_c.linear().transpose());
  const double h = 1e-7;
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
    d(k) = h;
    const Vector3d numeric = (point_in_camera(crvios::msckf::correct_extrinsics(T_i_c, d)) - p_c) / h;
    CHECK((numeric - J.col(k)).norm() < 1e-5);
  }
}

struct CalibrationRun {
  double true_time_offset_s = 0.0;   ///< images taken at IMU time t_cam + this
  bool estimate_time_offset = false;
  bool estimate_extrinsics = false;
  Eigen::Matrix<double, 6, 1> extrinsic_error[2] = {Eigen::Matrix<double, 6, 1>::Zero(), Eigen::Matrix<double, 6, 1>::Zero()};  ///< written - true, [dphi, dp]
  double duration_s = 20.0;
  double shake = 0.0;  ///< rad, the trajectory's 2-3 Hz attitude oscillation
  uint32_t seed = 1;
};

struct CalibrationResult {
  double rmse = 0.0;  ///< posyaw-aligned position RMSE
  double time_offset_s = 0.0;
  double rotation_error_deg[2] = {0, 0}, translation_error_mm[2] = {0, 0};
  double time_offset_converged_s = -1.0;  ///< first time from which |t_d error| stays < 1 ms
};

CalibrationResult run(const CalibrationRun& o) {
  const msckf_test::Trajectory traj(1.5, 1.0, o.shake);
  const auto imu = msckf_test::make_imu(traj, o.duration_s, 200.0, true, o.seed);
  const crvios::Calibration calib = crvios::Calibration::euroc();
  msckf_test::FeatureSim sim(calib, msckf_test::make_room(2500, o.seed + 7), 150, 1.0, o.seed + 3);
  crvios::msckf::EstimatorOptions opt;
  opt.filter.feature_noise = 1.0 / 458.0;
  opt.filter.focal_px = 458.0;
  opt.filter.calibration.estimate_time_offset = o.estimate_time_offset;
  opt.filter.calibration.estimate_extrinsics = o.estimate_extrinsics;
  const crvios::msckf::StereoRig truth_rig = msckf_test::euroc_rig();
  crvios::msckf::StereoRig written = truth_rig;
  written.T_i_c0 = crvios::msckf::correct_extrinsics(truth_rig.T_i_c0, o.extrinsic_error[0]);
  written.T_i_c1 = crvios::msckf::correct_extrinsics(truth_rig.T_i_c1, o.extrinsic_error[1]);
  crvios::msckf::EstimatorCore core(opt, written);

  CalibrationResult res;
  const int64_t frame_period = 50'000'000, frame_offset = 2'500'000;
  const int64_t offset_ns = std::llround(o.true_time_offset_s * 1e9);
  int64_t next_frame = frame_offset;
  std::vector<Vector3d> est, gt;
  for (const auto& m : imu.samples) {
    // An image stamped t_cam is delivered once the IMU has passed t_cam.
    while (next_frame < m.t_ns) {
      if (core.initialized()) {
        const double t_img = 1e-9 * static_cast<double>(next_frame + offset_ns);
        const msckf_test::TruthSample seen = traj.at(t_img);
        core.process_frame(next_frame, sim.observe(seen.R_w_i, seen.p_w_i));
        const msckf_test::TruthSample now = traj.at(1e-9 * static_cast<double>(core.filter().state().t_ns));
        est.push_back(core.filter().state().p_w_i);
        gt.push_back(now.p_w_i);
        const bool within = std::abs(core.filter().time_offset_s() - o.true_time_offset_s) < 1e-3;
        if (!within) res.time_offset_converged_s = -1.0;
        else if (res.time_offset_converged_s < 0) res.time_offset_converged_s = 1e-9 * static_cast<double>(next_frame);
      }
      next_frame += frame_period;
    }
    if (!core.initialized() && m.t_ns >= 1'000'000'000) {
      msckf_test::initialize_at_truth(core, traj, opt, m);
      continue;
    }
    core.add_imu(m);
  }
  res.rmse = msckf_test::posyaw_rmse(est, gt);
  res.time_offset_s = core.filter().time_offset_s();
  const crvios::msckf::StereoRig& rig_est = core.filter().rig();
  const Eigen::Isometry3d* truth[2] = {&truth_rig.T_i_c0, &truth_rig.T_i_c1};
  const Eigen::Isometry3d* got[2] = {&rig_est.T_i_c0, &rig_est.T_i_c1};
  for (int c = 0; c < 2; ++c) {
    res.rotation_error_deg[c] = log_so3(truth[c]->linear().transpose() * got[c]->linear()).norm() * 180.0 / M_PI;
    res.translation_error_mm[c] = (got[c]->translation() - truth[c]->translation()).norm() * 1e3;
  }
  return res;
}

TEST_CASE("msckf online calibration: t_d is recovered within 1 ms from 0, and the accuracy of a synchronized rig kept") {
  CalibrationRun base;
  const CalibrationResult synced = run(base);
  for (double offset : {0.02, -0.02}) {
    CAPTURE(offset);
    CalibrationRun held = base;
    held.true_time_offset_s = offset;
    CalibrationRun online = held;
    online.estimate_time_offset = true;
    const CalibrationResult h = run(held), e = run(online);
    MESSAGE("t_d true " << offset * 1e3 << " ms: estimated " << e.time_offset_s * 1e3 << " ms, within 1 ms from "
                        << e.time_offset_converged_s << " s; RMSE synced " << synced.rmse << " held " << h.rmse
                        << " online " << e.rmse << " m");
    CHECK(std::abs(e.time_offset_s - offset) < 1e-3);
    CHECK(e.time_offset_converged_s > 0.0);
    CHECK(e.time_offset_converged_s < 10.0);
    CHECK(e.rmse < 1.2 * synced.rmse + 0.005);
    CHECK(e.rmse < h.rmse);
  }
}

TEST_CASE("msckf online calibration: a positive t_d is recovered on a shaking rig fed IMU up to each frame's stamp") {
  // run() delivers a frame before the first sample after its stamp, as the
  // host does, so for t_d > 0 the clone lies ahead of the newest sample.
  // With rates that change within t_d (the shake: 0.5-0.8 rad/s at 2-3 Hz),
  // a clone extrapolated with the past rates pulls t_d toward zero.
  CalibrationRun base;
  base.shake = 0.04;
  base.estimate_time_offset = true;
  const CalibrationResult synced = run(base);
  CalibrationRun shifted = base;
  shifted.true_time_offset_s = 0.02;
  const CalibrationResult e = run(shifted);
  MESSAGE("t_d true 20 ms: estimated " << e.time_offset_s * 1e3 << " ms, within 1 ms from " << e.time_offset_converged_s
                                       << " s; RMSE synced " << synced.rmse << " m, shifted " << e.rmse << " m");
  CHECK(std::abs(synced.time_offset_s) < 1e-3);
  CHECK(std::abs(e.time_offset_s - 0.02) < 1e-3);
  CHECK(e.time_offset_converged_s > 0.0);
  CHECK(e.time_offset_converged_s < 10.0);
  CHECK(e.rmse < 1.2 * synced.rmse + 0.005);
}

TEST_CASE("msckf online calibration: extrinsics are recovered from a perturbed start") {
  CalibrationRun base;
  base.duration_s = 25.0;
  // About 0.5 deg and 1 cm off per camera, the cameras off differently.
  base.extrinsic_error[0] << 0.006, -0.004, 0.005, 0.008, -0.006, 0.005;
  base.extrinsic_error[1] << -0.005, 0.006, 0.004, -0.007, 0.004, 0.008;
  CalibrationRun online = base;
  online.estimate_extrinsics = true;
  const CalibrationResult h = run(base), e = run(online);
  for (int c = 0; c < 2; ++c) {
    CAPTURE(c);
    MESSAGE("cam" << c << ": rotation error " << h.rotation_error_deg[c] << " -> " << e.rotation_error_deg[c]
                  << " deg, translation " << h.translation_error_mm[c] << " -> " << e.translation_error_mm[c] << " mm");
    CHECK(e.rotation_error_deg[c] < 0.1 * h.rotation_error_deg[c]);
    // The lever arm is observable only through rotation and converges far
    // more slowly (5.4 mm after 60 s of this motion).
    CHECK(e.translation_error_mm[c] < 0.75 * h.translation_error_mm[c]);
  }
  MESSAGE("RMSE held " << h.rmse << " m, online " << e.rmse << " m");
  CHECK(e.rmse < h.rmse);
}

}  // namespace
