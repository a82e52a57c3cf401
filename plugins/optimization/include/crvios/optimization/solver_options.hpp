// Mapping from the back-end parameters to ceres::Solver::Options.
//
// backend.max_iterations (CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, the paper's
// Lambda) bounds the trust-region iterations (max_num_iterations); the time
// cap bounds the wall time of one Solve (max_solver_time_in_seconds), which
// is what keeps a frame's back-end inside its budget when the iterations are
// slow. Ceres checks the time between iterations, so one iteration may run
// past the cap.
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

struct SolverSettings {
  int max_iterations = 8;        ///< backend.max_iterations, >= 1
  double max_time_seconds = 0.04;  ///< > 0, finite
  LinearSolver linear_solver = LinearSolver::DenseSchur;
};

/// Throws std::invalid_argument (naming the value) on max_iterations < 1, a
/// non-positive or non-finite time cap, or an unavailable sparse backend.
ceres::Solver::Options make_solver_options(const SolverSettings& settings);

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
