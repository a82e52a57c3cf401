// Image-free simulation for the MSCKF tests: the shared test motion, IMU and
// room (crvios/test_support/motion.hpp), plus stereo feature observations
// (normalized coordinates of cam0/cam1 of the EuRoC rig) with pixel noise and
// front-end-like track lifetimes, in the filter's own types.
#pragma once

#include <crvios/test_support/motion.hpp>
#include <crvios/test_support/scoring.hpp>
#include <crvios/host/calibration.hpp>
#include <crvios/msckf/estimator_core.hpp>
#include <crvios/msckf/filter.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <vector>
#include <crvios/test_support/draws.hpp>

namespace msckf_test {

using crvios::test_support::ImuNoise;
using crvios::test_support::ImuStream;
using crvios::test_support::make_imu;
using crvios::test_support::make_room;
using crvios::test_support::posyaw_rmse;
using crvios::test_support::Trajectory;
using crvios::test_support::TruthSample;

/// Front-end emulation: tracks with limited lifetimes, at most max_features
/// per frame, new ids for re-detected landmarks, pixel noise.
class FeatureSim {
 public:
  FeatureSim(const crvios::Calibration& calib, std::vector<Eigen::Vector3d> landmarks, int max_features,
             double pixel_noise, uint32_t seed)
      : calib_(calib), lm_(std::move(landmarks)), max_(max_features), noise_(pixel_noise), rng_(seed) {
    // Once, not per landmark: composing and inverting the extrinsics was a
    // third of the msckf tests' time under the sanitizers.
    for (size_t c = 0; c < 2; ++c) T_c_i_[c] = calib_.T_i_c(c).inverse();
  }

  std::vector<crvios::msckf::FeatureMeasurement> observe(const Eigen::Matrix3d& R_w_i, const Eigen::Vector3d& p_w_i) {
    std::vector<crvios::msckf::FeatureMeasurement> out;
    std::normal_distribution<double> N(0.0, 1.0);
    std::vector<int> visible;
    std::map<int, std::pair<Eigen::Vector2d, Eigen::Vector2d>> proj;
    std::map<int, bool> stereo;
    for (int k = 0; k < static_cast<int>(lm_.size()); ++k) {
      Eigen::Vector2d n[2];
      bool seen[2] = {false, false};
      for (int c = 0; c < 2; ++c) {
        const Eigen::Vector3d p_c = T_c_i_[c] * (R_w_i.transpose() * (lm_[k] - p_w_i));
        if (p_c.z() < 0.3) continue;
        const auto& cam = calib_.cameras[static_cast<size_t>(c)];
        n[c] = p_c.head<2>() / p_c.z();
        const double u = cam.fx * n[c].x() + cam.cx, v = cam.fy * n[c].y() + cam.cy;
        seen[c] = u > 5 && u < cam.width - 5 && v > 5 && v < cam.height - 5;
        n[c] += noise_ * crvios::test_support::draw2(N, rng_).cwiseQuotient(Eigen::Vector2d(cam.fx, cam.fy));
      }
      if (!seen[0]) continue;
      visible.push_back(k);
      proj[k] = {n[0], n[1]};
      stereo[k] = seen[1];
    }
    // Continue live tracks whose landmark is still visible and whose life lasts.
    std::map<int, Track> next;
    for (auto& [lm, tr] : tracks_) {
      if (!proj.count(lm) || tr.life <= 0) continue;
      next[lm] = {tr.id, tr.life - 1};
    }
    std::shuffle(visible.begin(), visible.end(), rng_);
    std::uniform_int_distribution<int> life(3, 40);
    for (int lm : visible) {
      if (static_cast<int>(next.size()) >= max_) break;
      if (!next.count(lm)) next[lm] = {next_id_++, life(rng_)};
    }
    tracks_.swap(next);
    for (const auto& [lm, tr] : tracks_) {
      crvios::msckf::FeatureMeasurement m;
      m.id = tr.id;
      m.n0 = proj[lm].first;
      m.n1 = proj[lm].second;
      m.stereo = stereo[lm];
      out.push_back(m);
    }
    return out;
  }

 private:
  struct Track {
    uint64_t id;
    int life;
  };
  crvios::Calibration calib_;
  Eigen::Isometry3d T_c_i_[2];
  std::vector<Eigen::Vector3d> lm_;
  int max_;
  double noise_;
  std::mt19937 rng_;
  std::map<int, Track> tracks_;
  uint64_t next_id_ = 1;
};

/// Starts `core` at the true state of the trajectory at the sample m, with
/// the options' initial covariance (tests that start from the truth).
inline void initialize_at_truth(crvios::msckf::EstimatorCore& core, const Trajectory& traj,
                                const crvios::msckf::EstimatorOptions& options, const crvios::common::ImuMeasurement& m) {
  const TruthSample s0 = traj.at(1e-9 * static_cast<double>(m.t_ns));
  crvios::msckf::ImuState st;
  st.t_ns = m.t_ns;
  st.q_w_i = Eigen::Quaterniond(s0.R_w_i);
  st.p_w_i = s0.p_w_i;
  st.v_w_i = s0.v_w_i;
  core.initialize(st, options.initial.covariance(s0.R_w_i), m);
}

inline crvios::msckf::StereoRig euroc_rig() {
  const crvios::Calibration c = crvios::Calibration::euroc();
  crvios::msckf::StereoRig rig;
  rig.T_i_c0 = c.T_i_c(0);
  rig.T_i_c1 = c.T_i_c(1);
  rig.stereo = true;
  return rig;
}

}  // namespace msckf_test
