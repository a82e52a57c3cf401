#include <crvios/optimization/solver_options.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>

using namespace crvios::optimization;

TEST_CASE("solver options follow backend.max_iterations and the time cap") {
  SolverSettings settings;
  settings.max_iterations = 8;
  settings.max_time_seconds = 0.035;
  const ceres::Solver::Options dense = make_solver_options(settings);
  CHECK(dense.max_num_iterations == 8);
  CHECK(dense.max_solver_time_in_seconds == doctest::Approx(0.035));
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
