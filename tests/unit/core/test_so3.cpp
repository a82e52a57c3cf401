// SO(3) helpers of crvios::core.
#include <crvios/core/geometry/so3.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace crvios::core;

TEST_CASE("so3: exp and log are inverse, including tiny angles and near pi") {
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  for (double scale : {1e-12, 1e-9, 1e-6, 1e-3, 0.5, 2.0, 3.1}) {
    for (int k = 0; k < 20; ++k) {
      const double z = N(rng), y = N(rng), x = N(rng);  // one order under every compiler
      Eigen::Vector3d axis(x, y, z);
      const Eigen::Vector3d phi = axis.normalized() * scale;
      const Eigen::Vector3d back = log_so3(exp_so3(phi));
      CHECK((back - phi).norm() <= 1e-10 * std::max(1.0, scale));
      CHECK((exp_quat(phi).toRotationMatrix() - exp_so3(phi)).norm() < 1e-12);
      CHECK((exp_so3(phi) - Eigen::AngleAxisd(scale, axis.normalized()).toRotationMatrix()).norm() < 1e-12);
    }
  }
  // Exactly pi: log has norm pi.
  CHECK(log_so3(exp_so3(Eigen::Vector3d(0, 0, M_PI))).norm() == doctest::Approx(M_PI).epsilon(1e-9));
  CHECK((vee(skew(Eigen::Vector3d(1, 2, 3))) - Eigen::Vector3d(1, 2, 3)).norm() == 0.0);
}

TEST_CASE("so3: right Jacobian matches finite differences") {
  const Eigen::Vector3d phi(0.3, -0.5, 0.2);
  const Eigen::Matrix3d Jr = right_jacobian(phi);
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d[i] = 1e-6;
    const Eigen::Vector3d col = log_so3(exp_so3(phi).transpose() * exp_so3(phi + d)) / 1e-6;
    CHECK((col - Jr.col(i)).norm() < 1e-5);
  }
  CHECK((right_jacobian_inverse(phi) * Jr - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  const Eigen::Quaterniond q = gravity_aligned_rotation(Eigen::Vector3d(0.3, 9.7, -0.5));
  CHECK((q * Eigen::Vector3d(0.3, 9.7, -0.5).normalized() - Eigen::Vector3d::UnitZ()).norm() < 1e-12);
  CHECK(std::abs(yaw_of(q.toRotationMatrix())) < 1e-12);
}
