// Behaviour of the plain-C example plugins: the dead-reckoning integrator
// uses its parameters and integrates correctly; the decimation policy drops
// exactly every N-th frame.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "crvios/host/calibration.hpp"
#include "crvios/host/plugin_host/plugin_host.hpp"
#include "test_plugin_paths.hpp"

using namespace crvios::plugin_host;

namespace {

constexpr double kG = 9.81;
constexpr int64_t kDt = 5000000;  // 200 Hz

struct Rig {
  std::shared_ptr<PluginLibrary> lib = PluginLibrary::open(crvios::test::c_examples_path());
  crvios_calibration calib = crvios::Calibration::euroc().to_abi();
  EstimatorInstance e = lib->create_estimator("imu_dead_reckoning", "{}", calib);
  std::vector<uint8_t> pixels = std::vector<uint8_t>(752 * 480, 128);
  int64_t t = 0;
  Eigen::Quaterniond q_w_i{Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX())};
  Eigen::Vector3d gyro_bias{0.01, -0.02, 0.005};

  void imu(const Eigen::Vector3d& a_w) {
    const Eigen::Vector3d f_i = q_w_i.inverse() * (a_w + Eigen::Vector3d(0, 0, kG));
    crvios_imu_sample s{sizeof(crvios_imu_sample), 0, t, {gyro_bias.x(), gyro_bias.y(), gyro_bias.z()},
                        {f_i.x(), f_i.y(), f_i.z()}};
    REQUIRE(e.add_imu(s) == CRVIOS_OK);
    t += kDt;
  }
  int32_t frame(crvios_state& st) {
    crvios_image im{sizeof(crvios_image), 752, 480, 752, CRVIOS_PIXEL_GRAY8, 0, pixels.data()};
    crvios_frame f{sizeof(crvios_frame), 1, t - kDt / 2, &im};
    REQUIRE(e.add_frame(f) == CRVIOS_OK);
    const int32_t status = e.get_state(st);
    if (status == CRVIOS_OK) CHECK(st.t_ns == f.t_ns);
    return status;
  }
};

Eigen::Quaterniond quat(const crvios_state& st) {
  return Eigen::Quaterniond(st.q_w_i[3], st.q_w_i[0], st.q_w_i[1], st.q_w_i[2]);
}

}  // namespace

TEST_CASE("imu_dead_reckoning: initializes at rest from gravity and gyro bias, then integrates") {
  Rig r;
  REQUIRE(r.e.start() == CRVIOS_OK);
  crvios_state st;
  for (int k = 0; k < 199; ++k) r.imu(Eigen::Vector3d::Zero());
  CHECK(r.frame(st) == CRVIOS_NOT_READY);  // init.rest_samples = 200 not reached
  CHECK(st.status == CRVIOS_TRACKING_INITIALIZING);
  r.imu(Eigen::Vector3d::Zero());
  REQUIRE(r.frame(st) == CRVIOS_OK);
  CHECK(st.status == CRVIOS_TRACKING_DEGRADED);  // IMU only, never a visual update
  // Gravity direction recovered: roll 0.2 rad (yaw unobservable, pitch 0).
  const Eigen::Vector3d up_i = r.q_w_i.inverse() * Eigen::Vector3d::UnitZ();
  CHECK((quat(st) * up_i - Eigen::Vector3d::UnitZ()).norm() < 1e-9);
  CHECK(st.bias_gyro[0] == doctest::Approx(0.01));
  CHECK(st.bias_gyro[1] == doctest::Approx(-0.02));

  // At rest for 2 s: no drift at all (biases are exact here).
  for (int k = 0; k < 400; ++k) r.imu(Eigen::Vector3d::Zero());
  REQUIRE(r.frame(st) == CRVIOS_OK);
  CHECK(Eigen::Vector3d(st.p_w_i[0], st.p_w_i[1], st.p_w_i[2]).norm() < 1e-9);

  // 1 m/s^2 along world x for 1 s (yaw of the estimate is the true yaw here
  // since the true yaw is 0): x = a t^2 / 2 = 0.5 m, v = 1 m/s.
  for (int k = 0; k < 200; ++k) r.imu(Eigen::Vector3d(1, 0, 0));
  r.imu(Eigen::Vector3d(1, 0, 0));
  REQUIRE(r.frame(st) == CRVIOS_OK);
  CHECK(st.v_w_i[0] == doctest::Approx(1.0).epsilon(0.01));
  CHECK(st.p_w_i[0] == doctest::Approx(0.5).epsilon(0.02));
  CHECK(std::abs(st.p_w_i[2]) < 1e-6);

  // integration.velocity_damping is online: the velocity decays as exp(-k t).
  REQUIRE(r.e.set_param("integration.velocity_damping", 1.0) == CRVIOS_OK);
  const double v0 = st.v_w_i[0];
  for (int k = 0; k < 200; ++k) r.imu(Eigen::Vector3d::Zero());
  REQUIRE(r.frame(st) == CRVIOS_OK);
  CHECK(st.v_w_i[0] == doctest::Approx(v0 * std::exp(-1.0)).epsilon(0.02));
}

TEST_CASE("imu_dead_reckoning: init.rest_samples and integration.gravity are used") {
  Rig r;
  REQUIRE(r.e.set_param("init.rest_samples", 50) == CRVIOS_OK);
  REQUIRE(r.e.set_param("integration.gravity", 9.75) == CRVIOS_OK);
  REQUIRE(r.e.start() == CRVIOS_OK);
  CHECK(r.e.set_param("init.rest_samples", 60) == CRVIOS_ERR_BAD_STATE);  // frozen by start
  crvios_state st;
  for (int k = 0; k < 49; ++k) r.imu(Eigen::Vector3d::Zero());
  CHECK(r.frame(st) == CRVIOS_NOT_READY);
  r.imu(Eigen::Vector3d::Zero());
  REQUIRE(r.frame(st) == CRVIOS_OK);
  // The specific force reads 9.81 at rest; with g = 9.75 the 0.06 m/s^2
  // excess is the accelerometer bias along gravity.
  const Eigen::Vector3d ba(st.bias_accel[0], st.bias_accel[1], st.bias_accel[2]);
  CHECK(ba.norm() == doctest::Approx(0.06).epsilon(1e-6));
  for (int k = 0; k < 200; ++k) r.imu(Eigen::Vector3d::Zero());
  REQUIRE(r.frame(st) == CRVIOS_OK);
  CHECK(std::abs(st.p_w_i[2]) < 1e-9);
}

TEST_CASE("fixed_decimation drops every N-th frame, never while initializing, N online") {
  auto lib = PluginLibrary::open(crvios::test::c_examples_path());
  PolicyInstance p = lib->create_policy("fixed_decimation", "{}");
  REQUIRE(p.set_param("decimation.every_n", 3) == CRVIOS_OK);
  crvios_policy_context c{};
  c.struct_size = sizeof c;
  Decision d;
  REQUIRE(p.start(c, d) == CRVIOS_OK);
  CHECK(d.changes.empty());
  std::vector<uint64_t> dropped;
  for (uint64_t i = 0; i < 20; ++i) {
    if (i == 12) REQUIRE(p.set_param("decimation.every_n", 4) == CRVIOS_OK);
    crvios_frame_context fc{};
    fc.struct_size = sizeof fc;
    fc.frame_index = i;
    fc.estimator_status = i < 3 ? CRVIOS_TRACKING_INITIALIZING : CRVIOS_TRACKING_OK;
    REQUIRE(p.decide(fc, d) == CRVIOS_OK);
    if (d.drop) dropped.push_back(i);
    crvios_frame_outcome o{sizeof(crvios_frame_outcome), d.drop ? 0u : 1u, 0, i, 0, 0};
    REQUIRE(p.frame_done(o) == CRVIOS_OK);
  }
  // Frame 2 would be dropped (3rd frame) but the estimator initializes.
  CHECK(dropped == std::vector<uint64_t>{5, 8, 11, 15, 19});
  REQUIRE(d.diagnostics.size() == 1);
  CHECK(d.diagnostics[0].value == 4.0);
}
