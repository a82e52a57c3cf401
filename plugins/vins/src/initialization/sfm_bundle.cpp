// Bundle adjustment of the SfM on normalized coordinates: a camera is a
// unit quaternion q_c_c0 (Eigen's x, y, z, w storage, on
// ceres::EigenQuaternionManifold) and a translation t_c_c0, a point is p_c0.
#include "sfm.hpp"

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <cmath>

namespace crvios::vins::init {

namespace {

// Huber threshold: quadratic within 1 px at f = 460, so that a stray
// mismatch of the front-end pulls linearly, not quadratically.
constexpr double kHuberScale = 1.0 / 460.0;

struct NormalizedReprojection {
  explicit NormalizedReprojection(const Eigen::Vector2d& n) : n_(n) {}

  template <typename T>
  bool operator()(const T* q_c_c0, const T* t_c_c0, const T* p_c0, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_c_c0);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(t_c_c0), p(p_c0);
    const Eigen::Matrix<T, 3, 1> p_c = q * p + t;
    // Behind the camera the projection is meaningless: reject the step.
    if (!(p_c.z() > T(1e-9))) return false;
    residual[0] = p_c.x() / p_c.z() - T(n_.x());
    residual[1] = p_c.y() / p_c.z() - T(n_.y());
    return true;
  }

 private:
  Eigen::Vector2d n_;
};

double squared_error(const CameraFromC0& camera, const Eigen::Vector3d& p_c0, const Eigen::Vector2d& n, bool* in_front) {
  const Eigen::Vector3d p_c = camera.R_c_c0 * p_c0 + camera.t_c_c0;
  *in_front = p_c.z() > 0.0;
  return (p_c.head<2>() / p_c.z() - n).squaredNorm();
}

}  // namespace

std::optional<double> bundle_adjust(const std::vector<const FrameFeatures*>& frames, std::size_t reference,
                                    std::vector<CameraFromC0>& cameras, std::map<uint64_t, Eigen::Vector3d>& p_c0,
                                    int max_iterations) {
  const std::size_t count = frames.size(), newest = count - 1;
  std::vector<Eigen::Quaterniond> q(count);
  std::vector<Eigen::Vector3d> t(count);
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::EigenQuaternionManifold quaternion_manifold;
  ceres::HuberLoss loss(kHuberScale);
  // Declared after what it borrows, so that it is destroyed first.
  ceres::Problem problem(problem_options);
  for (std::size_t k = 0; k < count; ++k) {
    q[k] = Eigen::Quaterniond(cameras[k].R_c_c0).normalized();
    t[k] = cameras[k].t_c_c0;
    problem.AddParameterBlock(q[k].coeffs().data(), 4, &quaternion_manifold);
    problem.AddParameterBlock(t[k].data(), 3);
  }
  for (auto& [id, p] : p_c0) {
    for (std::size_t k = 0; k < count; ++k) {
      const auto it = frames[k]->find(id);
      if (it == frames[k]->end()) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<NormalizedReprojection, 2, 4, 3, 3>(
                                   new NormalizedReprojection(it->second.n)),
                               &loss, q[k].coeffs().data(), t[k].data(), p.data());
    }
  }
  problem.SetParameterBlockConstant(q[reference].coeffs().data());
  problem.SetParameterBlockConstant(t[reference].data());
  // The scale is the one gauge direction left free: its gradient is zero
  // and Levenberg-Marquardt's damping keeps the steps off it; it is fixed
  // afterwards. (Holding t_cn_c0 constant instead, as VINS-Mono does, also
  // freezes the baseline's direction as seen from the newest camera at the
  // essential matrix's noisy estimate: two constraints too many, which left
  // the solution a few tenths of a degree off with any pixel noise.)

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  options.max_num_iterations = max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) return std::nullopt;

  // Back to the gauge |p_c0_cn| = |t_cn_c0| = 1.
  const double baseline = t[newest].norm();
  if (!(baseline > 1e-6)) return std::nullopt;
  for (std::size_t k = 0; k < count; ++k) {
    cameras[k].R_c_c0 = q[k].normalized().toRotationMatrix();
    cameras[k].t_c_c0 = t[k] / baseline;
  }
  for (auto& entry : p_c0) entry.second /= baseline;
  double sum = 0.0;
  std::size_t observations = 0;
  for (auto it = p_c0.begin(); it != p_c0.end();) {
    double point_sum = 0.0;
    std::size_t point_observations = 0;
    bool all_in_front = it->second.allFinite();
    for (std::size_t k = 0; k < count && all_in_front; ++k) {
      const auto obs = frames[k]->find(it->first);
      if (obs == frames[k]->end()) continue;
      point_sum += squared_error(cameras[k], it->second, obs->second.n, &all_in_front);
      ++point_observations;
    }
    if (!all_in_front) {
      it = p_c0.erase(it);
      continue;
    }
    sum += point_sum;
    observations += point_observations;
    ++it;
  }
  if (observations == 0) return std::nullopt;
  const double rms = std::sqrt(sum / static_cast<double>(observations));
  if (!std::isfinite(rms)) return std::nullopt;
  return rms;
}

}  // namespace crvios::vins::init
