#include <doctest/doctest.h>

#include "crvios/host/calibration.hpp"

TEST_CASE("EuRoC calibration: stereo baseline and ABI conversion") {
  const crvios::Calibration c = crvios::Calibration::euroc();
  REQUIRE(c.cameras.size() == 2);
  // The published EuRoC stereo baseline is 11.0 cm.
  const Eigen::Isometry3d T_c0_c1 = c.T_i_c(0).inverse() * c.T_i_c(1);
  CHECK(T_c0_c1.translation().norm() == doctest::Approx(0.1101).epsilon(0.01));
  // Rotations stay orthonormal after conversion.
  const crvios_calibration abi = c.to_abi();
  CHECK(abi.camera_count == 2);
  CHECK(abi.cameras[1].intrinsics[2] == doctest::Approx(379.999));
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) R(r, k) = abi.cameras[0].T_i_c[4 * r + k];
  CHECK((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
}
