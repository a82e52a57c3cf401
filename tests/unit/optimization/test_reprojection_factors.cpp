#include "test_support.hpp"

#include <crvios/optimization/reprojection_factors.hpp>

#include <doctest/doctest.h>

#include <cstdio>

using namespace crvios;
using namespace crvios::optimization;
using namespace crvios::optimization::test;

namespace {

std::vector<std::shared_ptr<const core::CameraModel>> cameras() {
  return {std::make_shared<core::CameraModel>(752, 480, 458.7, 457.3, 367.2, 248.4, core::DistortionModel::Radtan,
                                                std::vector<double>{-0.283, 0.074, 1.9e-4, 1.8e-5}),
          std::make_shared<core::CameraModel>(640, 480, 380.0, 381.0, 321.0, 239.0,
                                                core::DistortionModel::Equidistant,
                                                std::vector<double>{-0.012, 0.006, -0.002, 0.0004})};
}

/// A scene: anchor and target body poses, an extrinsic, and a point seen in
/// front of both cameras.
struct Scene {
  std::vector<double> pose_a, pose_t, T_b_c;
  Eigen::Vector2d anchor_normalized;
  double rho = 0.0;
  Eigen::Vector3d p_w;
  Eigen::Vector3d p_ct;
};

Eigen::Vector3d to_camera(const std::vector<double>& pose, const std::vector<double>& T_b_c,
                          const Eigen::Vector3d& p_w) {
  const Eigen::Vector3d p_b = pose_rotation(pose.data()).conjugate() * (p_w - pose_position(pose.data()));
  return pose_rotation(T_b_c.data()).conjugate() * (p_b - pose_position(T_b_c.data()));
}

Scene random_scene(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.4, 0.4), depth(1.5, 6.0);
  for (;;) {
    Scene s;
    s.pose_a = random_pose(rng, 3.0);
    s.pose_t.resize(kPoseSize);
    Eigen::Matrix<double, 6, 1> delta;
    delta << random_vector(rng, 0.3), random_vector(rng, 0.1);
    PoseManifold().Plus(s.pose_a.data(), delta.data(), s.pose_t.data());
    s.T_b_c.resize(kPoseSize);
    set_pose(s.T_b_c.data(), random_vector(rng, 0.05),
             Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())) *
                 core::exp_quat(random_vector(rng, 0.05)));
    s.anchor_normalized = {u(rng), u(rng)};
    const double z = depth(rng);
    s.rho = 1.0 / z;
    const Eigen::Vector3d p_ca = z * Eigen::Vector3d(s.anchor_normalized.x(), s.anchor_normalized.y(), 1.0);
    const Eigen::Vector3d p_ba = pose_rotation(s.T_b_c.data()) * p_ca + pose_position(s.T_b_c.data());
    s.p_w = pose_rotation(s.pose_a.data()) * p_ba + pose_position(s.pose_a.data());
    s.p_ct = to_camera(s.pose_t, s.T_b_c, s.p_w);
    if (s.p_ct.z() > 0.5 && std::abs(s.p_ct.x() / s.p_ct.z()) < 0.6 && std::abs(s.p_ct.y() / s.p_ct.z()) < 0.6) {
      return s;
    }
  }
}

}  // namespace

TEST_CASE("reprojection factors: zero residual at the true state, pixel units") {
  std::mt19937 rng(3);
  for (const auto& camera : cameras()) {
    const Scene s = random_scene(rng);
    const Eigen::Vector2d uv = camera->project(s.p_ct);
    const double sigma = 1.5;
    const InverseDepthFactor inverse_depth(camera, s.anchor_normalized, uv, sigma);
    const PointFactor point(camera, uv, sigma);
    const double rho[] = {s.rho};
    const double* id_params[] = {s.pose_a.data(), s.pose_t.data(), s.T_b_c.data(), rho};
    const double* pt_params[] = {s.pose_t.data(), s.T_b_c.data(), s.p_w.data()};
    Eigen::Vector2d r;
    REQUIRE(inverse_depth.Evaluate(id_params, r.data(), nullptr));
    CHECK(r.norm() < 1e-8);
    REQUIRE(point.Evaluate(pt_params, r.data(), nullptr));
    CHECK(r.norm() < 1e-8);
    // A 3-pixel offset in the observation is a residual of 3 / sigma.
    const PointFactor offset(camera, uv + Eigen::Vector2d(3.0, 0.0), sigma);
    REQUIRE(offset.Evaluate(pt_params, r.data(), nullptr));
    CHECK(r.x() == doctest::Approx(-2.0));
    CHECK(r.y() == doctest::Approx(0.0));
  }
}

TEST_CASE("reprojection factors: analytic Jacobians match central differences on the manifold") {
  std::mt19937 rng(5);
  double worst_inverse_depth = 0.0, worst_point = 0.0;
  for (const auto& camera : cameras()) {
    for (int trial = 0; trial < 20; ++trial) {
      const Scene s = random_scene(rng);
      const Eigen::Vector2d uv = camera->project(s.p_ct) + Eigen::Vector2d(2.0 * trial / 20.0, -1.0);
      const InverseDepthFactor inverse_depth(camera, s.anchor_normalized, uv, 1.0);
      const PointFactor point(camera, uv, 1.0);
      worst_inverse_depth =
          std::max(worst_inverse_depth, jacobian_error(inverse_depth, {s.pose_a, s.pose_t, s.T_b_c, {s.rho}},
                                                       {true, true, true, false}));
      worst_point = std::max(worst_point, jacobian_error(point, {s.pose_t, s.T_b_c, {s.p_w.x(), s.p_w.y(), s.p_w.z()}},
                                                         {true, true, false}));
    }
  }
  std::printf("reprojection Jacobians: worst relative error inverse depth %.2e, point %.2e (40 states each)\n",
              worst_inverse_depth, worst_point);
  CHECK(worst_inverse_depth < 1e-6);
  CHECK(worst_point < 1e-6);
}

TEST_CASE("time-offset factor: analytic Jacobians (t_d included) match central differences") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> v(-0.5, 0.5), w(-150.0, 150.0), td(-0.03, 0.03);
  double worst = 0.0;
  for (const auto& camera : cameras()) {
    for (int trial = 0; trial < 20; ++trial) {
      const Scene s = random_scene(rng);
      const Eigen::Vector2d uv = camera->project(s.p_ct) + Eigen::Vector2d(1.0, -0.5);
      const ObservationTiming anchor{{v(rng), v(rng)}, td(rng)}, target{{w(rng), w(rng)}, td(rng)};
      const InverseDepthTdFactor factor(camera, s.anchor_normalized, anchor, uv, target, 1.0);
      worst = std::max(worst, jacobian_error(factor, {s.pose_a, s.pose_t, s.T_b_c, {s.rho}, {td(rng)}},
                                             {true, true, true, false, false}));
    }
  }
  std::printf("time-offset factor Jacobians: worst relative error %.2e (40 states)\n", worst);
  CHECK(worst < 1e-6);
}

TEST_CASE("time-offset factor: at each slot's own t_d it is the inverse-depth factor; moved observations cancel") {
  std::mt19937 rng(13);
  for (const auto& camera : cameras()) {
    const Scene s = random_scene(rng);
    const Eigen::Vector2d uv = camera->project(s.p_ct);
    const double rho[] = {s.rho};
    const double td_slots = 0.004;
    const ObservationTiming anchor{{0.3, -0.2}, td_slots}, target{{80.0, 40.0}, td_slots};
    const InverseDepthTdFactor factor(camera, s.anchor_normalized, anchor, uv, target, 1.5);
    const InverseDepthFactor plain(camera, s.anchor_normalized, uv, 1.5);
    double td[] = {td_slots};
    const double* with_td[] = {s.pose_a.data(), s.pose_t.data(), s.T_b_c.data(), rho, td};
    Eigen::Vector2d r, r_plain;
    REQUIRE(factor.Evaluate(with_td, r.data(), nullptr));
    REQUIRE(plain.Evaluate(with_td, r_plain.data(), nullptr));
    CHECK((r - r_plain).norm() < 1e-12);
    // The target observed 10 ms later along its velocity: t_d 10 ms later
    // than the slot's moves it back onto the prediction.
    const Eigen::Vector2d moved = uv + 0.010 * target.velocity;
    const ObservationTiming still{{0.0, 0.0}, td_slots};
    const InverseDepthTdFactor late(camera, s.anchor_normalized, still, moved, target, 1.5);
    td[0] = td_slots + 0.010;
    REQUIRE(late.Evaluate(with_td, r.data(), nullptr));
    CHECK(r.norm() < 1e-9);
  }
}

TEST_CASE("reprojection factors refuse points behind the camera and bad arguments") {
  std::mt19937 rng(9);
  const auto camera = cameras()[0];
  const Scene s = random_scene(rng);
  const InverseDepthFactor inverse_depth(camera, s.anchor_normalized, Eigen::Vector2d(300, 200), 1.0);
  const double negative[] = {-s.rho};
  const double* params[] = {s.pose_a.data(), s.pose_t.data(), s.T_b_c.data(), negative};
  Eigen::Vector2d r;
  CHECK_FALSE(inverse_depth.Evaluate(params, r.data(), nullptr));
  // The point mirrored through the target camera centre is behind it.
  const Eigen::Vector3d c_w = pose_rotation(s.pose_t.data()) * pose_position(s.T_b_c.data()) +
                              pose_position(s.pose_t.data());
  const Eigen::Vector3d behind = 2.0 * c_w - s.p_w;
  const PointFactor point(camera, Eigen::Vector2d(300, 200), 1.0);
  const double* pt_params[] = {s.pose_t.data(), s.T_b_c.data(), behind.data()};
  CHECK_FALSE(point.Evaluate(pt_params, r.data(), nullptr));
  CHECK_THROWS_AS(PointFactor(nullptr, Eigen::Vector2d(0, 0), 1.0), std::invalid_argument);
  CHECK_THROWS_AS(PointFactor(camera, Eigen::Vector2d(0, 0), 0.0), std::invalid_argument);
}
