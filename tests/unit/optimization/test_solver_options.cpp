#include <crvios/core/time/cpu_clock.hpp>
#include <crvios/optimization/pose_manifold.hpp>
#include <crvios/optimization/reprojection_factors.hpp>
#include <crvios/optimization/solver_options.hpp>

#include <ceres/problem.h>
#include <ceres/sized_cost_function.h>
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using namespace crvios::optimization;

TEST_CASE("solver options follow backend.max_iterations and the time cap") {
  SolverSettings settings;
  settings.max_iterations = 8;
  settings.max_time_seconds = 0.035;
  const ceres::Solver::Options dense = make_solver_options(settings);
  CHECK(dense.max_num_iterations == 8);
  // The default cap is the thread's CPU time (solve()); Ceres's wall cap is the backstop.
  CHECK(settings.time_cap == TimeCap::ThreadCpu);
  CHECK(dense.max_solver_time_in_seconds == doctest::Approx(0.035 * kWallBackstopFactor));
  CHECK(dense.linear_solver_type == ceres::DENSE_SCHUR);
  CHECK(dense.num_threads == 1);
  CHECK_FALSE(dense.minimizer_progress_to_stdout);
  std::string why;
  CHECK(dense.IsValid(&why));

  settings.max_iterations = 1;
  settings.linear_solver = LinearSolver::SparseNormalCholesky;
  const ceres::Solver::Options sparse = make_solver_options(settings);
  CHECK(sparse.max_num_iterations == 1);
  CHECK(sparse.linear_solver_type == ceres::SPARSE_NORMAL_CHOLESKY);
  CHECK(sparse.IsValid(&why));

  settings.time_cap = TimeCap::Wall;
  CHECK(make_solver_options(settings).max_solver_time_in_seconds == doctest::Approx(0.035));
}

TEST_CASE("solver options refuse an iteration count below 1 or a bad time cap") {
  SolverSettings settings;
  settings.max_iterations = 0;
  CHECK_THROWS_AS(make_solver_options(settings), std::invalid_argument);
  settings.max_iterations = 5;
  settings.max_time_seconds = 0.0;
  CHECK_THROWS_AS(make_solver_options(settings), std::invalid_argument);
  settings.max_time_seconds = NAN;
  CHECK_THROWS_AS(make_solver_options(settings), std::invalid_argument);
}

namespace {

/// Rosenbrock's function as two residuals, 10 (y - x^2) and 1 - x; from
/// (-1.2, 1) a trust-region method needs far more than a few iterations.
/// Each evaluation first waits: sleeping (wall time, no CPU) or spinning
/// (CPU time), so that the two caps can be told apart.
class SlowRosenbrock final : public ceres::SizedCostFunction<2, 2> {
 public:
  enum class Wait { Sleep, Spin };
  SlowRosenbrock(Wait wait, std::chrono::microseconds duration) : wait_(wait), duration_(duration) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (wait_ == Wait::Sleep) {
      std::this_thread::sleep_for(duration_);
    } else {
      const int64_t until = crvios::core::thread_cpu_ns() + static_cast<int64_t>(duration_.count()) * 1000;
      while (crvios::core::thread_cpu_ns() < until) {
      }
    }
    const double x = parameters[0][0], y = parameters[0][1];
    residuals[0] = 10.0 * (y - x * x);
    residuals[1] = 1.0 - x;
    if (jacobians && jacobians[0]) {
      jacobians[0][0] = -20.0 * x;
      jacobians[0][1] = 10.0;
      jacobians[0][2] = -1.0;
      jacobians[0][3] = 0.0;
    }
    return true;
  }

 private:
  Wait wait_;
  std::chrono::microseconds duration_;
};

ceres::Solver::Summary solve_rosenbrock(SlowRosenbrock::Wait wait, TimeCap cap, double cap_seconds, int iterations) {
  double xy[2] = {-1.2, 1.0};
  ceres::Problem problem;
  problem.AddResidualBlock(new SlowRosenbrock(wait, std::chrono::microseconds(2000)), nullptr, xy);
  SolverSettings settings;
  settings.max_iterations = iterations;
  settings.max_time_seconds = cap_seconds;
  settings.time_cap = cap;
  ceres::Solver::Options options = make_solver_options(settings);
  options.function_tolerance = 0.0;
  options.gradient_tolerance = 0.0;
  options.parameter_tolerance = 0.0;
  ceres::Solver::Summary summary;
  solve(settings, options, &problem, &summary);
  return summary;
}

}  // namespace

TEST_CASE("solve: the CPU-time cap ignores time the thread does not run, and stops a solve that spends CPU") {
  using Wait = SlowRosenbrock::Wait;
  // 12 iterations of >= 2 ms sleep each: > 24 ms wall, almost no CPU.
  const ceres::Solver::Summary asleep_cpu = solve_rosenbrock(Wait::Sleep, TimeCap::ThreadCpu, 0.010, 12);
  const ceres::Solver::Summary asleep_wall = solve_rosenbrock(Wait::Sleep, TimeCap::Wall, 0.010, 12);
  // Spinning, 2 ms of CPU per evaluation: a 10 ms CPU cap ends it after a few iterations.
  const int64_t before = crvios::core::thread_cpu_ns();
  const ceres::Solver::Summary spinning = solve_rosenbrock(Wait::Spin, TimeCap::ThreadCpu, 0.010, 200);
  const double spent_s = static_cast<double>(crvios::core::thread_cpu_ns() - before) * 1e-9;
  std::printf("solve caps: asleep, CPU cap %zu iterations (%s), wall cap %zu (%s); spinning, CPU cap %zu "
              "iterations in %.1f ms of CPU (%s)\n",
              asleep_cpu.iterations.size() - 1, ceres::TerminationTypeToString(asleep_cpu.termination_type),
              asleep_wall.iterations.size() - 1, ceres::TerminationTypeToString(asleep_wall.termination_type),
              spinning.iterations.size() - 1, spent_s * 1e3,
              ceres::TerminationTypeToString(spinning.termination_type));
  CHECK(asleep_cpu.iterations.size() == 13);  // iteration 0 (the start) + 12
  CHECK(asleep_cpu.termination_type == ceres::NO_CONVERGENCE);
  CHECK(asleep_wall.iterations.size() < 13);
  CHECK(spinning.termination_type == ceres::USER_SUCCESS);
  CHECK(spinning.IsSolutionUsable());
  CHECK(spinning.iterations.size() < 20);
  // Checked between iterations: at most one iteration (a few evaluations of 2 ms) past the cap.
  CHECK(spent_s >= 0.010);
  CHECK(spent_s < 0.010 + 0.025);
}

namespace {

/// A unary 9-dim residual x - target, as a stand-in for a speed-and-bias
/// block tied to nothing but its prior: a block Ceres's own ordering puts
/// among the eliminated ones.
class UnaryPrior final : public ceres::SizedCostFunction<9, 9> {
 public:
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    for (int i = 0; i < 9; ++i) residuals[i] = parameters[0][i] - 0.1 * i;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 9, 9, Eigen::RowMajor>>{jacobians[0]}.setIdentity();
    }
    return true;
  }
};

/// Four body poses along x looking down +z at 30 points, one camera at the
/// body, every point seen from every pose, with perturbed initial values;
/// plus four free 9-blocks with a unary prior. Solved with or without
/// eliminate_first; returns the summary, and leaves the solution in the
/// blocks.
struct PointWindow {
  std::shared_ptr<const crvios::core::CameraModel> camera = std::make_shared<crvios::core::CameraModel>(
      752, 480, 458.7, 457.3, 367.2, 248.4, crvios::core::DistortionModel::Radtan,
      std::vector<double>{-0.283, 0.074, 1.9e-4, 1.8e-5});
  std::vector<std::vector<double>> poses, points, speed_biases;
  std::vector<double> T_b_c = std::vector<double>(kPoseSize);

  PointWindow() {
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0.0, 1.0);
    set_pose(T_b_c.data(), Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
    std::vector<Eigen::Vector3d> p_w;
    for (int k = 0; k < 30; ++k) p_w.emplace_back(-1.5 + 0.1 * k, 0.07 * (k % 7) - 0.2, 4.0 + 0.05 * (k % 5));
    for (int k = 0; k < 4; ++k) {
      poses.emplace_back(kPoseSize);
      set_pose(poses.back().data(), Eigen::Vector3d(0.2 * k + (k > 0 ? 0.01 * noise(rng) : 0.0), 0.0, 0.0),
               Eigen::Quaterniond::Identity());
      speed_biases.emplace_back(9, 0.0);
    }
    for (const Eigen::Vector3d& p : p_w) points.push_back({p.x() + 0.05 * noise(rng), p.y(), p.z() + 0.1 * noise(rng)});
    observations = p_w;
  }
  std::vector<Eigen::Vector3d> observations;  ///< true points

  ceres::Solver::Summary solve(bool ordered) {
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    PoseManifold manifold;
    for (auto& x : poses) problem.AddParameterBlock(x.data(), kPoseSize, &manifold);
    problem.AddParameterBlock(T_b_c.data(), kPoseSize, &manifold);
    problem.SetParameterBlockConstant(T_b_c.data());
    problem.SetParameterBlockConstant(poses[0].data());
    std::vector<double*> landmarks;
    for (size_t j = 0; j < points.size(); ++j) {
      landmarks.push_back(points[j].data());
      for (size_t k = 0; k < poses.size(); ++k) {
        // Seen from the true pose (0.2 k, 0, 0), not the perturbed start.
        const Eigen::Vector3d p_c = observations[j] - Eigen::Vector3d(0.2 * static_cast<double>(k), 0.0, 0.0);
        problem.AddResidualBlock(new PointFactor(camera, camera->project(p_c), 1.0), nullptr, poses[k].data(),
                                 T_b_c.data(), points[j].data());
      }
    }
    for (auto& sb : speed_biases) problem.AddResidualBlock(new UnaryPrior, nullptr, sb.data());
    SolverSettings settings;
    settings.max_iterations = 20;
    settings.max_time_seconds = 10.0;
    ceres::Solver::Options options = make_solver_options(settings);
    if (ordered) eliminate_first(problem, landmarks, options);
    std::string why;
    REQUIRE(options.IsValid(&why));
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    return summary;
  }
};

}  // namespace

TEST_CASE("eliminate_first: the Schur solver eliminates exactly the landmarks, with the fixed-size eliminator") {
  PointWindow automatic, ordered;
  const ceres::Solver::Summary a = automatic.solve(false);
  const ceres::Solver::Summary o = ordered.solve(true);
  std::printf("eliminate_first: Schur structure, Ceres's own ordering %s, landmarks first %s; final cost %.3e, %.3e\n",
              a.schur_structure_used.c_str(), o.schur_structure_used.c_str(), a.final_cost, o.final_cost);
  // Rows of 2 (pixel residuals), eliminated blocks of 3 (points), kept
  // blocks of 6 (pose tangents): one of Ceres's compiled specializations.
  CHECK(o.schur_structure_used == "2,3,6");
  CHECK(o.num_parameter_blocks_reduced == 3 + 30 + 4);
  REQUIRE(o.IsSolutionUsable());
  // The same problem, so the same minimum.
  CHECK(o.final_cost < 1e-10);
  CHECK(o.final_cost == doctest::Approx(a.final_cost).epsilon(1e-6).scale(1e-9));
  for (size_t j = 0; j < ordered.points.size(); ++j) {
    for (int i = 0; i < 3; ++i) CHECK(ordered.points[j][i] == doctest::Approx(automatic.points[j][i]).epsilon(1e-6));
  }
}

TEST_CASE("eliminate_first: without landmarks it leaves the ordering to Ceres") {
  ceres::Problem problem;
  double x[9] = {};
  problem.AddResidualBlock(new UnaryPrior, nullptr, x);
  ceres::Solver::Options options = make_solver_options(SolverSettings{});
  eliminate_first(problem, {}, options);
  CHECK(options.linear_solver_ordering == nullptr);
}
