// One optimization of the window and the marginalization that follows it.
// The factors are built once per frame (build), solved (solve) and the
// same linearizations feed the marginalizer (marginalize_oldest /
// marginalize_second_newest), so that the prior is formed at the solved
// values with the residuals that were optimized.
#pragma once

#include "feature_tracks.hpp"
#include "window_state.hpp"

#include <crvios/core/camera/camera_model.hpp>
#include <crvios/optimization/marginalization.hpp>
#include <crvios/optimization/pose_manifold.hpp>

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <array>
#include <memory>
#include <vector>

namespace crvios::vins::backend {

/// The prior of the window and the blocks it is attached to now.
struct Prior {
  std::unique_ptr<optimization::MarginalizationPrior> cost;
  std::vector<double*> blocks;  ///< current addresses, in cost->parameter_blocks() order
  bool touches(const double* block) const;
};

struct ProblemSettings {
  double sigma_px = 1.5;
  double cauchy_scale = 1.0;
  Eigen::Vector3d g_w{0.0, 0.0, -9.81};
  int max_iterations = 8;
  double max_solver_time_s = 0.1;
  double max_depth = 100.0;
  /// The camera-IMU extrinsic is a free block (refined online, kept in the
  /// prior); false: held at its value.
  bool estimate_extrinsic = true;
  /// The camera-IMU time offset t_d is a free block: every reprojection
  /// factor is InverseDepthTdFactor, and t_d has a prior (mean, std, s)
  /// until the marginalization prior holds it; false: t_d is not in the
  /// problem (the slots' times carry the held value).
  bool estimate_time_offset = false;
  double time_offset_prior_s = 0.0;
  double time_offset_std_s = 0.02;
};

struct SolveResult {
  int iterations = 0;
  int features_used = 0;
  bool usable = false;  ///< Ceres reported a usable solution
  /// Observations left out because the point was not in front of their
  /// camera at the window's current estimate.
  int observations_behind = 0;
};

class WindowProblem {
 public:
  /// td_block: t_d in seconds (used when settings.estimate_time_offset).
  WindowProblem(const ProblemSettings& settings, std::shared_ptr<const core::CameraModel> camera,
                std::array<double, 7>& T_i_c_block, double& td_block);

  /// Factors of slots 0..count-1: IMU factors between consecutive slots
  /// that have an IMU link, and the reprojection factors of every track
  /// with a depth, at least two observations and an anchor at least two
  /// slots before the newest. An observation whose point is not in front
  /// of its camera at the current estimate is left out (counted in
  /// SolveResult::observations_behind); a track with none left gets no
  /// depth block.
  void build(std::vector<Slot>& slots, int count, FeatureTracks& tracks);

  /// Solves with the prior (if any); without a prior slot 0's pose is held
  /// fixed (the gauge; otherwise the prior fixes what is observable and the
  /// caller re-anchors yaw and position). With t_d estimated and a prior
  /// that does not hold it yet, t_d's own prior is added.
  SolveResult solve(std::vector<Slot>& slots, int count, Prior* prior);

  /// The prior after slot 0 leaves: its IMU factor, the reprojection factors
  /// of the tracks anchored in it and the old prior, with slot 0's states
  /// and those tracks' inverse depths marginalized; t_d's own prior, if
  /// this solve had it, moves into the new prior. Addresses are those
  /// before the slide; shift_prior_blocks maps them afterwards.
  Prior marginalize_oldest(std::vector<Slot>& slots, Prior* prior) const;
  /// The prior after slot `dropped` is removed (only the old prior's
  /// information about it is marginalized); the old prior unchanged when it
  /// does not involve that slot.
  Prior marginalize_second_newest(std::vector<Slot>& slots, int dropped, Prior prior) const;

 private:
  struct Residual {
    std::unique_ptr<ceres::CostFunction> cost;
    bool robust = false;
    std::vector<double*> blocks;
  };

  ProblemSettings settings_;
  std::shared_ptr<const core::CameraModel> camera_;
  std::array<double, 7>& T_i_c_block_;
  double& td_block_;
  std::unique_ptr<ceres::CostFunction> td_prior_;  ///< t_d's prior from the calibration
  bool td_prior_used_ = false;                     ///< in the last solve
  optimization::PoseManifold pose_manifold_;
  std::unique_ptr<ceres::LossFunction> loss_;
  std::vector<Residual> residuals_;
  std::vector<double*> depth_blocks_;
  int observations_behind_ = 0;
};

/// After the window slid one slot down (slots k >= first_moved took the
/// values of k + 1): the prior's blocks follow their values.
void shift_prior_blocks(Prior& prior, std::vector<Slot>& slots, int first_moved, int old_count);

}  // namespace crvios::vins::backend
