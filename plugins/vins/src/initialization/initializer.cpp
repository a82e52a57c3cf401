// initialize(): the checks of the call, the IMU excitation test, then SfM,
// gyro bias, linear alignment, and the result in the gravity-aligned world.
#include "alignment.hpp"
#include <crvios/optimization/gyro_bias_alignment.hpp>
#include "sfm.hpp"

#include <crvios/core/geometry/so3.hpp>
#include <crvios/vins/initialization/initializer.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace crvios::vins {

namespace {

void check_call(const std::vector<InitFrame>& frames, const Eigen::Isometry3d& T_i_c) {
  if (frames.size() < 3) {
    throw std::invalid_argument("vins initialize: needs at least 3 frames, got " + std::to_string(frames.size()));
  }
  for (std::size_t k = 1; k < frames.size(); ++k) {
    if (!frames[k].imu_from_previous) {
      throw std::invalid_argument("vins initialize: frame " + std::to_string(k) + " has no preintegration");
    }
  }
  if (!T_i_c.matrix().allFinite()) throw std::invalid_argument("vins initialize: T_i_c is not finite");
}

// Sample standard deviation of dv / dt over the window's intervals, m/s^2:
// near zero at rest or at constant velocity without rotation, where the
// scale and gravity are not separable. Negative if an interval is empty.
double accel_excitation(const std::vector<InitFrame>& frames) {
  std::vector<Eigen::Vector3d> a;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const optimization::ImuPreintegration& pre = *frames[k].imu_from_previous;
    if (!(pre.dt() > 0.0)) return -1.0;
    a.push_back(pre.delta().v / pre.dt());
    mean += a.back();
  }
  mean /= static_cast<double>(a.size());
  double sum = 0.0;
  for (const Eigen::Vector3d& a_k : a) sum += (a_k - mean).squaredNorm();
  return std::sqrt(sum / static_cast<double>(a.size() - 1));
}

// The world w: R_w_c0 takes the refined gravity to (0, 0, -g) with the
// yaw of frame 0's IMU zero (core::gravity_aligned_rotation of the specific
// force frame 0 would read at rest), and frame 0's IMU is at the origin.
InitResult to_world(const std::vector<InitFrame>& frames, const init::SfmSolution& sfm,
                    const std::vector<Eigen::Matrix3d>& R_c0_b, const Eigen::Vector3d& p_i_c,
                    const Eigen::Vector3d& b_g, const init::Alignment& alignment) {
  const double s = alignment.scale;
  const Eigen::Vector3d f_b0 = -(R_c0_b[0].transpose() * alignment.g_c0.normalized());
  const Eigen::Matrix3d R_w_c0 = core::gravity_aligned_rotation(f_b0).toRotationMatrix() * R_c0_b[0].transpose();
  const auto p_c0_b = [&](std::size_t k) -> Eigen::Vector3d { return s * sfm.p_c0_c[k] - R_c0_b[k] * p_i_c; };
  const Eigen::Vector3d p_c0_b0 = p_c0_b(0);

  InitResult result;
  result.scale = s;
  result.reference_frame = sfm.reference;
  result.gravity_c0 = alignment.g_c0;
  result.sfm_reprojection_rms = sfm.reprojection_rms;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    common::NavState state;
    state.t_ns = frames[k].t_ns;
    state.q_w_i = Eigen::Quaterniond(R_w_c0 * R_c0_b[k]).normalized();
    state.p_w_i = R_w_c0 * (p_c0_b(k) - p_c0_b0);
    state.v_w_i = R_w_c0 * R_c0_b[k] * alignment.v_b[k];
    state.b_g = b_g;
    result.states.push_back(state);
  }
  for (const auto& [id, p_c0] : sfm.p_c0_landmarks) result.p_w_landmarks[id] = R_w_c0 * (s * p_c0 - p_c0_b0);
  return result;
}

bool all_finite(const InitResult& r) {
  bool finite = std::isfinite(r.scale) && r.gravity_c0.allFinite() && std::isfinite(r.sfm_reprojection_rms);
  for (const common::NavState& x : r.states) {
    finite = finite && x.q_w_i.coeffs().allFinite() && x.p_w_i.allFinite() && x.v_w_i.allFinite() &&
             x.b_g.allFinite();
  }
  for (const auto& entry : r.p_w_landmarks) finite = finite && entry.second.allFinite();
  return finite;
}

}  // namespace

std::optional<InitResult> initialize(std::vector<InitFrame>& frames, const Eigen::Isometry3d& T_i_c,
                                     const InitOptions& options, std::string& reason) {
  check_call(frames, T_i_c);
  reason.clear();
  const std::size_t count = frames.size();
  const double excitation = accel_excitation(frames);
  if (excitation < 0.0) {
    reason = "empty preintegration";
    return std::nullopt;
  }
  if (!(excitation >= options.min_accel_excitation)) {
    std::ostringstream out;
    out << "not enough motion (accel std " << excitation << " m/s^2)";
    reason = out.str();
    return std::nullopt;
  }

  std::vector<const FrameFeatures*> features;
  for (const InitFrame& frame : frames) features.push_back(&frame.features);
  const std::optional<init::SfmSolution> sfm = init::solve_sfm(features, options, reason);
  if (!sfm) return std::nullopt;

  const Eigen::Matrix3d R_c_i = T_i_c.linear().transpose();
  std::vector<Eigen::Matrix3d> R_c0_b;
  for (const Eigen::Quaterniond& q_c0_c : sfm->q_c0_c) R_c0_b.push_back(q_c0_c.toRotationMatrix() * R_c_i);
  std::vector<optimization::ImuPreintegration*> preintegrations(count, nullptr);
  std::vector<optimization::ImuBias> original(count);
  for (std::size_t k = 1; k < count; ++k) {
    preintegrations[k] = frames[k].imu_from_previous.get();
    original[k] = preintegrations[k]->linearization_bias();
  }
  // On a failure after the bias estimate the caller gets its preintegrations
  // back as they were: a bias it cannot see would be a trap.
  const auto fail = [&]() -> std::optional<InitResult> {
    for (std::size_t k = 1; k < count; ++k) {
      const optimization::ImuBias& now = preintegrations[k]->linearization_bias();
      if (now.gyro != original[k].gyro || now.accel != original[k].accel) preintegrations[k]->repropagate(original[k]);
    }
    return std::nullopt;
  };

  const std::optional<Eigen::Vector3d> b_g = optimization::estimate_gyro_bias(R_c0_b, preintegrations, reason);
  if (!b_g) return fail();
  const std::optional<init::Alignment> alignment =
      init::align_visual_inertial(R_c0_b, sfm->p_c0_c, preintegrations, T_i_c.translation(), options, reason);
  if (!alignment) return fail();
  InitResult result = to_world(frames, *sfm, R_c0_b, T_i_c.translation(), *b_g, *alignment);
  if (!all_finite(result)) {
    reason = "non-finite result";
    return fail();
  }
  return result;
}

}  // namespace crvios::vins
