// The dynamic initializer: the window, steps 2, 4 and 5 and the result
// (dynamic_init.hpp; steps 1 and 3 are in stereo_window_poses.cpp and
// known_scale_alignment.cpp).
#include "crvios/optimization/dynamic_init.hpp"

#include "crvios/optimization/gyro_bias_alignment.hpp"
#include "crvios/optimization/imu_factor.hpp"
#include "crvios/optimization/marginalization.hpp"
#include "crvios/optimization/pose_manifold.hpp"
#include "crvios/optimization/reprojection_factors.hpp"
#include "crvios/optimization/state_blocks.hpp"

#include <crvios/core/camera/camera_model.hpp>
#include <crvios/core/geometry/so3.hpp>

#include <ceres/covariance.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace crvios::optimization {

namespace {

using Matrix15 = Eigen::Matrix<double, 15, 15>;

std::string fmt(const char* what, double value, const char* bound_text, double bound) {
  std::ostringstream s;
  s << what << " " << value << " " << bound_text << " " << bound;
  return s.str();
}

/// The parameter blocks and residuals of the adjustment (step 4).
struct Adjustment {
  std::vector<std::array<double, 7>> pose;
  std::vector<std::array<double, 9>> speed_bias;
  std::map<uint64_t, std::array<double, 3>> point;
  std::array<std::array<double, 7>, 2> T_i_c{};
  std::vector<ceres::ResidualBlockId> reprojection, imu;
};

/// A linear prior r = J0 (x [-] x0) on one block (MarginalizationPrior).
std::unique_ptr<MarginalizationPrior> linear_prior(double* block, int size, int tangent, bool pose, Eigen::MatrixXd J0) {
  std::vector<MarginalizationPrior::Block> blocks{{block, size, tangent, pose, std::vector<double>(block, block + size)}};
  const Eigen::Index rows = J0.rows();
  return std::make_unique<MarginalizationPrior>(std::move(blocks), std::move(J0), Eigen::VectorXd::Zero(rows));
}

}  // namespace

DynamicInitializer::DynamicInitializer(DynamicInitOptions options, const Eigen::Isometry3d& T_i_c0,
                                       const Eigen::Isometry3d& T_i_c1)
    : options_(options), T_i_c0_(T_i_c0), T_i_c1_(T_i_c1) {
  if (!(options_.window_s > 0.0) || options_.min_frames < 3 || options_.max_frames < options_.min_frames ||
      options_.min_points < 6 || !(options_.focal_px > 0.0) || !(options_.sigma_px > 0.0) || !(options_.gravity > 0.0))
    throw std::invalid_argument(
        "dynamic initializer: window_s and gravity must be > 0, min_frames >= 3, max_frames >= min_frames, "
        "min_points >= 6, focal_px and sigma_px > 0");
  // Throws on non-positive densities, naming them.
  ImuPreintegration check(options_.noise, ImuBias{});
}

void DynamicInitializer::add_imu(const common::ImuMeasurement& m) {
  if (!imu_.empty() && m.t_ns <= imu_.back().t_ns) return;
  imu_.push_back(m);
}

void DynamicInitializer::clear() {
  frames_.clear();
  imu_.clear();
}

std::optional<DynamicInitResult> DynamicInitializer::add_frame(int64_t t_ns, const std::vector<StereoFeature>& features) {
  // A frame a little after the newest sample (its stamp between two
  // samples, the next not here yet) is taken with that sample held to it.
  constexpr int64_t kMaxHoldNs = 20'000'000;
  if (imu_.empty() || t_ns < imu_.front().t_ns || t_ns > imu_.back().t_ns + kMaxHoldNs) return std::nullopt;
  if (!frames_.empty() && t_ns <= frames_.back().t_ns) return std::nullopt;
  frames_.push_back({t_ns, features});
  const int64_t window_ns = static_cast<int64_t>(options_.window_s * 1e9);
  while (frames_.size() > 1 && (frames_.front().t_ns < t_ns - window_ns ||
                                static_cast<int>(frames_.size()) > options_.max_frames))
    frames_.pop_front();
  // IMU older than the window (but the sample before it) is not needed again.
  const auto cut = std::lower_bound(imu_.begin(), imu_.end(), frames_.front().t_ns,
                                    [](const common::ImuMeasurement& m, int64_t t) { return m.t_ns < t; });
  if (cut != imu_.begin()) imu_.erase(imu_.begin(), std::prev(cut));
  const double span = 1e-9 * static_cast<double>(t_ns - frames_.front().t_ns);
  if (static_cast<int>(frames_.size()) < options_.min_frames || span < 0.9 * options_.window_s) return std::nullopt;
  ++attempts_;
  std::string reason;
  std::vector<common::ImuMeasurement> samples = imu_;
  if (samples.back().t_ns < t_ns) {
    common::ImuMeasurement held = samples.back();
    held.t_ns = t_ns;
    samples.push_back(held);
  }
  std::optional<DynamicInitResult> result = attempt(samples, reason);
  last_rejection_ = result ? "" : reason;
  return result;
}

std::optional<DynamicInitResult> DynamicInitializer::attempt(const std::vector<common::ImuMeasurement>& imu,
                                                            std::string& reason) const {
  const std::vector<WindowFrame> frames(frames_.begin(), frames_.end());
  const size_t n = frames.size();
  const Eigen::Isometry3d T_c1_c0 = T_i_c1_.inverse() * T_i_c0_;
  const Eigen::Isometry3d T_c0_i = T_i_c0_.inverse();

  // 1. Metric poses.
  const std::optional<WindowPoses> poses = stereo_window_poses(frames, T_c1_c0, options_, reason);
  if (!poses) return std::nullopt;
  std::vector<Eigen::Matrix3d> R_r_b(n);
  std::vector<Eigen::Vector3d> p_r_b(n);
  double reach_m = 0.0;
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Isometry3d T_r_b = poses->T_r_c0[k] * T_c0_i;
    R_r_b[k] = T_r_b.linear();
    p_r_b[k] = T_r_b.translation();
    reach_m = std::max(reach_m, (p_r_b[k] - p_r_b[0]).norm());
  }
  if (reach_m < options_.min_translation_m) {
    reason = fmt("too little motion: the IMU moved", reach_m, "m from its first position, below", options_.min_translation_m);
    return std::nullopt;
  }

  // 2. Gyro bias.
  std::vector<std::shared_ptr<ImuPreintegration>> pre(n);
  try {
    for (size_t k = 1; k < n; ++k) {
      pre[k] = std::make_shared<ImuPreintegration>(
          preintegrate(imu, frames[k - 1].t_ns, frames[k].t_ns, options_.noise, ImuBias{}));
      if (pre[k]->step_count() < 2) {
        reason = "fewer than two IMU samples between two frames";
        return std::nullopt;
      }
    }
  } catch (const std::invalid_argument& e) {
    reason = std::string("IMU does not cover the window: ") + e.what();
    return std::nullopt;
  }
  // Over the intervals from the first frame (repropagated at the estimate,
  // they serve the alignment next); the frame-to-frame ones are
  // repropagated at it for the adjustment.
  std::vector<std::unique_ptr<ImuPreintegration>> long_pre(n);
  std::vector<ImuPreintegration*> from_first(n, nullptr);
  for (size_t k = 1; k < n; ++k) {
    long_pre[k] = std::make_unique<ImuPreintegration>(preintegrate(imu, frames[0].t_ns, frames[k].t_ns, options_.noise, ImuBias{}));
    from_first[k] = long_pre[k].get();
  }
  const std::optional<Eigen::Vector3d> b_g = estimate_gyro_bias(R_r_b, from_first, reason, Links::FromFirst);
  if (!b_g) return std::nullopt;
  if (b_g->norm() > options_.max_gyro_bias) {
    reason = fmt("gyro bias from the rotations", b_g->norm(), "rad/s, above", options_.max_gyro_bias);
    return std::nullopt;
  }
  ImuBias at_b_g;
  at_b_g.gyro = *b_g;
  for (size_t k = 1; k < n; ++k) pre[k]->repropagate(at_b_g);

  // 3. Velocities and gravity.
  const std::optional<KnownScaleAlignment> aligned = align_known_scale(R_r_b, p_r_b, from_first, reason);
  if (!aligned) return std::nullopt;
  const double gravity_error = std::abs(aligned->g_r.norm() - options_.gravity);
  if (!(gravity_error <= options_.max_gravity_error)) {
    reason = fmt("gravity magnitude off: |g| error", gravity_error, "m/s^2, above", options_.max_gravity_error);
    return std::nullopt;
  }

  // 4. Bundle adjustment in the gravity-aligned frame w (yaw as r's).
  const Eigen::Matrix3d R_w_r = core::gravity_aligned_rotation(-aligned->g_r).toRotationMatrix();
  const Eigen::Vector3d g_w(0.0, 0.0, -options_.gravity);
  Adjustment a;
  a.pose.resize(n);
  a.speed_bias.resize(n);
  for (size_t k = 0; k < n; ++k) {
    common::NavState s;
    s.q_w_i = Eigen::Quaterniond(R_w_r * R_r_b[k]);
    s.p_w_i = R_w_r * p_r_b[k];
    s.v_w_i = R_w_r * aligned->v_r_b[k];
    s.b_g = *b_g;
    nav_state_to_blocks(s, a.pose[k].data(), a.speed_bias[k].data());
  }
  set_pose(a.T_i_c[0].data(), T_i_c0_.translation(), Eigen::Quaterniond(T_i_c0_.linear()));
  set_pose(a.T_i_c[1].data(), T_i_c1_.translation(), Eigen::Quaterniond(T_i_c1_.linear()));

  // The points of the longest tracks (at least two frames).
  std::map<uint64_t, int> seen;
  for (const WindowFrame& f : frames)
    for (const StereoFeature& o : f.features)
      if (poses->points_r.count(o.id)) ++seen[o.id];
  std::vector<std::pair<int, uint64_t>> ranked;
  for (const auto& [id, count] : seen)
    if (count >= 2) ranked.emplace_back(-count, id);
  std::sort(ranked.begin(), ranked.end());
  if (static_cast<int>(ranked.size()) > options_.max_points) ranked.resize(static_cast<size_t>(options_.max_points));
  if (static_cast<int>(ranked.size()) < options_.min_points) {
    reason = fmt("too few points tracked over two frames:", static_cast<double>(ranked.size()), "below",
                 options_.min_points);
    return std::nullopt;
  }
  for (const auto& [count, id] : ranked) {
    const Eigen::Vector3d p_w = R_w_r * poses->points_r.at(id);
    a.point[id] = {p_w.x(), p_w.y(), p_w.z()};
  }

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  PoseManifold manifold;
  ceres::Problem problem(problem_options);
  for (size_t k = 0; k < n; ++k) {
    problem.AddParameterBlock(a.pose[k].data(), 7, &manifold);
    problem.AddParameterBlock(a.speed_bias[k].data(), 9);
  }
  for (int c = 0; c < 2; ++c) {
    problem.AddParameterBlock(a.T_i_c[static_cast<size_t>(c)].data(), 7, &manifold);
    problem.SetParameterBlockConstant(a.T_i_c[static_cast<size_t>(c)].data());
  }
  // Observations on the normalized plane, as pixels of an ideal pinhole.
  const auto camera = std::make_shared<const core::CameraModel>(1, 1, options_.focal_px, options_.focal_px, 0.0, 0.0,
                                                                core::DistortionModel::None, std::vector<double>{});
  ceres::HuberLoss* huber = new ceres::HuberLoss(2.0);  // whitened units; owned by the problem
  for (size_t k = 0; k < n; ++k)
    for (const StereoFeature& o : frames[k].features) {
      const auto it = a.point.find(o.id);
      if (it == a.point.end()) continue;
      a.reprojection.push_back(problem.AddResidualBlock(
          new PointFactor(camera, options_.focal_px * o.n0, options_.sigma_px), huber, a.pose[k].data(),
          a.T_i_c[0].data(), it->second.data()));
      if (o.stereo && o.n1.allFinite())
        a.reprojection.push_back(problem.AddResidualBlock(
            new PointFactor(camera, options_.focal_px * o.n1, options_.sigma_px), huber, a.pose[k].data(),
            a.T_i_c[1].data(), it->second.data()));
    }
  for (size_t k = 1; k < n; ++k)
    a.imu.push_back(problem.AddResidualBlock(new ImuFactor(pre[k], g_w), nullptr, a.pose[k - 1].data(),
                                             a.speed_bias[k - 1].data(), a.pose[k].data(), a.speed_bias[k].data()));
  {
    // Bias prior on the first state (the IMU factors carry it along).
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 9);
    J.block<3, 3>(0, 3) = Eigen::Matrix3d::Identity() / options_.gyro_bias_prior_std;
    J.block<3, 3>(3, 6) = Eigen::Matrix3d::Identity() / options_.accel_bias_prior_std;
    problem.AddResidualBlock(linear_prior(a.speed_bias[0].data(), 9, 9, false, std::move(J)).release(), nullptr,
                             a.speed_bias[0].data());
    // Gauge: the newest position and yaw (world-frame z of the rotation
    // error R dtheta), held well below anything the window resolves.
    constexpr double kGaugeSigma = 1e-4;
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(4, 6);
    G.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() / kGaugeSigma;
    const Eigen::Matrix3d R_w_bn = pose_rotation(a.pose[n - 1].data()).toRotationMatrix();
    G.block<1, 3>(3, 3) = R_w_bn.row(2) / kGaugeSigma;
    problem.AddResidualBlock(linear_prior(a.pose[n - 1].data(), 7, 6, true, std::move(G)).release(), nullptr,
                             a.pose[n - 1].data());
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.max_num_iterations = options_.max_iterations;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    reason = "bundle adjustment failed: " + summary.message;
    return std::nullopt;
  }

  // 5. Gates.
  double sq_px = 0.0;
  int inliers = 0;
  for (ceres::ResidualBlockId id : a.reprojection) {
    double r[2];
    if (!problem.EvaluateResidualBlock(id, /*apply_loss_function=*/false, nullptr, r, nullptr)) continue;
    const double e2 = r[0] * r[0] + r[1] * r[1];
    if (e2 > 9.0 * 2.0) continue;  // beyond 3 sigma per axis
    ++inliers;
    sq_px += e2 * options_.sigma_px * options_.sigma_px;
  }
  const double inlier_share = a.reprojection.empty() ? 0.0 : static_cast<double>(inliers) / static_cast<double>(a.reprojection.size());
  const double rms_px = inliers > 0 ? std::sqrt(sq_px / (2.0 * inliers)) : 0.0;
  if (inlier_share < options_.min_inlier_share) {
    reason = fmt("reprojection inlier share", inlier_share, "below", options_.min_inlier_share);
    return std::nullopt;
  }
  if (rms_px > options_.max_reprojection_rms_px) {
    reason = fmt("reprojection RMS", rms_px, "px, above", options_.max_reprojection_rms_px);
    return std::nullopt;
  }
  double imu_chi2 = 0.0;
  for (ceres::ResidualBlockId id : a.imu) {
    double r[15];
    problem.EvaluateResidualBlock(id, false, nullptr, r, nullptr);
    imu_chi2 += Eigen::Map<const Eigen::Matrix<double, 15, 1>>(r).squaredNorm();
  }
  imu_chi2 /= static_cast<double>(a.imu.size());
  if (!(imu_chi2 <= options_.max_imu_chi2)) {
    reason = fmt("IMU residual: mean chi-square", imu_chi2, "per factor, above", options_.max_imu_chi2);
    return std::nullopt;
  }
  // The motion gate again on the adjusted positions: the PnP poses of a rig
  // at rest jitter by centimetres with noisy far points, these do not.
  double adjusted_reach_m = 0.0;
  for (size_t k = 1; k < n; ++k)
    adjusted_reach_m = std::max(adjusted_reach_m, (pose_position(a.pose[k].data()) - pose_position(a.pose[0].data())).norm());
  if (adjusted_reach_m < options_.min_translation_m) {
    reason = fmt("too little motion: after the adjustment the IMU moved", adjusted_reach_m, "m from its first position, below",
                 options_.min_translation_m);
    return std::nullopt;
  }
  const common::NavState newest = nav_state_from_blocks(frames[n - 1].t_ns, a.pose[n - 1].data(), a.speed_bias[n - 1].data());
  if (!newest.q_w_i.coeffs().allFinite() || !newest.v_w_i.allFinite() || !newest.b_g.allFinite() ||
      !newest.b_a.allFinite()) {
    reason = "non-finite state after the bundle adjustment";
    return std::nullopt;
  }
  if (newest.b_g.norm() > options_.max_gyro_bias || newest.b_a.norm() > options_.max_accel_bias) {
    reason = fmt("implausible biases: |b_g|", newest.b_g.norm(), "rad/s, |b_a|", newest.b_a.norm());
    return std::nullopt;
  }

  // The marginal covariance of the newest state, in the tangent of its
  // blocks: [dp (w), dtheta (body)] and [dv, db_g, db_a].
  Matrix15 P_tangent = Matrix15::Zero();
  bool have_covariance = false;
  {
    ceres::Covariance::Options covariance_options;
    covariance_options.num_threads = 1;
    ceres::Covariance covariance(covariance_options);
    const double* pose_n = a.pose[n - 1].data();
    const double* sb_n = a.speed_bias[n - 1].data();
    const std::vector<std::pair<const double*, const double*>> pairs{{pose_n, pose_n}, {pose_n, sb_n}, {sb_n, sb_n}};
    if (covariance.Compute(pairs, &problem)) {
      Eigen::Matrix<double, 15, 15, Eigen::RowMajor> C;
      have_covariance = covariance.GetCovarianceMatrixInTangentSpace({pose_n, sb_n}, C.data());
      P_tangent = C;
    }
  }

  // Into the output frame: origin at the newest IMU, the static
  // initializer's yaw convention for its up direction.
  const Eigen::Matrix3d R_w_bn = newest.q_w_i.toRotationMatrix();
  const Eigen::Matrix3d R_o_bn = core::gravity_aligned_rotation(R_w_bn.transpose() * Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d R_o_w = R_o_bn * R_w_bn.transpose();
  DynamicInitResult out;
  out.state = newest;
  out.state.q_w_i = Eigen::Quaterniond(R_o_bn).normalized();
  out.state.p_w_i.setZero();
  out.state.v_w_i = R_o_w * newest.v_w_i;
  out.frames = static_cast<int>(n);
  out.points = static_cast<int>(a.point.size());
  out.window_s = 1e-9 * static_cast<double>(frames[n - 1].t_ns - frames[0].t_ns);
  out.gravity_error = gravity_error;
  out.reprojection_rms_px = rms_px;
  out.imu_chi2 = imu_chi2;

  // Reorder to [dtheta, dp, dv, db_g, db_a], drop position and yaw (they
  // define the output frame), rotate the velocity into it.
  Matrix15 reorder = Matrix15::Zero();
  reorder.block<3, 3>(0, 3) = Eigen::Matrix3d::Identity();
  reorder.block<3, 3>(3, 0) = Eigen::Matrix3d::Identity();
  reorder.block<9, 9>(6, 6) = Eigen::Matrix<double, 9, 9>::Identity();
  const Eigen::Matrix3d level = Eigen::Vector3d(1.0, 1.0, 0.0).asDiagonal();
  const Eigen::Matrix3d tilt_only = R_o_bn.transpose() * level * R_o_bn;
  Matrix15 J = Matrix15::Zero();
  J.block<3, 3>(0, 0) = tilt_only;
  J.block<3, 3>(6, 6) = R_o_w;
  J.block<6, 6>(9, 9) = Eigen::Matrix<double, 6, 6>::Identity();
  Matrix15 P = Matrix15::Zero();
  if (have_covariance && P_tangent.allFinite()) {
    const Matrix15 P_ordered = reorder * P_tangent * reorder.transpose();
    P = options_.covariance_inflation * options_.covariance_inflation * (J * P_ordered * J.transpose());
  }
  P.block<3, 3>(0, 0) += options_.min_tilt_std * options_.min_tilt_std * tilt_only;
  P.block<3, 3>(6, 6) += options_.min_velocity_std * options_.min_velocity_std * Eigen::Matrix3d::Identity();
  P.block<3, 3>(9, 9) += options_.min_gyro_bias_std * options_.min_gyro_bias_std * Eigen::Matrix3d::Identity();
  P.block<3, 3>(12, 12) += options_.min_accel_bias_std * options_.min_accel_bias_std * Eigen::Matrix3d::Identity();
  out.covariance = 0.5 * (P + P.transpose());

  const int64_t t = frames[n - 1].t_ns;
  const auto after = std::lower_bound(imu.begin(), imu.end(), t,
                                      [](const common::ImuMeasurement& m, int64_t tt) { return m.t_ns < tt; });
  if (after == imu.end()) {
    out.imu_at_state = imu.back();
  } else if (after == imu.begin() || after->t_ns == t) {
    out.imu_at_state = *after;
  } else {
    out.imu_at_state = common::interpolate(*std::prev(after), *after, t);
  }
  out.imu_at_state.t_ns = t;
  return out;
}

}  // namespace crvios::optimization
