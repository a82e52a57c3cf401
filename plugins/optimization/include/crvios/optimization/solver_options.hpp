// Mapping from the back-end parameters to ceres::Solver::Options.
//
// backend.max_iterations (CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, the paper's
// Lambda) bounds the trust-region iterations (max_num_iterations); the time
// cap bounds the time of one Solve, which is what keeps a frame's back-end
// inside its budget when the iterations are slow. The cap is checked between
// iterations, so one iteration may run past it.
//
// Time cap clock. Ceres's own cap (max_solver_time_in_seconds) is wall time,
// as VINS-Mono's 40 ms: on a loaded machine the thread is preempted, fewer
// iterations fit, and the estimate depends on what else ran (two runs of one
// profile on one input differed by up to 2.7x in ATE at 40 ms beside other
// jobs). The default, TimeCap::ThreadCpu, counts the solving thread's CPU
// time instead (an IterationCallback installed by solve()), which is the
// cost the resource monitor and the emulated boards account; the wall cap is
// then kept as a backstop at kWallBackstopFactor times the cap, so that a
// starved thread still returns. TimeCap::Wall is Ceres's behaviour.
//
// Linear solver:
//  - DenseSchur (default): for windows with landmark blocks (inverse depths
//    in vins, 3D points in okvis). Ceres eliminates the landmarks and solves
//    the reduced camera system densely; with W <= ~20 states of 15 tangent
//    dims that system is at most ~300 x 300, where dense Cholesky is fastest
//    and needs no sparse library.
//  - SparseNormalCholesky: for problems without landmarks to eliminate, or
//    with a long, banded state chain (pose graphs, long IMU windows), where
//    the normal equations are large and sparse. Needs a sparse backend
//    compiled into Ceres (SuiteSparse, or Eigen's); make_solver_options
//    throws std::invalid_argument if none is.
// Trust region: Dogleg (VINS-Mono's choice), whose steps reuse one
// factorization per iteration; single-threaded so that the CPU figures are
// those of one core, as the paper measures; no logging to stdout.
#pragma once

#include <ceres/problem.h>
#include <ceres/solver.h>

#include <vector>

namespace crvios::optimization {

enum class LinearSolver { DenseSchur, SparseNormalCholesky };

/// Which clock the time cap of one solve is measured on (see the top).
enum class TimeCap { ThreadCpu, Wall };

/// With TimeCap::ThreadCpu, the wall-time backstop as a multiple of the cap.
inline constexpr double kWallBackstopFactor = 10.0;

struct SolverSettings {
  int max_iterations = 8;        ///< backend.max_iterations, >= 1
  double max_time_seconds = 0.04;  ///< > 0, finite
  TimeCap time_cap = TimeCap::ThreadCpu;
  LinearSolver linear_solver = LinearSolver::DenseSchur;
};

/// Throws std::invalid_argument (naming the value) on max_iterations < 1, a
/// non-positive or non-finite time cap, or an unavailable sparse backend.
/// With TimeCap::ThreadCpu the options carry only the wall backstop: run
/// them through solve(), which adds the CPU-time cap.
ceres::Solver::Options make_solver_options(const SolverSettings& settings);

/// ceres::Solve(options, problem, summary) under the settings' time cap.
/// With TimeCap::ThreadCpu, the solve stops after the first iteration at
/// whose end the calling thread has spent max_time_seconds of CPU time since
/// this call (summary->termination_type USER_SUCCESS, the solution usable);
/// the options' own callbacks run first, and the options are not modified
/// (taken by value). Requires num_threads == 1 (as make_solver_options sets):
/// other threads' CPU time would not be counted. Preconditions: problem and
/// summary not null.
void solve(const SolverSettings& settings, ceres::Solver::Options options, ceres::Problem* problem,
           ceres::Solver::Summary* summary);

/// Makes the Schur solvers eliminate exactly `landmarks` (each a parameter
/// block of `problem`, all of one size) and keep every other block of the
/// problem in the reduced system. Without it Ceres picks the eliminated set
/// itself, a greedy independent set that also takes some speed-and-bias
/// blocks; blocks of mixed sizes then force its unspecialized (dynamic-size)
/// Schur eliminator, which is several times slower than the fixed-size one
/// for 2-row residuals on 3D points and 6-dim pose tangents. No effect when
/// `landmarks` is empty (then there is nothing to eliminate).
/// Call after the problem is complete; a block added later is in no group,
/// and Ceres rejects the ordering.
void eliminate_first(const ceres::Problem& problem, const std::vector<double*>& landmarks,
                     ceres::Solver::Options& options);

}  // namespace crvios::optimization
