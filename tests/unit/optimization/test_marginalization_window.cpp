// The marginalization prior on a small visual-inertial window built from the
// library's own factors: against a dense reference from Ceres's evaluation,
// and against the full solution.
#include "test_support.hpp"

#include <crvios/optimization/imu_factor.hpp>
#include <crvios/optimization/marginalization.hpp>
#include <crvios/optimization/reprojection_factors.hpp>

#include <ceres/crs_matrix.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <doctest/doctest.h>

#include <array>
#include <cstdio>

using namespace crvios;
using namespace crvios::optimization;
using namespace crvios::optimization::test;

namespace {

constexpr int kFrames = 3;
constexpr int kPoints = 12;

/// Three IMU-linked frames observing twelve world points, with the factors
/// kept outside any ceres::Problem so several problems can share them.
struct Window {
  std::array<std::vector<double>, kFrames> pose, speed_bias;
  std::vector<double> T_b_c = std::vector<double>(kPoseSize);
  std::array<std::array<double, 3>, kPoints> point{};
  std::vector<std::unique_ptr<ImuFactor>> imu;  // imu[k]: frame k -> k+1
  struct Observation {
    int frame, point;
    std::unique_ptr<PointFactor> factor;
  };
  std::vector<Observation> observations;
  ceres::HuberLoss loss{1.0};
  PoseManifold manifold;

  explicit Window(std::mt19937& rng) {
    const SinusoidTrajectory traj;
    const auto camera = std::make_shared<common::CameraModel>(752, 480, 458.0, 457.0, 367.0, 248.0,
                                                              common::DistortionModel::Radtan,
                                                              std::vector<double>{-0.28, 0.07, 2e-4, 2e-5});
    set_pose(T_b_c.data(), Eigen::Vector3d(0.02, -0.06, 0.01),
             Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY())));
    std::array<double, kFrames> t{};
    std::array<std::vector<double>, kFrames> true_pose;
    for (int k = 0; k < kFrames; ++k) {
      t[k] = 0.5 + 0.1 * k;
      true_pose[k].resize(kPoseSize);
      set_pose(true_pose[k].data(), traj.p_w_b(t[k]), traj.q_w_b(t[k]));
      const Eigen::Vector3d v = traj.v_w_b(t[k]);
      speed_bias[k] = {v.x(), v.y(), v.z(), 0, 0, 0, 0, 0, 0};
    }
    ImuNoise noise;
    noise.gyro_noise_density = 0.005;
    noise.accel_noise_density = 0.05;
    noise.gyro_random_walk = 0.001;
    noise.accel_random_walk = 0.01;
    const auto samples = traj.samples(0.0, 1.0, 200.0);
    for (int k = 0; k + 1 < kFrames; ++k) {
      auto pre = std::make_shared<ImuPreintegration>(
          preintegrate(samples, std::llround(t[k] * 1e9), std::llround(t[k + 1] * 1e9), noise, ImuBias{}));
      imu.push_back(std::make_unique<ImuFactor>(pre, traj.g_w));
    }
    // Points in front of the middle camera, kept if every camera sees them.
    std::uniform_real_distribution<double> u(-0.5, 0.5), depth(3.0, 6.0);
    std::normal_distribution<double> pixel_noise(0.0, 0.7);
    const auto camera_point = [&](int k, const Eigen::Vector3d& p_w) {
      const Eigen::Vector3d p_b =
          pose_rotation(true_pose[k].data()).conjugate() * (p_w - pose_position(true_pose[k].data()));
      return Eigen::Vector3d(pose_rotation(T_b_c.data()).conjugate() * (p_b - pose_position(T_b_c.data())));
    };
    for (int j = 0; j < kPoints;) {
      const Eigen::Vector3d p_c = depth(rng) * Eigen::Vector3d(u(rng), u(rng), 1.0);
      const Eigen::Vector3d p_b = pose_rotation(T_b_c.data()) * p_c + pose_position(T_b_c.data());
      const Eigen::Vector3d p_w = pose_rotation(true_pose[1].data()) * p_b + pose_position(true_pose[1].data());
      bool visible = true;
      for (int k = 0; k < kFrames; ++k) {
        const Eigen::Vector3d c = camera_point(k, p_w);
        visible = visible && c.z() > 1.0 && camera->in_image(camera->project(c), 10.0);
      }
      if (!visible) continue;
      point[j] = {p_w.x(), p_w.y(), p_w.z()};
      for (int k = 0; k < kFrames; ++k) {
        const Eigen::Vector2d uv =
            camera->project(camera_point(k, p_w)) + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng));
        observations.push_back({k, j, std::make_unique<PointFactor>(camera, uv, 0.7)});
      }
      ++j;
    }
    // Start away from the truth.
    for (int k = 0; k < kFrames; ++k) {
      pose[k].resize(kPoseSize);
      Eigen::Matrix<double, 6, 1> delta;
      delta << random_vector(rng, 0.02), random_vector(rng, 0.01);
      manifold.Plus(true_pose[k].data(), delta.data(), pose[k].data());
      for (int i = 0; i < 3; ++i) speed_bias[k][i] += random_vector(rng, 0.05)[i];
    }
    for (auto& p : point)
      for (double& c : p) c += random_vector(rng, 0.05).x();
  }

  std::vector<double*> imu_blocks(int k) {
    return {pose[k].data(), speed_bias[k].data(), pose[k + 1].data(), speed_bias[k + 1].data()};
  }
  std::vector<double*> observation_blocks(const Observation& o) {
    return {pose[o.frame].data(), T_b_c.data(), point[o.point].data()};
  }

  static ceres::Problem::Options problem_options() {
    ceres::Problem::Options options;
    options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return options;
  }

  /// Adds the residuals of frames >= first_frame (IMU links between them,
  /// observations from them) and declares the pose manifolds.
  std::vector<ceres::ResidualBlockId> add_to(ceres::Problem& problem, int first_frame) {
    std::vector<ceres::ResidualBlockId> ids;
    for (int k = first_frame; k + 1 < kFrames; ++k) ids.push_back(problem.AddResidualBlock(imu[k].get(), nullptr, imu_blocks(k)));
    for (const Observation& o : observations) {
      if (o.frame >= first_frame) ids.push_back(problem.AddResidualBlock(o.factor.get(), &loss, observation_blocks(o)));
    }
    for (int k = first_frame; k < kFrames; ++k) problem.SetManifold(pose[k].data(), &manifold);
    problem.SetManifold(T_b_c.data(), &manifold);
    return ids;
  }

  /// Marginalizes frame 0 (pose and speed-and-bias) at the current values.
  std::unique_ptr<MarginalizationPrior> marginalize_first_frame() {
    Marginalizer m;
    for (auto& p : pose) m.set_pose_block(p.data());
    m.set_pose_block(T_b_c.data());
    m.marginalize_block(pose[0].data());
    m.marginalize_block(speed_bias[0].data());
    REQUIRE(m.add_residual(*imu[0], nullptr, imu_blocks(0)));
    for (const Observation& o : observations) {
      if (o.frame == 0) REQUIRE(m.add_residual(*o.factor, &loss, observation_blocks(o)));
    }
    return m.marginalize();
  }
};

Eigen::MatrixXd dense(const ceres::CRSMatrix& crs) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int i = crs.rows[row]; i < crs.rows[row + 1]; ++i) out(row, crs.cols[i]) = crs.values[i];
  }
  return out;
}

ceres::Solver::Options tight_solver() {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  options.logging_type = ceres::SILENT;
  return options;
}

}  // namespace

TEST_CASE("window marginalization equals the dense Schur complement of Ceres's own linearization") {
  std::mt19937 rng(21);
  Window w(rng);
  ceres::Problem problem(Window::problem_options());
  const std::vector<ceres::ResidualBlockId> all = w.add_to(problem, 0);
  const auto prior = w.marginalize_first_frame();
  REQUIRE(prior);

  // Ceres's Jacobian (tangent space, robust loss applied) of the residuals
  // touching frame 0, columns [frame 0 | the prior's blocks].
  ceres::Problem::EvaluateOptions options;
  options.parameter_blocks = {w.pose[0].data(), w.speed_bias[0].data()};
  for (double* b : prior->parameter_blocks()) options.parameter_blocks.push_back(b);
  for (const ceres::ResidualBlockId id : all) {
    std::vector<double*> blocks;
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    if (blocks[0] == w.pose[0].data()) options.residual_blocks.push_back(id);
  }
  double cost = 0.0;
  std::vector<double> residuals;
  ceres::CRSMatrix crs;
  REQUIRE(problem.Evaluate(options, &cost, &residuals, nullptr, &crs));
  const Eigen::MatrixXd J = dense(crs);
  const Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(residuals.data(), static_cast<Eigen::Index>(residuals.size()));
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::VectorXd g = J.transpose() * r;
  const int m = 15, n = static_cast<int>(H.rows()) - m;
  REQUIRE(n == 6 + 9 + 6 + 3 * kPoints);
  const Eigen::MatrixXd H_mm_inv = H.topLeftCorner(m, m).inverse();
  const Eigen::MatrixXd H_schur = H.bottomRightCorner(n, n) - H.bottomLeftCorner(n, m) * H_mm_inv * H.topRightCorner(m, n);
  const Eigen::VectorXd g_schur = g.tail(n) - H.bottomLeftCorner(n, m) * H_mm_inv * g.head(m);

  const double info_error = (prior->information() - H_schur).cwiseAbs().maxCoeff() / H_schur.cwiseAbs().maxCoeff();
  const double grad_error = (prior->gradient() - g_schur).cwiseAbs().maxCoeff() / g_schur.cwiseAbs().maxCoeff();
  std::printf("window prior vs dense Schur of Ceres's Jacobian: information %.2e, gradient %.2e (relative); rank %d of %d\n",
              info_error, grad_error, prior->rank(), n);
  CHECK(info_error < 1e-8);
  CHECK(grad_error < 1e-8);

  // The prior's own Jacobians against central differences on the manifold,
  // away from its linearization point.
  std::vector<std::vector<double>> blocks;
  std::vector<bool> is_pose;
  for (const auto& b : prior->blocks()) {
    std::vector<double> x = b.x0;
    if (b.pose) {
      Eigen::Matrix<double, 6, 1> delta;
      delta << random_vector(rng, 0.1), random_vector(rng, 0.2);
      PoseManifold().Plus(b.x0.data(), delta.data(), x.data());
    } else {
      for (double& c : x) c += random_vector(rng, 0.1).x();
    }
    blocks.push_back(x);
    is_pose.push_back(b.pose);
  }
  const double jac_error = jacobian_error(*prior, blocks, is_pose);
  std::printf("marginalization prior Jacobians: worst relative error %.2e\n", jac_error);
  CHECK(jac_error < 1e-6);
}

TEST_CASE("with frame 0 marginalized at the optimum, the reduced window has the same solution") {
  std::mt19937 rng(22);
  Window w(rng);
  {
    ceres::Problem full(Window::problem_options());
    w.add_to(full, 0);
    // Gauge: the extrinsic and three points known.
    full.SetParameterBlockConstant(w.T_b_c.data());
    for (int j = 0; j < 3; ++j) full.SetParameterBlockConstant(w.point[j].data());
    ceres::Solver::Summary summary;
    ceres::Solve(tight_solver(), &full, &summary);
    REQUIRE(summary.IsSolutionUsable());
  }
  const auto optimum_pose = w.pose;
  const auto optimum_speed_bias = w.speed_bias;
  const auto optimum_point = w.point;

  const auto prior = w.marginalize_first_frame();
  REQUIRE(prior);
  ceres::Problem reduced(Window::problem_options());
  w.add_to(reduced, 1);
  reduced.AddResidualBlock(prior.get(), nullptr, prior->parameter_blocks());
  reduced.SetParameterBlockConstant(w.T_b_c.data());
  for (int j = 0; j < 3; ++j) reduced.SetParameterBlockConstant(w.point[j].data());

  // Start the reduced problem away from the optimum.
  for (int k = 1; k < kFrames; ++k) {
    Eigen::Matrix<double, 6, 1> delta;
    delta << random_vector(rng, 0.02), random_vector(rng, 0.01);
    w.manifold.Plus(optimum_pose[k].data(), delta.data(), w.pose[k].data());
    for (double& c : w.speed_bias[k]) c += random_vector(rng, 0.02).x();
  }
  for (int j = 3; j < kPoints; ++j)
    for (double& c : w.point[j]) c += random_vector(rng, 0.05).x();
  ceres::Solver::Summary summary;
  ceres::Solve(tight_solver(), &reduced, &summary);
  REQUIRE(summary.IsSolutionUsable());

  double position = 0.0, rotation = 0.0, speed_bias = 0.0, point = 0.0;
  for (int k = 1; k < kFrames; ++k) {
    double d[6];
    pose_minus(w.pose[k].data(), optimum_pose[k].data(), d);
    position = std::max(position, Eigen::Map<Eigen::Vector3d>(d).norm());
    rotation = std::max(rotation, Eigen::Map<Eigen::Vector3d>(d + 3).norm());
    for (int i = 0; i < kSpeedBiasSize; ++i)
      speed_bias = std::max(speed_bias, std::abs(w.speed_bias[k][i] - optimum_speed_bias[k][i]));
  }
  for (int j = 0; j < kPoints; ++j)
    for (int i = 0; i < 3; ++i) point = std::max(point, std::abs(w.point[j][i] - optimum_point[j][i]));
  std::printf("reduced vs full solution: position %.2e m, rotation %.2e rad, speed/bias %.2e, points %.2e m (%d iterations)\n",
              position, rotation, speed_bias, point, static_cast<int>(summary.iterations.size()));
  CHECK(position < 1e-6);
  CHECK(rotation < 1e-6);
  CHECK(speed_bias < 1e-5);
  CHECK(point < 1e-6);
}
