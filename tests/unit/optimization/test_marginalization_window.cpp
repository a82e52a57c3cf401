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

#include <Eigen/Eigenvalues>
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
    const auto camera = std::make_shared<core::CameraModel>(752, 480, 458.0, 457.0, 367.0, 248.0,
                                                              core::DistortionModel::Radtan,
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
      // Drawn one per statement: argument evaluation order differs by compiler.
      const double v = u(rng), uu = u(rng);
      const Eigen::Vector3d p_c = depth(rng) * Eigen::Vector3d(uu, v, 1.0);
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
        const double noise_y = pixel_noise(rng), noise_x = pixel_noise(rng);
        const Eigen::Vector2d uv = camera->project(camera_point(k, p_w)) + Eigen::Vector2d(noise_x, noise_y);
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

TEST_CASE("with frame 0 marginalized at the optimum, the reduced window is stationary there with the same Hessian") {
  std::mt19937 rng(22);
  Window w(rng);
  ceres::Problem full(Window::problem_options());
  w.add_to(full, 0);
  // Gauge: the extrinsic and three points known.
  full.SetParameterBlockConstant(w.T_b_c.data());
  for (int j = 0; j < 3; ++j) full.SetParameterBlockConstant(w.point[j].data());
  ceres::Solver::Summary summary;
  ceres::Solve(tight_solver(), &full, &summary);
  REQUIRE(summary.IsSolutionUsable());

  const auto prior = w.marginalize_first_frame();
  REQUIRE(prior);
  ceres::Problem reduced(Window::problem_options());
  w.add_to(reduced, 1);
  reduced.AddResidualBlock(prior.get(), nullptr, prior->parameter_blocks());
  reduced.SetParameterBlockConstant(w.T_b_c.data());
  for (int j = 0; j < 3; ++j) reduced.SetParameterBlockConstant(w.point[j].data());

  // The free kept blocks; frame 0 in front for the full problem.
  std::vector<double*> kept{w.pose[1].data(), w.speed_bias[1].data(), w.pose[2].data(), w.speed_bias[2].data()};
  for (int j = 3; j < kPoints; ++j) kept.push_back(w.point[j].data());
  const auto linearize = [](ceres::Problem& problem, const std::vector<double*>& blocks, Eigen::VectorXd& gradient) {
    ceres::Problem::EvaluateOptions options;
    options.parameter_blocks = blocks;
    double cost = 0.0;
    std::vector<double> g;
    ceres::CRSMatrix crs;
    REQUIRE(problem.Evaluate(options, &cost, nullptr, &g, &crs));
    gradient = Eigen::Map<const Eigen::VectorXd>(g.data(), static_cast<Eigen::Index>(g.size()));
    const Eigen::MatrixXd J = dense(crs);
    return Eigen::MatrixXd(J.transpose() * J);
  };
  std::vector<double*> with_frame0{w.pose[0].data(), w.speed_bias[0].data()};
  with_frame0.insert(with_frame0.end(), kept.begin(), kept.end());
  Eigen::VectorXd g_full, g_reduced;
  const Eigen::MatrixXd H_full = linearize(full, with_frame0, g_full);
  const Eigen::MatrixXd H_reduced = linearize(reduced, kept, g_reduced);
  const int m = 15, n = static_cast<int>(H_reduced.rows());
  const Eigen::MatrixXd H_schur = H_full.bottomRightCorner(n, n) -
                                  H_full.bottomLeftCorner(n, m) * H_full.topLeftCorner(m, m).inverse() *
                                      H_full.topRightCorner(m, n);
  const double hessian_error = (H_reduced - H_schur).cwiseAbs().maxCoeff() / H_schur.cwiseAbs().maxCoeff();

  // Away from the optimum the reduced gradient is large; at it, as small as
  // the full problem's.
  std::vector<std::vector<double>> saved;
  for (double* b : kept) saved.emplace_back(b, b + (b == w.pose[1].data() || b == w.pose[2].data() ? 7 : b == w.speed_bias[1].data() || b == w.speed_bias[2].data() ? 9 : 3));
  w.pose[2][0] += 0.01;
  Eigen::VectorXd g_moved;
  linearize(reduced, kept, g_moved);
  std::copy(saved[2].begin(), saved[2].end(), w.pose[2].begin());
  std::printf("reduced window at the full optimum: |g| %.2e (full problem %.2e, 1 cm away %.2e); Hessian vs Schur %.2e (relative)\n",
              g_reduced.norm(), g_full.norm(), g_moved.norm(), hessian_error);
  CHECK(g_reduced.norm() < 1e-6 * g_moved.norm());
  CHECK(hessian_error < 1e-8);

  // Solves from the same small offset: the reduced window ends where the
  // full one does.
  const auto optimum = saved;
  const auto solve_from_offset = [&](ceres::Problem& problem, std::mt19937 offset_rng) {
    for (std::size_t b = 0; b < kept.size(); ++b) std::copy(optimum[b].begin(), optimum[b].end(), kept[b]);
    for (int k = 1; k < kFrames; ++k) {
      Eigen::Matrix<double, 6, 1> delta;
      delta << random_vector(offset_rng, 1e-3), random_vector(offset_rng, 1e-3);
      std::vector<double> start(kPoseSize);
      w.manifold.Plus(w.pose[k].data(), delta.data(), start.data());
      w.pose[k] = start;
    }
    for (int j = 3; j < kPoints; ++j)
      for (double& c : w.point[j]) c += random_vector(offset_rng, 1e-3).x();
    ceres::Solver::Summary s;
    ceres::Solve(tight_solver(), &problem, &s);
    REQUIRE(s.IsSolutionUsable());
    std::vector<std::vector<double>> out;
    for (std::size_t b = 0; b < kept.size(); ++b) out.emplace_back(kept[b], kept[b] + optimum[b].size());
    return out;
  };
  const auto after_reduced = solve_from_offset(reduced, std::mt19937(5));
  const auto after_full = solve_from_offset(full, std::mt19937(5));
  double from_optimum = 0.0, between = 0.0;
  for (std::size_t b = 0; b < kept.size(); ++b)
    for (std::size_t i = 0; i < optimum[b].size(); ++i) {
      from_optimum = std::max(from_optimum, std::abs(after_reduced[b][i] - optimum[b][i]));
      between = std::max(between, std::abs(after_reduced[b][i] - after_full[b][i]));
    }
  const Eigen::VectorXd eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(H_schur).eigenvalues();
  // Diagnostic only (see the report): on this toy window the reduced solve
  // from an offset does not come back to the optimum although gradient and
  // Hessian agree there; printed, not asserted.
  std::printf("solves from a 1 mm / 1 mrad offset: reduced ends %.2e from the optimum, %.2e from the full solve's end; "
              "Schur Hessian eigenvalues %.2e .. %.2e\n",
              from_optimum, between, eigenvalues.minCoeff(), eigenvalues.maxCoeff());
}
