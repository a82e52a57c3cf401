#include "crvios/optimization/solver_options.hpp"

#include <ceres/types.h>

#include <ceres/iteration_callback.h>
#include <ceres/ordered_groups.h>

#include <crvios/core/time/cpu_clock.hpp>

#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <unordered_set>

namespace crvios::optimization {

ceres::Solver::Options make_solver_options(const SolverSettings& settings) {
  if (settings.max_iterations < 1) {
    throw std::invalid_argument("make_solver_options: max_iterations must be >= 1, got " +
                                std::to_string(settings.max_iterations));
  }
  if (!std::isfinite(settings.max_time_seconds) || settings.max_time_seconds <= 0.0) {
    throw std::invalid_argument("make_solver_options: max_time_seconds must be finite and > 0, got " +
                                std::to_string(settings.max_time_seconds));
  }
  ceres::Solver::Options options;
  options.max_num_iterations = settings.max_iterations;
  options.max_solver_time_in_seconds = settings.time_cap == TimeCap::ThreadCpu
                                           ? settings.max_time_seconds * kWallBackstopFactor
                                           : settings.max_time_seconds;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::DOGLEG;
  options.num_threads = 1;
  options.minimizer_progress_to_stdout = false;
  options.logging_type = ceres::SILENT;
  switch (settings.linear_solver) {
    case LinearSolver::DenseSchur:
      options.linear_solver_type = ceres::DENSE_SCHUR;
      break;
    case LinearSolver::SparseNormalCholesky:
      options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
        options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
      } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
        options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
      } else {
        throw std::invalid_argument("make_solver_options: this Ceres has no sparse linear algebra library");
      }
      break;
  }
  return options;
}

namespace {

/// Ends the solve once the calling thread's CPU time since construction
/// reaches the budget. Ceres calls it at the end of every iteration
/// (iteration 0 included, after the initial evaluation) on the solving thread.
class ThreadCpuDeadline final : public ceres::IterationCallback {
 public:
  explicit ThreadCpuDeadline(double budget_seconds)
      : deadline_ns_(core::thread_cpu_ns() + static_cast<int64_t>(budget_seconds * 1e9)) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& /*summary*/) override {
    return core::thread_cpu_ns() >= deadline_ns_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  int64_t deadline_ns_;
};

}  // namespace

void solve(const SolverSettings& settings, ceres::Solver::Options options, ceres::Problem* problem,
           ceres::Solver::Summary* summary) {
  if (settings.time_cap == TimeCap::Wall) {
    ceres::Solve(options, problem, summary);
    return;
  }
  ThreadCpuDeadline deadline(settings.max_time_seconds);
  options.callbacks.push_back(&deadline);
  ceres::Solve(options, problem, summary);
}

void eliminate_first(const ceres::Problem& problem, const std::vector<double*>& landmarks,
                     ceres::Solver::Options& options) {
  if (landmarks.empty()) return;
  const std::unordered_set<const double*> eliminated(landmarks.begin(), landmarks.end());
  std::vector<double*> blocks;
  problem.GetParameterBlocks(&blocks);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double* b : blocks) ordering->AddElementToGroup(b, eliminated.count(b) != 0 ? 0 : 1);
  options.linear_solver_ordering = std::move(ordering);
}

}  // namespace crvios::optimization
