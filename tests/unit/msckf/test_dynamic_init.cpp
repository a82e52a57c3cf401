// The shared dynamic initializer (crvios/optimization/dynamic_init.hpp) on
// the image-free simulation of the msckf tests: started in motion it
// recovers the gravity direction, velocity and biases; static and
// pure-rotation windows are refused; the msckf core started in motion gives
// its first pose within 1.5 s, and at rest still starts from the static
// initializer.
#include <doctest/doctest.h>

#include <crvios/msckf/estimator_core.hpp>
#include <crvios/optimization/dynamic_init.hpp>

#include <cmath>
#include <functional>

#include "sim_harness.hpp"

namespace {

using crvios::optimization::DynamicInitializer;
using crvios::optimization::DynamicInitOptions;
using crvios::optimization::DynamicInitResult;
using crvios::optimization::StereoFeature;

constexpr int64_t kFramePeriod = 50'000'000;  // 20 Hz
constexpr double kPi = 3.14159265358979323846;

DynamicInitOptions sim_options() {
  DynamicInitOptions o;
  const crvios::test_support::ImuNoise n;
  o.noise = {n.gyro_nd, n.accel_nd, n.gyro_rw, n.accel_rw};
  o.focal_px = 458.0;
  return o;
}

DynamicInitializer make_initializer() {
  const crvios::msckf::StereoRig rig = msckf_test::euroc_rig();
  return DynamicInitializer(sim_options(), rig.T_i_c0, rig.T_i_c1);
}

std::vector<StereoFeature> to_stereo(const std::vector<crvios::msckf::FeatureMeasurement>& in) {
  std::vector<StereoFeature> out;
  for (const auto& f : in) out.push_back({f.id, f.n0, f.n1, f.stereo});
  return out;
}

struct Truth {
  std::function<Eigen::Matrix3d(double)> R_w_i;
  std::function<Eigen::Vector3d(double)> p_w_i;
};

/// Feeds IMU and frames from t_start on (nothing before: a start in flight)
/// until the initializer answers or t_end; the result and its time.
struct Fed {
  std::optional<DynamicInitResult> result;
  double t = -1.0;
  std::string rejection;
};
Fed feed(DynamicInitializer& init, const std::vector<crvios::common::ImuMeasurement>& imu, const Truth& truth,
         double t_start, double t_end, uint32_t seed) {
  msckf_test::FeatureSim sim(crvios::Calibration::euroc(), msckf_test::make_room(2500, seed + 7), 150, 0.5, seed + 3);
  const int64_t start_ns = static_cast<int64_t>(t_start * 1e9), end_ns = static_cast<int64_t>(t_end * 1e9);
  int64_t next_frame = start_ns + 2'500'000;  // between IMU samples
  Fed out;
  for (const auto& m : imu) {
    if (m.t_ns < start_ns) continue;
    if (m.t_ns > end_ns) break;
    // As the host plays them: a frame before the samples after it.
    while (next_frame < m.t_ns) {
      const double tf = 1e-9 * static_cast<double>(next_frame);
      out.result = init.add_frame(next_frame, to_stereo(sim.observe(truth.R_w_i(tf), truth.p_w_i(tf))));
      next_frame += kFramePeriod;
      if (out.result) {
        out.t = tf;
        return out;
      }
    }
    init.add_imu(m);
  }
  out.rejection = init.last_rejection();
  return out;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / kPi;
}

}  // namespace

TEST_CASE("dynamic initializer: gravity direction, velocity and biases from a window in motion") {
  const msckf_test::Trajectory traj(1.5);
  const Eigen::Vector3d bg(0.01, -0.015, 0.008), ba(0.08, -0.06, 0.1);
  const Truth truth{[&](double t) { return traj.rotation(t); }, [&](double t) { return traj.position(t); }};
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    CAPTURE(seed);
    const auto imu = msckf_test::make_imu(traj, 9.0, 200.0, true, seed, {}, bg, ba);
    DynamicInitializer init = make_initializer();
    const double t_start = 3.5 + 1.5 * seed;  // in full motion (the ramp ends at 3.5 s)
    const Fed fed = feed(init, imu.samples, truth, t_start, t_start + 3.0, seed);
    INFO("rejection: " << fed.rejection);
    REQUIRE(fed.result);
    const DynamicInitResult& r = *fed.result;
    const msckf_test::TruthSample s = traj.at(fed.t);
    const size_t k = static_cast<size_t>(std::llround(fed.t * 200.0));
    const Eigen::Matrix3d R_est = r.state.q_w_i.toRotationMatrix();
    // The output frame differs from the truth's by a yaw and an origin:
    // compare the up direction and the velocity in the body frame.
    const double tilt_deg = angle_deg(R_est.transpose() * Eigen::Vector3d::UnitZ(), s.R_w_i.transpose() * Eigen::Vector3d::UnitZ());
    const double v_err = (R_est.transpose() * r.state.v_w_i - s.R_w_i.transpose() * s.v_w_i).norm();
    const double bg_err = (r.state.b_g - imu.bias_g[k]).norm(), ba_err = (r.state.b_a - imu.bias_a[k]).norm();
    MESSAGE("seed " << seed << ": initialized " << fed.t - t_start << " s after the start (" << init.attempts()
                    << " attempts), tilt error " << tilt_deg << " deg, velocity error " << v_err << " m/s (|v| "
                    << s.v_w_i.norm() << "), b_g error " << bg_err << " rad/s (|b_g| " << bg.norm() << "), b_a error "
                    << ba_err << " m/s^2 (|b_a| " << ba.norm() << "), reprojection " << r.reprojection_rms_px
                    << " px, |g| error " << r.gravity_error);
    // In 0.75 s of motion the accelerometer bias and the tilt are told apart
    // only by the rotation of the window (a tilt dtheta reads as a bias
    // g dtheta, 0.17 m/s^2 per degree): the bias is known to a prior's
    // width, the tilt to about a degree, and the stated covariance says so.
    const double tilt_std_deg =
        std::sqrt(r.covariance.block<3, 3>(0, 0).selfadjointView<Eigen::Lower>().eigenvalues().maxCoeff()) * 180.0 / kPi;
    MESSAGE("  tilt std " << tilt_std_deg << " deg");
    CHECK(fed.t - t_start < 1.0);
    CHECK(tilt_deg < 2.0);
    CHECK(tilt_deg < 4.0 * tilt_std_deg);
    CHECK(v_err < 0.05);
    CHECK(bg_err < 0.003);
    CHECK(ba_err < 0.3);
    CHECK(r.state.p_w_i.norm() == 0.0);
    CHECK(r.state.t_ns == static_cast<int64_t>(std::llround(fed.t * 1e9)));
    // The covariance says the same: positive on tilt, velocity and biases,
    // zero on position and yaw (they define the output frame).
    CHECK(r.covariance.allFinite());
    CHECK(r.covariance.block<3, 3>(3, 3).norm() == 0.0);
    const Eigen::Vector3d up_b = R_est.transpose() * Eigen::Vector3d::UnitZ();
    CHECK(up_b.dot(r.covariance.block<3, 3>(0, 0) * up_b) < 1e-12);
    CHECK(r.covariance.block<3, 3>(6, 6).diagonal().minCoeff() > 0.0);
    // The velocity error within 4 sigma of the stated uncertainty (per axis, floor included).
    const Eigen::Vector3d v_err_w = R_est * (R_est.transpose() * r.state.v_w_i - s.R_w_i.transpose() * s.v_w_i);
    for (int a = 0; a < 3; ++a) CHECK(std::abs(v_err_w[a]) < 4.0 * std::sqrt(r.covariance(6 + a, 6 + a)) + 1e-3);
  }
}

TEST_CASE("dynamic initializer: a static window and a pure rotation are refused, again and again") {
  SUBCASE("at rest") {
    const msckf_test::Trajectory still(100.0);  // never leaves its rest
    const auto imu = msckf_test::make_imu(still, 4.0, 200.0, true, 5);
    DynamicInitializer init = make_initializer();
    const Truth truth{[&](double t) { return still.rotation(t); }, [&](double t) { return still.position(t); }};
    const Fed fed = feed(init, imu.samples, truth, 0.5, 4.0, 5);
    CHECK_FALSE(fed.result);
    CHECK(init.attempts() > 40);  // every frame once the window is full
    CHECK(fed.rejection.find("too little motion") != std::string::npos);
  }
  SUBCASE("rotating in place") {
    // About all three axes, up to 0.6 rad/s, the IMU's origin fixed.
    const auto rotation = [](double t) -> Eigen::Matrix3d {
      Eigen::Matrix3d R0;
      R0 << 0, 0, 1, 0, -1, 0, 1, 0, 0;
      return (Eigen::AngleAxisd(0.5 * std::sin(1.2 * t), Eigen::Vector3d::UnitZ()) *
              Eigen::AngleAxisd(0.2 * std::sin(0.9 * t), Eigen::Vector3d::UnitY()) *
              Eigen::AngleAxisd(0.15 * std::sin(1.5 * t), Eigen::Vector3d::UnitX()))
                 .toRotationMatrix() *
             R0;
    };
    const Eigen::Vector3d p(0.0, 0.0, 1.5), g(0.0, 0.0, -9.81);
    std::vector<crvios::common::ImuMeasurement> imu;
    for (int k = 0; k <= 800; ++k) {
      const double t = k / 200.0, h = 1e-5;
      crvios::common::ImuMeasurement m;
      m.t_ns = static_cast<int64_t>(std::llround(t * 1e9));
      m.gyro = crvios::core::log_so3(rotation(t - h).transpose() * rotation(t + h)) / (2.0 * h);
      m.accel = rotation(t).transpose() * (-g);
      imu.push_back(m);
    }
    DynamicInitializer init = make_initializer();
    const Fed fed = feed(init, imu, {rotation, [&](double) { return p; }}, 0.5, 4.0, 6);
    CHECK_FALSE(fed.result);
    CHECK(init.attempts() > 40);
    CHECK(fed.rejection.find("too little motion") != std::string::npos);
  }
}

namespace {

/// The msckf core fed from t_start on: the time of its first pose (or -1)
/// and how it started.
struct CoreStart {
  double first_pose_after_s = -1.0;
  std::string kind;
  double v_err = 0.0;
};
CoreStart start_core(double t_start, uint32_t seed) {
  const msckf_test::Trajectory traj(1.5);
  const auto imu = msckf_test::make_imu(traj, t_start + 3.0, 200.0, true, seed);
  msckf_test::FeatureSim sim(crvios::Calibration::euroc(), msckf_test::make_room(2500, seed + 7), 150, 0.5, seed + 3);
  crvios::msckf::EstimatorOptions opt;
  opt.filter.feature_noise = 0.5 / 458.0;
  opt.filter.focal_px = 458.0;
  crvios::msckf::EstimatorCore core(opt, msckf_test::euroc_rig());
  const int64_t start_ns = static_cast<int64_t>(t_start * 1e9);
  int64_t next_frame = start_ns + 2'500'000;
  CoreStart out;
  for (const auto& m : imu.samples) {
    if (m.t_ns < start_ns) continue;
    while (next_frame < m.t_ns && m.t_ns > start_ns) {
      const double tf = 1e-9 * static_cast<double>(next_frame);
      const msckf_test::TruthSample s = traj.at(tf);
      core.process_frame(next_frame, sim.observe(s.R_w_i, s.p_w_i));
      next_frame += kFramePeriod;
      if (core.initialized() && out.first_pose_after_s < 0) {
        out.first_pose_after_s = tf - t_start;
        out.kind = core.init_kind();
        const Eigen::Matrix3d R = core.filter().state().q_w_i.toRotationMatrix();
        out.v_err = (R.transpose() * core.filter().state().v_w_i - s.R_w_i.transpose() * s.v_w_i).norm();
      }
    }
    core.add_imu(m);
  }
  return out;
}

}  // namespace

TEST_CASE("msckf started in motion gives its first pose within 1.5 s; at rest it starts static") {
  for (uint32_t seed = 1; seed <= 2; ++seed) {
    CAPTURE(seed);
    const CoreStart moving = start_core(4.0 + seed, seed);
    MESSAGE("in motion: first pose " << moving.first_pose_after_s << " s after the start (" << moving.kind
                                     << "), velocity error " << moving.v_err << " m/s");
    CHECK(moving.kind == "dynamic");
    CHECK(moving.first_pose_after_s >= 0.0);
    CHECK(moving.first_pose_after_s <= 1.5);
    CHECK(moving.v_err < 0.1);
  }
  const CoreStart rest = start_core(0.0, 3);
  MESSAGE("at rest: first pose " << rest.first_pose_after_s << " s (" << rest.kind << ")");
  CHECK(rest.kind == "static");
  CHECK(rest.first_pose_after_s <= 1.5);
}
