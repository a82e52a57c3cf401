#include "test_support.hpp"

#include <crvios/optimization/pose_manifold.hpp>

#include <doctest/doctest.h>

using namespace crvios;
using namespace crvios::optimization;
using namespace crvios::optimization::test;

TEST_CASE("pose manifold: Plus and Minus are inverse, the rotation is perturbed on the right") {
  std::mt19937 rng(2);
  const PoseManifold manifold;
  for (int trial = 0; trial < 50; ++trial) {
    const std::vector<double> x = random_pose(rng, 5.0);
    Eigen::Matrix<double, 6, 1> delta;
    delta << random_vector(rng, 1.0), random_vector(rng, 0.5);
    std::vector<double> y(kPoseSize);
    REQUIRE(manifold.Plus(x.data(), delta.data(), y.data()));
    CHECK(pose_rotation(y.data()).norm() == doctest::Approx(1.0).epsilon(1e-14));
    // Right perturbation: R_y = R_x Exp(dtheta), position additive in w.
    const Eigen::Quaterniond expected = pose_rotation(x.data()) * core::exp_quat(delta.tail<3>());
    CHECK(pose_rotation(y.data()).angularDistance(expected) < 1e-12);
    CHECK((pose_position(y.data()) - pose_position(x.data()) - delta.head<3>()).norm() < 1e-12);
    Eigen::Matrix<double, 6, 1> back;
    REQUIRE(manifold.Minus(y.data(), x.data(), back.data()));
    CHECK((back - delta).norm() < 1e-10);
  }
}

TEST_CASE("pose manifold: lifted Plus/Minus Jacobians and the exact Minus Jacobian") {
  const PoseManifold manifold;
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> plus;
  Eigen::Matrix<double, 6, 7, Eigen::RowMajor> minus;
  std::mt19937 rng(4);
  const std::vector<double> x = random_pose(rng, 1.0);
  REQUIRE(manifold.PlusJacobian(x.data(), plus.data()));
  REQUIRE(manifold.MinusJacobian(x.data(), minus.data()));
  CHECK((minus * plus).isIdentity());
  CHECK(plus.row(6).isZero());

  // pose_minus_jacobian = d((x [+] d) [-] x0)/dd, by central differences.
  Eigen::Matrix<double, 6, 1> offset;
  offset << random_vector(rng, 1.0), random_vector(rng, 0.7);
  std::vector<double> x1(kPoseSize);
  manifold.Plus(x.data(), offset.data(), x1.data());
  const Eigen::Matrix<double, 6, 6> analytic = pose_minus_jacobian(x1.data(), x.data());
  const double h = 1e-6;
  double worst = 0.0;
  for (int d = 0; d < 6; ++d) {
    Eigen::Matrix<double, 6, 1> step = Eigen::Matrix<double, 6, 1>::Zero();
    step[d] = h;
    std::vector<double> xp(kPoseSize), xm(kPoseSize);
    manifold.Plus(x1.data(), step.data(), xp.data());
    step[d] = -h;
    manifold.Plus(x1.data(), step.data(), xm.data());
    Eigen::Matrix<double, 6, 1> rp, rm;
    pose_minus(xp.data(), x.data(), rp.data());
    pose_minus(xm.data(), x.data(), rm.data());
    worst = std::max(worst, (analytic.col(d) - (rp - rm) / (2 * h)).cwiseAbs().maxCoeff());
  }
  CHECK(worst < 1e-8);
}
