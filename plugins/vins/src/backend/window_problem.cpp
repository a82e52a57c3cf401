#include "window_problem.hpp"

#include <crvios/optimization/imu_factor.hpp>
#include <crvios/optimization/reprojection_factors.hpp>
#include <crvios/optimization/solver_options.hpp>

#include <ceres/problem.h>
#include <ceres/sized_cost_function.h>
#include <ceres/solver.h>

#include <algorithm>

namespace crvios::vins::backend {

namespace {

/// (x - mean) / std on one scalar block: t_d's prior from the calibration.
class ScalarPrior final : public ceres::SizedCostFunction<1, 1> {
 public:
  ScalarPrior(double mean, double std) : mean_(mean), inv_std_(1.0 / std) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    residuals[0] = inv_std_ * (parameters[0][0] - mean_);
    if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = inv_std_;
    return true;
  }

 private:
  double mean_, inv_std_;
};

}  // namespace

bool Prior::touches(const double* block) const {
  return cost && std::find(blocks.begin(), blocks.end(), block) != blocks.end();
}

WindowProblem::WindowProblem(const ProblemSettings& settings, std::shared_ptr<const core::CameraModel> camera,
                             std::array<double, 7>& T_i_c_block, double& td_block)
    : settings_(settings),
      camera_(std::move(camera)),
      T_i_c_block_(T_i_c_block),
      td_block_(td_block),
      td_prior_(std::make_unique<ScalarPrior>(settings.time_offset_prior_s, settings.time_offset_std_s)),
      loss_(std::make_unique<ceres::CauchyLoss>(settings.cauchy_scale)) {}

void WindowProblem::build(std::vector<Slot>& slots, int count, FeatureTracks& tracks) {
  residuals_.clear();
  depth_blocks_.clear();
  observations_behind_ = 0;
  for (int k = 1; k < count; ++k) {
    Slot& a = slots[static_cast<size_t>(k - 1)];
    Slot& b = slots[static_cast<size_t>(k)];
    // Two steps at least: the covariance of one step is singular.
    if (!b.imu || b.imu->step_count() < 2) continue;
    Residual r;
    r.cost = std::make_unique<optimization::ImuFactor>(b.imu, settings_.g_w);
    r.blocks = {a.pose.data(), a.speed_bias.data(), b.pose.data(), b.speed_bias.data()};
    residuals_.push_back(std::move(r));
  }
  const int newest = count - 1;
  for (auto& [id, track] : tracks.tracks()) {
    if (track.inverse_depth <= 0.0 || track.observations.size() < 2) continue;
    if (track.anchor > newest - 2 || track.inverse_depth < 1.0 / settings_.max_depth) continue;
    double* anchor_pose = slots[static_cast<size_t>(track.anchor)].pose.data();
    bool any = false;
    for (size_t k = 1; k < track.observations.size(); ++k) {
      Residual r;
      const FeaturePoint& a = track.observations[0];
      const FeaturePoint& t = track.observations[k];
      r.robust = true;
      r.blocks = {anchor_pose, slots[static_cast<size_t>(track.anchor) + k].pose.data(), T_i_c_block_.data(),
                  &track.inverse_depth};
      if (settings_.estimate_time_offset) {
        r.cost = std::make_unique<optimization::InverseDepthTdFactor>(
            camera_, a.n, optimization::ObservationTiming{a.n_velocity, a.td_s}, t.uv,
            optimization::ObservationTiming{t.uv_velocity, t.td_s}, settings_.sigma_px);
        r.blocks.push_back(&td_block_);
      } else {
        r.cost = std::make_unique<optimization::InverseDepthFactor>(camera_, a.n, t.uv, settings_.sigma_px);
      }
      // Ceres stops before its first iteration when any residual fails at
      // the initial point, so one point behind one camera of the window
      // (a newly added frame's predicted pose, an outlier depth) would
      // leave the whole window unsolved. Such an observation sits out this
      // solve and the marginalization after it.
      double unused[2];
      if (!r.cost->Evaluate(r.blocks.data(), unused, nullptr)) {
        ++observations_behind_;
        continue;
      }
      any = true;
      residuals_.push_back(std::move(r));
    }
    if (any) depth_blocks_.push_back(&track.inverse_depth);
  }
}

SolveResult WindowProblem::solve(std::vector<Slot>& slots, int count, Prior* prior) {
  ceres::Problem::Options problem_options;
  // Every cost function, loss and manifold outlives the problem (the same
  // factors feed the marginalization afterwards).
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (int k = 0; k < count; ++k) {
    Slot& s = slots[static_cast<size_t>(k)];
    problem.AddParameterBlock(s.pose.data(), optimization::kPoseSize, &pose_manifold_);
    problem.AddParameterBlock(s.speed_bias.data(), optimization::kSpeedBiasSize);
  }
  problem.AddParameterBlock(T_i_c_block_.data(), optimization::kPoseSize, &pose_manifold_);
  // Without a prior (right after initialization) the first window alone
  // does not pin the extrinsic well: it stays at the calibration until the
  // prior carries what earlier windows saw of it.
  if (!settings_.estimate_extrinsic || !(prior && prior->cost)) problem.SetParameterBlockConstant(T_i_c_block_.data());
  for (double* rho : depth_blocks_) problem.AddParameterBlock(rho, 1);
  td_prior_used_ = false;
  if (settings_.estimate_time_offset) {
    problem.AddParameterBlock(&td_block_, 1);
    td_prior_used_ = !(prior && prior->touches(&td_block_));
    if (td_prior_used_) problem.AddResidualBlock(td_prior_.get(), nullptr, &td_block_);
  }
  for (Residual& r : residuals_) problem.AddResidualBlock(r.cost.get(), r.robust ? loss_.get() : nullptr, r.blocks);
  if (prior && prior->cost) {
    problem.AddResidualBlock(prior->cost.get(), nullptr, prior->blocks);
  } else {
    problem.SetParameterBlockConstant(slots[0].pose.data());
  }

  optimization::SolverSettings settings;
  settings.max_iterations = settings_.max_iterations;
  settings.max_time_seconds = settings_.max_solver_time_s;
  const ceres::Solver::Options options = optimization::make_solver_options(settings);
  ceres::Solver::Summary summary;
  optimization::solve(settings, options, &problem, &summary);

  SolveResult out;
  out.iterations = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
  out.features_used = static_cast<int>(depth_blocks_.size());
  out.observations_behind = observations_behind_;
  out.usable = summary.IsSolutionUsable();
  return out;
}

Prior WindowProblem::marginalize_oldest(std::vector<Slot>& slots, Prior* prior) const {
  optimization::Marginalizer m;
  for (Slot& s : slots) m.set_pose_block(s.pose.data());
  m.set_pose_block(T_i_c_block_.data());
  double* pose0 = slots[0].pose.data();
  double* speed_bias0 = slots[0].speed_bias.data();
  m.marginalize_block(pose0);
  m.marginalize_block(speed_bias0);
  int added = 0;
  if (prior && prior->cost) {
    if (prior->touches(pose0) || prior->touches(speed_bias0)) {
      added += m.add_residual(*prior->cost, nullptr, prior->blocks) ? 1 : 0;
    }
  }
  for (const Residual& r : residuals_) {
    const bool on_oldest = std::find(r.blocks.begin(), r.blocks.end(), pose0) != r.blocks.end() ||
                           std::find(r.blocks.begin(), r.blocks.end(), speed_bias0) != r.blocks.end();
    if (!on_oldest) continue;
    // Reprojection factors touch slot 0 only through their anchor: the
    // inverse depth goes with it.
    if (r.robust) m.marginalize_block(r.blocks[3]);
    added += m.add_residual(*r.cost, r.robust ? loss_.get() : nullptr, r.blocks) ? 1 : 0;
  }
  Prior out;
  if (added == 0) return out;
  // t_d is kept (never marginalized); its calibration prior, in the problem
  // until now, goes into the new prior once and leaves the problem.
  if (td_prior_used_) m.add_kept_residual(*td_prior_, nullptr, {&td_block_});
  out.cost = m.marginalize();
  if (out.cost) out.blocks = out.cost->parameter_blocks();
  return out;
}

Prior WindowProblem::marginalize_second_newest(std::vector<Slot>& slots, int dropped, Prior prior) const {
  double* pose = slots[static_cast<size_t>(dropped)].pose.data();
  double* speed_bias = slots[static_cast<size_t>(dropped)].speed_bias.data();
  if (!prior.cost || !(prior.touches(pose) || prior.touches(speed_bias))) return prior;
  optimization::Marginalizer m;
  for (Slot& s : slots) m.set_pose_block(s.pose.data());
  m.set_pose_block(T_i_c_block_.data());
  if (prior.touches(pose)) m.marginalize_block(pose);
  if (prior.touches(speed_bias)) m.marginalize_block(speed_bias);
  Prior out;
  if (!m.add_residual(*prior.cost, nullptr, prior.blocks)) return out;
  out.cost = m.marginalize();
  if (out.cost) out.blocks = out.cost->parameter_blocks();
  return out;
}

void shift_prior_blocks(Prior& prior, std::vector<Slot>& slots, int first_moved, int old_count) {
  for (double*& block : prior.blocks) {
    for (int j = first_moved + 1; j < old_count; ++j) {
      Slot& from = slots[static_cast<size_t>(j)];
      Slot& to = slots[static_cast<size_t>(j - 1)];
      if (block == from.pose.data()) {
        block = to.pose.data();
        break;
      }
      if (block == from.speed_bias.data()) {
        block = to.speed_bias.data();
        break;
      }
    }
  }
}

}  // namespace crvios::vins::backend
