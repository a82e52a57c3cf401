// The MSCKF core on image-free simulated data: accuracy, consistency (NEES),
// observability (yaw and position variance keep their floor), robustness.
#include <crvios/core/geometry/so3.hpp>
#include <crvios/core/stats/percentile.hpp>
#include <crvios/core/time/cpu_clock.hpp>
#include <crvios/msckf/estimator_core.hpp>
#include <crvios/types.h>

#include <Eigen/Eigenvalues>
#include <doctest/doctest.h>

#include <algorithm>
#include <numeric>

#include "sim_harness.hpp"
#include <crvios/test_support/draws.hpp>

namespace {

using crvios::core::percentile;
using crvios::msckf::EstimatorCore;
using crvios::msckf::EstimatorOptions;

struct RunOptions {
  double duration = 25.0;
  bool noisy_imu = true;
  double pixel_noise = 1.0;
  int max_features = 150;
  bool true_init = true;
  double yaw_std = 0.0, position_std = 0.0;
  double blackout_start = -1.0, blackout_end = -1.0;
  double outlier_fraction = 0.0;
  double change_iterations_at = -1.0;  ///< sets backend max_iterations to 2 from this time
  bool online_calibration = false;  ///< extrinsics and t_d in the state
  uint32_t seed = 1;
};

struct RunResult {
  std::vector<Eigen::Vector3d> est, gt;
  std::vector<double> t;
  std::vector<uint32_t> status;
  std::vector<int> iterations;
  double nees_pos = 0, nees_rot = 0;
  double min_yaw_std = 1e9, min_pos_std = 1e9;
  double final_error = 0;
  bool finite = true;
  int used = 0, rejected_chi2 = 0, frames = 0;
  double init_time = -1;
  std::vector<double> backend_ms;
};

RunResult run(const RunOptions& o) {
  const msckf_test::Trajectory traj(1.5);
  const auto imu = msckf_test::make_imu(traj, o.duration, 200.0, o.noisy_imu, o.seed);
  const crvios::Calibration calib = crvios::Calibration::euroc();
  msckf_test::FeatureSim sim(calib, msckf_test::make_room(2500, o.seed + 7), o.max_features, o.pixel_noise, o.seed + 3);
  EstimatorOptions opt;
  opt.filter.feature_noise = std::max(o.pixel_noise, 0.3) / 458.0;
  opt.filter.focal_px = 458.0;
  opt.initial.yaw_std = o.yaw_std;
  opt.initial.position_std = o.position_std;
  opt.filter.calibration.estimate_extrinsics = o.online_calibration;
  opt.filter.calibration.estimate_time_offset = o.online_calibration;
  EstimatorCore core(opt, msckf_test::euroc_rig());
  std::mt19937 rng(o.seed + 11);
  std::uniform_real_distribution<double> U(0.0, 1.0);

  RunResult res;
  const int64_t init_ns = 1'000'000'000;
  const int64_t frame_period = 50'000'000, frame_offset = 2'500'000;  // frames fall between IMU samples
  int64_t next_frame = frame_offset;
  int nees_count = 0;
  for (size_t i = 0; i < imu.samples.size(); ++i) {
    const auto& m = imu.samples[i];
    while (next_frame < m.t_ns) {
      if (o.true_init && !core.initialized()) {
        next_frame += frame_period;
        continue;
      }
      const double tf = 1e-9 * static_cast<double>(next_frame);
      const msckf_test::TruthSample truth = traj.at(tf);
      std::vector<crvios::msckf::FeatureMeasurement> feats;
      const bool blackout = tf >= o.blackout_start && tf < o.blackout_end;
      if (!blackout) feats = sim.observe(truth.R_w_i, truth.p_w_i);
      for (auto& f : feats)
        if (U(rng) < o.outlier_fraction) f.n0 += (crvios::test_support::draw2(U, rng) - Eigen::Vector2d(0.5, 0.5)) * 0.2;
      if (o.change_iterations_at > 0 && tf >= o.change_iterations_at) core.filter().set_max_iterations(2);
      const int64_t t0 = crvios::core::thread_cpu_ns();
      const auto rep = core.process_frame(next_frame, feats);
      const int64_t t1 = crvios::core::thread_cpu_ns();
      if (core.initialized()) {
        if (res.init_time < 0) res.init_time = tf;
        res.backend_ms.push_back(static_cast<double>(t1 - t0) * 1e-6);
        const auto& s = core.filter().state();
        const auto& P = core.filter().covariance();
        res.finite = res.finite && s.p_w_i.allFinite() && s.q_w_i.coeffs().allFinite() && P.allFinite();
        res.est.push_back(s.p_w_i);
        res.gt.push_back(truth.p_w_i);
        res.t.push_back(tf);
        res.status.push_back(core.status());
        res.iterations.push_back(rep.max_iterations_used);
        res.used += rep.features_used;
        res.rejected_chi2 += rep.rejected_chi2;
        res.min_yaw_std = std::min(res.min_yaw_std, std::sqrt(core.filter().yaw_variance()));
        res.min_pos_std = std::min(res.min_pos_std, std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(P.block<3, 3>(3, 3)).eigenvalues().minCoeff()));
        ++res.frames;
        if (o.true_init && res.frames > 20) {
          const Eigen::Vector3d ep = truth.p_w_i - s.p_w_i;
          const Eigen::Vector3d er = crvios::core::log_so3(s.q_w_i.toRotationMatrix().transpose() * truth.R_w_i);
          res.nees_pos += ep.dot(P.block<3, 3>(3, 3).ldlt().solve(ep));
          res.nees_rot += er.dot(P.block<3, 3>(0, 0).ldlt().solve(er));
          ++nees_count;
        }
      }
      next_frame += frame_period;
    }
    if (o.true_init && !core.initialized() && m.t_ns >= init_ns) {
      msckf_test::initialize_at_truth(core, traj, opt, m);
      continue;
    }
    core.add_imu(m);
  }
  if (nees_count > 0) {
    res.nees_pos /= nees_count;
    res.nees_rot /= nees_count;
  }
  if (!res.est.empty()) res.final_error = (res.est.back() - res.gt.back()).norm();
  return res;
}

double rmse(const RunResult& r) {
  double s = 0;
  for (size_t k = 0; k < r.est.size(); ++k) s += (r.est[k] - r.gt[k]).squaredNorm();
  return std::sqrt(s / static_cast<double>(r.est.size()));
}

}  // namespace

TEST_CASE("msckf: exact IMU and noise-free features track the trajectory closely") {
  RunOptions o;
  o.duration = 15.0;
  o.noisy_imu = false;
  o.pixel_noise = 0.0;
  const RunResult r = run(o);
  REQUIRE(r.frames > 250);
  CHECK(r.finite);
  MESSAGE("noise-free: RMSE " << rmse(r) << " m, final error " << r.final_error << " m");
  CHECK(rmse(r) < 0.02);
  CHECK(r.final_error < 0.04);
}

TEST_CASE("msckf: noisy IMU and 1 px features: accuracy and NEES") {
  RunOptions o;
  o.duration = 30.0;
  const RunResult r = run(o);
  REQUIRE(r.frames > 500);
  CHECK(r.finite);
  const double ate = msckf_test::posyaw_rmse(r.est, r.gt);
  MESSAGE("noisy: RMSE " << rmse(r) << " m, posyaw RMSE " << ate << " m, final error " << r.final_error
                         << " m, NEES pos " << r.nees_pos << ", NEES rot " << r.nees_rot << ", min yaw std "
                         << r.min_yaw_std << " rad, min pos std " << r.min_pos_std << " m, features used "
                         << r.used << ", back-end median " << percentile(r.backend_ms, 0.5) << " ms p95 "
                         << percentile(r.backend_ms, 0.95) << " ms");
  CHECK(ate < 0.10);
  CHECK(r.final_error < 0.35);
  // Average NEES of a consistent 3-dof estimate is 3; allow 3x.
  CHECK(r.nees_pos < 9.0);
  CHECK(r.nees_rot < 9.0);
  // And not grossly pessimistic either (a filter can hide behind a huge P).
  CHECK(r.nees_pos > 0.3);
  CHECK(r.nees_rot > 0.3);
}

TEST_CASE("msckf: global yaw and position are unobservable: their prior variance is never reduced") {
  // The calibration block and the shifted clones keep the constraint too.
  for (bool online_calibration : {false, true}) {
    CAPTURE(online_calibration);
    RunOptions o;
    o.duration = 15.0;
    o.yaw_std = 0.05;
    o.position_std = 0.1;
    o.online_calibration = online_calibration;
    const RunResult r = run(o);
    CHECK(r.finite);
    MESSAGE("priors 0.05 rad yaw, 0.1 m position: min yaw std " << r.min_yaw_std << " rad, min position std "
                                                                 << r.min_pos_std << " m");
    // With the observability constraint no update carries information along
    // the four unobservable directions (a plain EKF would shrink both).
    CHECK(r.min_yaw_std > 0.98 * 0.05);
    CHECK(r.min_pos_std > 0.98 * 0.1);
  }
}

TEST_CASE("msckf: a stretch without features degrades to IMU propagation and recovers") {
  RunOptions o;
  o.duration = 20.0;
  o.blackout_start = 8.0;
  o.blackout_end = 10.0;
  const RunResult r = run(o);
  CHECK(r.finite);
  bool degraded_inside = true, ok_after = false, ok_before = false;
  for (size_t k = 0; k < r.t.size(); ++k) {
    if (r.t[k] > 8.06 && r.t[k] < 10.0) degraded_inside = degraded_inside && r.status[k] == CRVIOS_TRACKING_DEGRADED;
    if (r.t[k] > 6.0 && r.t[k] < 8.0) ok_before = ok_before || r.status[k] == CRVIOS_TRACKING_OK;
    if (r.t[k] > 11.0 && r.t[k] < 11.2) ok_after = r.status[k] == CRVIOS_TRACKING_OK;
  }
  CHECK(ok_before);
  CHECK(degraded_inside);
  CHECK(ok_after);
  MESSAGE("blackout: posyaw RMSE " << msckf_test::posyaw_rmse(r.est, r.gt) << " m, final " << r.final_error << " m");
  CHECK(msckf_test::posyaw_rmse(r.est, r.gt) < 0.2);
}

TEST_CASE("msckf: outliers are gated by chi-square") {
  RunOptions o;
  o.duration = 15.0;
  o.outlier_fraction = 0.05;
  const RunResult r = run(o);
  CHECK(r.finite);
  MESSAGE("outliers: posyaw RMSE " << msckf_test::posyaw_rmse(r.est, r.gt) << " m, chi2 rejected "
                                   << r.rejected_chi2 << ", used " << r.used);
  CHECK(r.rejected_chi2 > 20);
  CHECK(msckf_test::posyaw_rmse(r.est, r.gt) < 0.15);
}

TEST_CASE("msckf: initializes from the IMU at rest and reports INITIALIZING before") {
  RunOptions o;
  o.duration = 20.0;
  o.true_init = false;
  o.change_iterations_at = 12.0;
  const RunResult r = run(o);
  REQUIRE(r.frames > 300);
  CHECK(r.finite);
  // One second of samples is needed; the platform is still until 1.5 s.
  CHECK(r.init_time >= 0.85);
  CHECK(r.init_time < 1.5);
  const double ate = msckf_test::posyaw_rmse(r.est, r.gt);
  MESSAGE("static init at " << r.init_time << " s: posyaw RMSE " << ate << " m");
  CHECK(ate < 0.12);
  // The online iteration cap applies from the next frame.
  int worst_after = 0, worst_before = 0;
  for (size_t k = 0; k < r.t.size(); ++k)
    (r.t[k] >= 12.0 ? worst_after : worst_before) = std::max(r.t[k] >= 12.0 ? worst_after : worst_before, r.iterations[k]);
  CHECK(worst_after <= 2);
  CHECK(worst_before > 2);
}

TEST_CASE("msckf: frames before initialization are not estimates") {
  EstimatorOptions opt;
  EstimatorCore core(opt, msckf_test::euroc_rig());
  CHECK(core.status() == CRVIOS_TRACKING_INITIALIZING);
  const auto rep = core.process_frame(1000, {});
  CHECK_FALSE(core.initialized());
  CHECK(rep.clones == 0);
  CHECK(core.status() == CRVIOS_TRACKING_INITIALIZING);
}
