#include "window.hpp"

#include <crvios/optimization/state_blocks.hpp>

#include <algorithm>

namespace crvios::okvis::backend {

common::NavState Frame::nav_state() const {
  return optimization::nav_state_from_blocks(t_ns, pose.data(), speed_bias.data());
}

void Frame::set_nav_state(const common::NavState& s) {
  t_ns = s.t_ns;
  optimization::nav_state_to_blocks(s, pose.data(), speed_bias.data());
}

optimization::ImuBias Frame::bias() const { return optimization::bias_from_speed_bias(speed_bias.data()); }

Eigen::Isometry3d Frame::T_w_i() const { return optimization::pose_to_isometry(pose.data()); }

void Rig::sync() {
  for (int c = 0; c < 2; ++c) T_i_c_iso[c] = optimization::pose_to_isometry(T_i_c[c].data());
}

bool Landmark::observed_by(const Frame* f) const {
  return std::any_of(observations.begin(), observations.end(), [&](const Observation& o) { return o.frame == f; });
}

bool Prior::touches(const double* block) const {
  return cost && std::find(blocks.begin(), blocks.end(), block) != blocks.end();
}

int Window::keyframe_count() const {
  return static_cast<int>(std::count_if(frames.begin(), frames.end(), [](const auto& f) { return f->keyframe; }));
}

int Window::imu_frame_count() const {
  return static_cast<int>(
      std::count_if(frames.begin(), frames.end(), [](const auto& f) { return f->has_speed_bias; }));
}

void Window::clear() {
  priors.clear();
  landmarks.clear();
  frames.clear();
}

void Window::drop_observation(Landmark& lm, size_t index) {
  const Observation& o = lm.observations[index];
  o.frame->images[static_cast<size_t>(o.cam)].landmark[static_cast<size_t>(o.keypoint)] = 0;
  lm.observations.erase(lm.observations.begin() + static_cast<std::ptrdiff_t>(index));
}

void Window::drop_observations(const Frame* f) {
  for (auto& [id, lm] : landmarks) {
    for (size_t k = lm->observations.size(); k-- > 0;)
      if (lm->observations[k].frame == f) drop_observation(*lm, k);
  }
  erase_empty_landmarks();
}

void Window::add_observation(Landmark& lm, Frame& f, int cam, int keypoint, double sigma_px_at_reference) {
  ImageFeatures& img = f.images[static_cast<size_t>(cam)];
  const Keypoint& kp = img.keypoints[static_cast<size_t>(keypoint)];
  img.landmark[static_cast<size_t>(keypoint)] = lm.id;
  lm.observations.push_back({&f, cam, keypoint, kp.uv, sigma_px_at_reference * kp.size / kReferenceSize});
  lm.last_descriptor = img.descriptors.row(keypoint).clone();
  if (lm.first_descriptor.empty()) lm.first_descriptor = lm.last_descriptor;
}

void Window::erase_empty_landmarks() {
  for (auto it = landmarks.begin(); it != landmarks.end();)
    it = it->second->observations.empty() ? landmarks.erase(it) : std::next(it);
}

Prior initial_prior(Frame& f, double sigma_tilt, double sigma_v, double sigma_bg, double sigma_ba) {
  using Block = optimization::MarginalizationPrior::Block;
  std::vector<Block> blocks;
  blocks.push_back({f.pose.data(), 7, 6, true, std::vector<double>(f.pose.begin(), f.pose.end())});
  blocks.push_back({f.speed_bias.data(), 9, 9, false, std::vector<double>(f.speed_bias.begin(), f.speed_bias.end())});
  // Position and yaw are the gauge: held to well below anything the window
  // resolves. Tilt is from gravity. The rotation tangent is in the body
  // frame, the uncertainty in w: J = diag(1/sigma_w) R_w_i.
  constexpr double kGaugeSigma = 1e-4;
  Eigen::MatrixXd J0 = Eigen::MatrixXd::Zero(15, 15);
  J0.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() / kGaugeSigma;
  const Eigen::Vector3d inv_rot(1.0 / sigma_tilt, 1.0 / sigma_tilt, 1.0 / kGaugeSigma);
  J0.block<3, 3>(3, 3) = inv_rot.asDiagonal() * f.T_w_i().linear();
  J0.block<3, 3>(6, 6) = Eigen::Matrix3d::Identity() / sigma_v;
  J0.block<3, 3>(9, 9) = Eigen::Matrix3d::Identity() / sigma_bg;
  J0.block<3, 3>(12, 12) = Eigen::Matrix3d::Identity() / sigma_ba;
  Prior p;
  p.cost = std::make_unique<optimization::MarginalizationPrior>(std::move(blocks), std::move(J0),
                                                                Eigen::VectorXd::Zero(15));
  p.blocks = p.cost->parameter_blocks();
  return p;
}

Prior extrinsic_prior(Rig& rig, double sigma_rot_rad, double sigma_trans_m) {
  using Block = optimization::MarginalizationPrior::Block;
  std::vector<Block> blocks;
  Eigen::MatrixXd J0 = Eigen::MatrixXd::Zero(12, 12);
  for (int c = 0; c < 2; ++c) {
    std::array<double, 7>& T = rig.T_i_c[c];
    blocks.push_back({T.data(), 7, 6, true, std::vector<double>(T.begin(), T.end())});
    // Isotropic: the frame the rotation tangent is expressed in does not
    // change its norm.
    J0.block<3, 3>(6 * c, 6 * c) = Eigen::Matrix3d::Identity() / sigma_trans_m;
    J0.block<3, 3>(6 * c + 3, 6 * c + 3) = Eigen::Matrix3d::Identity() / sigma_rot_rad;
  }
  Prior p;
  p.cost = std::make_unique<optimization::MarginalizationPrior>(std::move(blocks), std::move(J0),
                                                                Eigen::VectorXd::Zero(12));
  p.blocks = p.cost->parameter_blocks();
  return p;
}

}  // namespace crvios::okvis::backend
