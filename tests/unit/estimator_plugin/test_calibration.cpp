#include <doctest/doctest.h>

#include <crvios/common/plugin/calibration.hpp>
#include <crvios/sdk/plugin.hpp>

#include "calibration_fixture.hpp"

using crvios::common::plugin::Cameras;
using crvios::common::plugin::rig_from_abi;

TEST_CASE("rig from the ABI: the camera use decides mono or stereo") {
  const crvios_calibration stereo = test::calibration(2), mono = test::calibration(1);
  CHECK(rig_from_abi(stereo, Cameras::MonoOrStereo, "x").stereo());
  CHECK_FALSE(rig_from_abi(mono, Cameras::MonoOrStereo, "x").stereo());
  CHECK_FALSE(rig_from_abi(stereo, Cameras::Mono, "x").stereo());  // camera 1 ignored
  CHECK(rig_from_abi(stereo, Cameras::Stereo, "x").stereo());
  CHECK_THROWS_WITH_AS(rig_from_abi(mono, Cameras::Stereo, "okvis"),
                       doctest::Contains("okvis is a stereo estimator: the calibration has 1 camera"),
                       crvios::sdk::ConfigError);
  CHECK_THROWS_WITH_AS(rig_from_abi(test::calibration(0), Cameras::Mono, "vins"),
                       "vins needs at least one camera in the calibration", crvios::sdk::ConfigError);
  crvios_calibration bad = stereo;
  bad.cameras[1].intrinsics[0] = -1;
  CHECK_THROWS_WITH_AS(rig_from_abi(bad, Cameras::Stereo, "okvis"), doctest::Contains("okvis: bad camera calibration"),
                       crvios::sdk::ConfigError);
  CHECK_NOTHROW(rig_from_abi(bad, Cameras::Mono, "vins"));  // a camera it does not use is not checked
}

TEST_CASE("rig from the ABI: row-major extrinsics, T_c1_c0, mono uses camera 0 twice") {
  const auto rig = rig_from_abi(test::calibration(2), Cameras::Stereo, "x");
  // p_i = T_i_c * p_c: the camera's x axis is the IMU's y axis.
  CHECK((rig.T_i_c0.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm() < 1e-12);
  CHECK(rig.T_i_c1.translation().x() == doctest::Approx(0.1));
  // Camera 1 sits 0.1 m along the IMU's x = camera 0's -y: a point at the
  // origin of camera 0 is at +0.1 along camera 1's y.
  const Eigen::Vector3d p_c1 = rig.T_c1_c0() * Eigen::Vector3d::Zero();
  CHECK((p_c1 - Eigen::Vector3d(0, 0.1, 0)).norm() < 1e-12);
  const auto mono = rig_from_abi(test::calibration(2), Cameras::Mono, "x");
  CHECK(mono.T_i_c1.isApprox(mono.T_i_c0));
  CHECK(mono.T_c1_c0().isApprox(Eigen::Isometry3d::Identity()));
}

TEST_CASE("rotation from the ABI is re-orthonormalized") {
  double m[16] = {1.0001, 0, 0, 1, 0, 0.9999, 0, 2, 0, 0, 1, 3, 0, 0, 0, 1};
  const Eigen::Isometry3d T = crvios::common::plugin::isometry_from_row_major(m);
  CHECK((T.linear() * T.linear().transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  CHECK(T.translation() == Eigen::Vector3d(1, 2, 3));
}

TEST_CASE("IMU calibration check names the plugin and what is wrong") {
  crvios_calibration c = test::calibration(1);
  CHECK_NOTHROW(crvios::common::plugin::check_imu_calibration(c.imu, "vins"));
  c.imu.accel_random_walk = 0;
  CHECK_THROWS_WITH_AS(crvios::common::plugin::check_imu_calibration(c.imu, "vins"),
                       doctest::Contains("vins: the IMU calibration needs positive noise densities"),
                       crvios::sdk::ConfigError);
  c = test::calibration(1);
  c.imu.gravity_magnitude = 1.62;  // the Moon's
  CHECK_THROWS_AS(crvios::common::plugin::check_imu_calibration(c.imu, "vins"), crvios::sdk::ConfigError);
}

TEST_CASE("IMU sample from the ABI") {
  crvios_imu_sample s{sizeof s, 0, 42, {1, 2, 3}, {4, 5, 6}};
  const auto m = crvios::common::plugin::imu_from_abi(s);
  CHECK(m.t_ns == 42);
  CHECK(m.gyro == Eigen::Vector3d(1, 2, 3));
  CHECK(m.accel == Eigen::Vector3d(4, 5, 6));
}
