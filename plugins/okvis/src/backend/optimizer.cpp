#include "window.hpp"

#include <crvios/optimization/imu_factor.hpp>
#include <crvios/optimization/reprojection_factors.hpp>
#include <crvios/optimization/solver_options.hpp>

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <algorithm>
#include <cmath>
#include <unordered_set>

namespace crvios::okvis::backend {

namespace {

optimization::PointFactor point_factor(Rig& rig, const Observation& o) {
  return optimization::PointFactor(rig.cam[o.cam], o.uv, o.sigma_px);
}

std::vector<double*> point_blocks(Rig& rig, const Observation& o, Landmark& lm) {
  return {o.frame->pose.data(), rig.T_i_c[o.cam].data(), lm.p_w.data()};
}

/// IMU factors of the window: between consecutive frames that both have a
/// speed-and-bias block and a link with at least two steps.
template <class Visit>
void for_each_imu_link(Window& w, Visit&& visit) {
  for (size_t k = 1; k < w.frames.size(); ++k) {
    Frame& a = *w.frames[k - 1];
    Frame& b = *w.frames[k];
    if (!a.has_speed_bias || !b.has_speed_bias || !b.imu_from_prev || b.imu_from_prev->step_count() < 2) continue;
    visit(a, b);
  }
}

}  // namespace

SolveResult solve_window(Window& w, Rig& rig, const SolveSettings& s) {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  optimization::PoseManifold manifold;
  ceres::CauchyLoss loss(s.cauchy_scale);
  for (auto& f : w.frames) {
    problem.AddParameterBlock(f->pose.data(), optimization::kPoseSize, &manifold);
    if (f->has_speed_bias) problem.AddParameterBlock(f->speed_bias.data(), optimization::kSpeedBiasSize);
  }
  for (auto& T : rig.T_i_c) {
    problem.AddParameterBlock(T.data(), optimization::kPoseSize, &manifold);
    if (!s.estimate_extrinsics) problem.SetParameterBlockConstant(T.data());
  }
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  for_each_imu_link(w, [&](Frame& a, Frame& b) {
    costs.push_back(std::make_unique<optimization::ImuFactor>(b.imu_from_prev, s.g_w));
    problem.AddResidualBlock(costs.back().get(), nullptr, a.pose.data(), a.speed_bias.data(), b.pose.data(),
                             b.speed_bias.data());
  });
  SolveResult out;
  std::vector<double*> points;
  for (auto& [id, lm] : w.landmarks) {
    if (!lm->active()) continue;
    ++out.landmarks;
    points.push_back(lm->p_w.data());
    for (const Observation& o : lm->observations) {
      costs.push_back(std::make_unique<optimization::PointFactor>(rig.cam[o.cam], o.uv, o.sigma_px));
      problem.AddResidualBlock(costs.back().get(), &loss, point_blocks(rig, o, *lm));
    }
  }
  for (Prior& p : w.priors) problem.AddResidualBlock(p.cost.get(), nullptr, p.blocks);

  optimization::SolverSettings settings;
  settings.max_iterations = s.max_iterations;
  settings.max_time_seconds = s.max_time_s;
  ceres::Solver::Options options = optimization::make_solver_options(settings);
  optimization::eliminate_first(problem, points, options);
  ceres::Solver::Summary summary;
  optimization::solve(settings, options, &problem, &summary);
  rig.sync();
  out.iterations = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
  out.usable = summary.IsSolutionUsable();
  return out;
}

int remove_outliers(Window& w, Rig& rig, double max_sigmas) {
  int removed = 0;
  const double limit2 = max_sigmas * max_sigmas;
  for (auto& [id, lm] : w.landmarks) {
    if (!lm->active()) continue;
    bool behind = false;
    for (size_t k = lm->observations.size(); k-- > 0;) {
      const Observation& o = lm->observations[k];
      const optimization::PointFactor cost = point_factor(rig, o);
      const std::vector<double*> blocks = point_blocks(rig, o, *lm);
      double r[2];
      if (!cost.Evaluate(blocks.data(), r, nullptr)) {
        behind = true;
        break;
      }
      if (r[0] * r[0] + r[1] * r[1] > limit2) {
        w.drop_observation(*lm, k);
        ++removed;
      }
    }
    if (behind) {
      removed += static_cast<int>(lm->observations.size());
      while (!lm->observations.empty()) w.drop_observation(*lm, lm->observations.size() - 1);
    }
  }
  w.erase_empty_landmarks();
  return removed;
}

void marginalize(Window& w, Rig& rig, const Departure& d, double cauchy_scale, const Eigen::Vector3d& g_w) {
  optimization::Marginalizer m;
  for (auto& f : w.frames) m.set_pose_block(f->pose.data());
  for (auto& T : rig.T_i_c) m.set_pose_block(T.data());
  std::unordered_set<const double*> gone;
  for (Frame* f : d.poses) gone.insert(f->pose.data());
  for (Frame* f : d.speed_biases) gone.insert(f->speed_bias.data());
  for (Landmark* lm : d.landmarks) gone.insert(lm->p_w.data());
  for (const double* b : gone) m.marginalize_block(const_cast<double*>(b));
  auto departs = [&](const std::vector<double*>& blocks) {
    return std::any_of(blocks.begin(), blocks.end(), [&](double* b) { return gone.count(b) != 0; });
  };

  int added = 0;
  for_each_imu_link(w, [&](Frame& a, Frame& b) {
    const std::vector<double*> blocks{a.pose.data(), a.speed_bias.data(), b.pose.data(), b.speed_bias.data()};
    if (!departs(blocks)) return;
    const optimization::ImuFactor cost(b.imu_from_prev, g_w);
    added += m.add_residual(cost, nullptr, blocks) ? 1 : 0;
  });
  ceres::CauchyLoss loss(cauchy_scale);
  for (Landmark* lm : d.landmarks) {
    for (const Observation& o : lm->observations) {
      const optimization::PointFactor cost = point_factor(rig, o);
      added += m.add_residual(cost, &loss, point_blocks(rig, o, *lm)) ? 1 : 0;
    }
  }
  std::vector<Prior> kept;
  for (Prior& p : w.priors) {
    if (departs(p.blocks)) {
      added += m.add_residual(*p.cost, nullptr, p.blocks) ? 1 : 0;
    } else {
      kept.push_back(std::move(p));
    }
  }
  w.priors = std::move(kept);
  if (added == 0) return;
  Prior out;
  out.cost = m.marginalize();
  if (!out.cost) return;
  out.blocks = out.cost->parameter_blocks();
  w.priors.push_back(std::move(out));
}

}  // namespace crvios::okvis::backend
